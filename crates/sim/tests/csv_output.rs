//! The CSV a run writes, read back as any CSV reader reads it (RFC 4180:
//! fields separated by commas, a field holding a comma in double quotes),
//! and the README's scenario run from the README's own text.

mod support;

use std::path::{Path, PathBuf};

use impedance_sim::dynamic::DynSimulator;
use impedance_sim::scenario::CHANNELS;
use impedance_sim::{LogMode, Scenario, Summary};
use support::root;

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("impedance-csv-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The records of an RFC 4180 text: fields split at commas outside double
/// quotes, `""` inside quotes standing for one quote, records at line
/// breaks outside quotes.
fn parse_csv(text: &str) -> Vec<Vec<String>> {
    let mut records = Vec::new();
    let mut record = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => quoted = false,
            (true, c) => field.push(c),
            (false, '"') if field.is_empty() => quoted = true,
            (false, ',') => record.push(std::mem::take(&mut field)),
            (false, '\n') => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            (false, c) => field.push(c),
        }
    }
    assert!(!quoted, "unterminated quote");
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    records
}

/// Runs `sc` streaming its log to `dir`; the summary and the CSV's records.
fn run(sc: &Scenario, dir: &Path) -> (Summary, Vec<Vec<String>>) {
    let mut sim = DynSimulator::with_log(sc, LogMode::Stream).expect("sets up");
    let summary = sim.run_to_dir(dir, &mut |_| {}).expect("runs");
    let text = std::fs::read_to_string(dir.join(format!("{}.csv", sc.name))).expect("csv");
    (summary, parse_csv(&text))
}

/// Header and rows have the same number of fields, the one `summary.json`
/// reports, and every field of a row reads as a number.
fn check_table(what: &str, summary: &Summary, records: &[Vec<String>]) {
    let header = &records[0];
    assert_eq!(header[0], "t[s]", "{what}");
    assert_eq!(
        summary.columns,
        header.len(),
        "{what}: columns in summary.json"
    );
    assert_eq!(
        summary.rows,
        records.len() - 1,
        "{what}: rows in summary.json"
    );
    for (r, rec) in records.iter().enumerate().skip(1) {
        assert_eq!(
            rec.len(),
            header.len(),
            "{what}: row {r} against the header"
        );
        for (c, f) in rec.iter().enumerate() {
            let v: f64 = f
                .parse()
                .unwrap_or_else(|_| panic!("{what}: row {r}, {}: {f:?}", header[c]));
            assert!(v.is_finite(), "{what}: row {r}, {}: {f}", header[c]);
        }
    }
}

/// Every shipped scenario, shortened to 50 ms with every channel logged at
/// every controller cycle:
/// the header (with the diagnostics' names that hold commas, quoted) splits
/// into as many fields as each row.
#[test]
fn every_scenario_writes_a_table_a_csv_reader_reads() {
    let mut files: Vec<PathBuf> = ["scenarios/sim", "scenarios/paper"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root().join(d)).expect("scenario folder"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    let dir = out_dir("all");
    let mut with_commas = 0;
    for f in &files {
        let base = Scenario::load(f).expect("loads");
        let mut spec = base.spec.clone();
        spec.duration = 0.05;
        spec.log.channels = CHANNELS.iter().map(|s| s.to_string()).collect();
        spec.log.decimation = 1;
        let sc = Scenario::from_spec(spec, &base.file).expect("shortened");
        let (summary, records) = run(&sc, &dir.join(&sc.name));
        let what = f.display().to_string();
        check_table(&what, &summary, &records);
        assert!(records.len() > 10, "{what}");
        with_commas += usize::from(records[0].iter().any(|n| n.contains(',')));
    }
    // The impedance scenarios have diagnostics named with commas.
    assert!(
        with_commas >= 4,
        "{with_commas} headers with a comma in a name"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each number of the CSV reads back to the very `f64` the log holds, in
/// at most the 24 characters of the longest shortest form
/// (`-2.2250738585072014e-308`): a full decimal expansion of a small value
/// (`0.0000000000000000000048…`) would be longer.
#[test]
fn numbers_are_short_and_read_back_exactly() {
    let sc = Scenario::load(&root().join("scenarios/paper/damping-factorization-0.7.toml"))
        .expect("loads");
    let mut spec = sc.spec.clone();
    spec.duration = 1.2;
    let sc = Scenario::from_spec(spec, &sc.file).expect("shortened");
    let mut sim = DynSimulator::new(&sc).expect("sets up");
    sim.run(&mut |_| {}).expect("runs");
    let dir = out_dir("numbers");
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("log.csv");
    sim.log().write_csv(&path).expect("writes");
    let records = parse_csv(&std::fs::read_to_string(&path).expect("reads"));
    let log = sim.log();
    assert_eq!(records.len(), log.rows() + 1);
    let mut tiny = 0;
    for (r, rec) in records.iter().skip(1).enumerate() {
        for (c, (f, v)) in rec.iter().zip(log.row(r)).enumerate() {
            let back: f64 = f.parse().expect("a number");
            assert_eq!(
                back.to_bits(),
                v.to_bits(),
                "row {r}, {}: {f}",
                log.columns[c]
            );
            assert!(f.len() <= 24, "row {r}, {}: {f}", log.columns[c]);
            tiny += usize::from(*v != 0.0 && v.abs() < 1e-12);
        }
    }
    // The run has such values (velocities and errors at rest before the step).
    assert!(tiny > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The example of the README's "Your own scenario" section, as printed
/// there (with `[integrator]` left out, as the README says it may be), as
/// if it were a file of `scenarios/paper/`.
#[test]
fn the_readme_scenario_runs_as_printed() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let section = readme
        .split("### Your own scenario")
        .nth(1)
        .expect("the README has the section");
    let text = section
        .split("```toml\n")
        .nth(1)
        .and_then(|s| s.split("\n```").next())
        .expect("a TOML block in the section");
    assert!(!text.contains("[integrator]"));
    let path = root().join("scenarios/paper/readme-example.toml");
    let sc = Scenario::parse(text, &path).expect("the README's scenario parses");
    assert_eq!(sc.given_step(), None);
    let dir = out_dir("readme");
    let (summary, records) = run(&sc, &dir);
    assert_eq!(summary.status, "completed", "{:?}", summary.error);
    assert_eq!(summary.step_from, "stability bound");
    assert!(summary.dt <= summary.dt_max);
    assert_eq!(summary.events_applied, 1);
    assert_eq!(summary.events_rejected, 0);
    assert_eq!(summary.fallback_cycles, 0);
    check_table("README", &summary, &records);
    // The 40 mm step is reached within a millimetre.
    assert!(
        summary.stats.final_pos_error_m < 1e-3,
        "{}",
        summary.stats.final_pos_error_m
    );
    let _ = std::fs::remove_dir_all(&dir);
}
