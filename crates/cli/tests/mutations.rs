//! Property-based mutation tests of the input parsers of the command line:
//! the URDF loader, the `inspect` cases file and the scenario files.
//!
//! Each input is a well-formed file of the repository damaged by one to
//! three random mutations: a truncation, a deleted range, a number replaced
//! by an extreme (NaN, ±inf, ±1e308, 1e400, subnormals, words), nested
//! elements or arrays inserted (closed or not, up to 5000 levels), a range
//! copied elsewhere, or markup characters inserted. The properties:
//!
//! - the URDF loader never panics; an error names the file; a chain it
//!   accepts has finite numbers, unit axes, and builds a model;
//! - through the binary (`inspect`), the exit code is 0 or 2, never a
//!   panic; 2 comes with a message naming the file; 0 comes with JSON whose
//!   only `null`s are the quantities the format defines as undefined;
//! - a damaged scenario is refused at load or set-up with an error naming a
//!   file, or its first steps run (an error then is a run-time error) and
//!   its summary either says `completed` with every logged value and
//!   summary number finite, or flags the non-finite ones (`non_finite`).
//!
//! The seeds are fixed so the suite is deterministic (set `PROPTEST_RNG_SEED`
//! to explore others); the case counts keep the three properties at a few
//! seconds in all.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use impedance_rbd::inspect::evaluate_case;
use impedance_rbd::{ChainSpec, Model};
use impedance_sim::dynamic::DynSimulator;
use impedance_sim::{LogMode, Scenario};
use impedance_urdf::{chain_from_str, LoadOptions, LoadedChain};
use nalgebra::SVector;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).expect("a repository file")
}

fn config(cases: u32, seed: u64) -> Config {
    let mut c = Config::with_cases(cases);
    c.failure_persistence = None;
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = RngSeed::Fixed(seed);
    }
    c
}

/// One damage to a text. Positions are fractions of the length, so that a
/// mutation means the same on any text and shrinks towards the start.
#[derive(Clone, Debug)]
enum Mutation {
    /// Keep this fraction of the text.
    Truncate(f64),
    /// Delete this many bytes from here.
    Delete(f64, usize),
    /// Replace the k-th number (modulo their count) by this text.
    Number(usize, &'static str),
    /// Insert this many nested elements (URDF) or arrays (JSON) here,
    /// closed or left open.
    Nest(f64, usize, bool),
    /// Copy this many bytes from the first place to the second.
    Duplicate(f64, usize, f64),
    /// Insert these characters here.
    Insert(f64, String),
}

/// Extreme and malformed numbers for a URDF attribute.
const XML_NUMBERS: [&str; 16] = [
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e400",
    "1e155",
    "5e-324",
    "1e-320",
    "-0",
    "1e300",
    "-1e300",
    "1e300 1e300 1e300",
    "",
    "x",
];

/// Extreme numbers for a JSON value (most valid JSON, a few not).
const JSON_NUMBERS: [&str; 14] = [
    "1e308", "-1e308", "1e155", "-1e155", "1e300", "5e-324", "-0", "0", "1e400", "NaN", "null",
    "\"1\"", "[]", "{}",
];

fn mutation(extremes: &'static [&'static str]) -> impl Strategy<Value = Mutation> {
    let at = 0.0..1.0f64;
    // Replaced numbers keep the syntax valid and reach the checks behind
    // the parser: they get most of the weight.
    prop_oneof![
        1 => at.clone().prop_map(Mutation::Truncate),
        1 => (at.clone(), 1..200usize).prop_map(|(a, n)| Mutation::Delete(a, n)),
        6 => (0..10_000usize, prop::sample::select(extremes))
            .prop_map(|(k, v)| Mutation::Number(k, v)),
        1 => (at.clone(), 1..5000usize, any::<bool>()).prop_map(|(a, n, c)| Mutation::Nest(a, n, c)),
        1 => (at.clone(), 1..400usize, at.clone()).prop_map(|(a, n, b)| Mutation::Duplicate(a, n, b)),
        1 => (at, "[<>/=\"' &;!?\\[\\]{}:,a-z0-9\\-]{1,12}").prop_map(|(a, s)| Mutation::Insert(a, s)),
    ]
}

/// The byte index at fraction `f` of `s`, on a character boundary.
fn index(s: &str, f: f64) -> usize {
    let mut i = ((s.len() as f64) * f) as usize;
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Byte ranges of the numbers in `s` (runs of `[-+.0-9eE]` holding a digit).
fn numbers(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let j = (i + 1..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || b"-+.eE".contains(&b[j])))
                .unwrap_or(b.len());
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(s: &str, m: &Mutation, xml: bool) -> String {
    let mut s = s.to_string();
    match m {
        Mutation::Truncate(f) => s.truncate(index(&s, *f)),
        Mutation::Delete(f, n) => {
            let a = index(&s, *f);
            let b = index(&s, ((a + n) as f64 / s.len().max(1) as f64).min(1.0));
            s.replace_range(a..b.max(a), "");
        }
        Mutation::Number(k, v) => {
            let nums = numbers(&s);
            if !nums.is_empty() {
                let (a, b) = nums[k % nums.len()];
                s.replace_range(a..b, v);
            }
        }
        Mutation::Nest(f, n, closed) => {
            let (open, close) = if xml { ("<x>", "</x>") } else { ("[", "]") };
            let mut block = open.repeat(*n);
            if *closed {
                block += &close.repeat(*n);
            }
            let a = index(&s, *f);
            s.insert_str(a, &block);
        }
        Mutation::Duplicate(f, n, g) => {
            let a = index(&s, *f);
            let b = index(&s, ((a + n) as f64 / s.len().max(1) as f64).min(1.0)).max(a);
            let chunk = s[a..b].to_string();
            let at = index(&s, *g);
            s.insert_str(at, &chunk);
        }
        Mutation::Insert(f, t) => {
            let a = index(&s, *f);
            s.insert_str(a, t);
        }
    }
    s
}

fn mutated(base: &str, ms: &[Mutation], xml: bool) -> String {
    ms.iter().fold(base.to_string(), |s, m| apply(&s, m, xml))
}

fn finite(xs: impl IntoIterator<Item = f64>) -> bool {
    xs.into_iter().all(f64::is_finite)
}

/// What is wrong with a chain the loader accepted.
fn check_spec(spec: &ChainSpec) -> Result<(), String> {
    for j in &spec.joints {
        let o = &j.origin;
        if !finite(o.rot.iter().chain(o.trans.iter()).copied()) {
            return Err(format!("joint {}: origin {o:?}", j.name));
        }
        if !finite(j.axis.iter().copied()) || (j.axis.norm() - 1.0).abs() > 1e-12 {
            return Err(format!("joint {}: axis {:?}", j.name, j.axis));
        }
        let l = &j.limits;
        if [l.lower, l.upper, l.velocity, l.effort]
            .iter()
            .any(|v| v.is_nan())
        {
            return Err(format!("joint {}: limits {l:?}", j.name));
        }
    }
    for (k, b) in spec.bodies.iter().chain([&spec.base]).enumerate() {
        if !(finite([b.mass]) && finite(b.com.iter().chain(b.inertia.iter()).copied())) {
            return Err(format!("body {k}: {b:?}"));
        }
    }
    for f in &spec.frames {
        let p = &f.placement;
        if !finite(p.rot.iter().chain(p.trans.iter()).copied()) {
            return Err(format!("frame {}: {p:?}", f.name));
        }
    }
    Ok(())
}

/// The model builds from an accepted chain, and every quantity of `inspect`
/// can be evaluated at two states without a panic.
fn check_model<const N: usize>(chain: &LoadedChain) -> Result<(), String> {
    let model: Model<N> = chain.into_model().map_err(|e| format!("model: {e}"))?;
    let mut data = model.make_data();
    for x in [0.0, 0.7] {
        let v = SVector::<f64, N>::repeat(x);
        let _ = evaluate_case(&model, &mut data, &v, &v, &v, &v).non_finite_fields();
    }
    Ok(())
}

fn check_chain(chain: &LoadedChain) -> Result<(), String> {
    check_spec(&chain.spec)?;
    match chain.dof() {
        1 => check_model::<1>(chain),
        2 => check_model::<2>(chain),
        3 => check_model::<3>(chain),
        4 => check_model::<4>(chain),
        5 => check_model::<5>(chain),
        6 => check_model::<6>(chain),
        7 => check_model::<7>(chain),
        8 => check_model::<8>(chain),
        n => Err(format!("{n} joints from a file with at most 8")),
    }
}

/// A URDF, its end-effector frame and its locked joints.
type Robot = (&'static str, &'static str, &'static [(&'static str, f64)]);

/// The URDFs mutated in process.
const URDFS: [Robot; 3] = [
    (
        "tests/hostile/urdf/arm.urdf",
        "tool",
        &[("finger_a_joint", 0.01)],
    ),
    ("tests/urdf/rail_arm.urdf", "tool", &[]),
    (
        "tests/urdf/dual_arm.urdf",
        "right_tcp",
        &[("right_finger_left_joint", 0.01)],
    ),
];

proptest! {
    #![proptest_config(config(4000, 0x5eed_0001))]

    #[test]
    fn the_urdf_loader_refuses_or_builds_a_valid_chain(
        which in 0..URDFS.len(),
        ms in prop::collection::vec(mutation(&XML_NUMBERS), 1..4),
    ) {
        let (file, ee, locks) = URDFS[which];
        let text = mutated(&read(file), &ms, true);
        let mut opts = LoadOptions::new(ee);
        for (name, v) in locks {
            opts = opts.lock(*name, *v);
        }
        match chain_from_str(&text, file, &opts) {
            Err(e) => prop_assert!(e.to_string().starts_with(&format!("{file}: ")), "{e}"),
            Ok(chain) => {
                if let Err(why) = check_chain(&chain) {
                    prop_assert!(false, "{file} accepted: {why}");
                }
            }
        }
    }
}

/// Runs `inspect` on the given files; the check of its outcome.
fn inspect(urdf: &Path, cases: &Path, names: &[&str]) -> Result<(), String> {
    let out = Command::new(env!("CARGO_BIN_EXE_impedance"))
        .args(["inspect", "--urdf"])
        .arg(urdf)
        .args(["--ee", "tool", "--lock", "finger_a_joint=0.01", "--cases"])
        .arg(cases)
        .current_dir(root())
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("the binary does not run: {e}"))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {
            if !stderr.is_empty() {
                return Err(format!("exit 0 with stderr: {stderr}"));
            }
            let v: Value = serde_json::from_slice(&out.stdout)
                .map_err(|e| format!("exit 0 and stdout is not JSON: {e}"))?;
            let cases = v["cases"].as_array().ok_or("exit 0 without `cases`")?;
            for c in cases {
                let r = c["results"].as_object().ok_or("a case without results")?;
                for (k, x) in r {
                    let optional = ["qdd_aba", "Lambda", "cond_Lambda", "N3"].contains(&k.as_str());
                    if !optional && x.to_string().contains("null") {
                        return Err(format!("exit 0 with null in `{k}` of case {}", c["id"]));
                    }
                }
            }
            Ok(())
        }
        Some(2) => {
            let named = names.iter().any(|n| stderr.contains(n));
            if stderr.starts_with("error: ") && named && !stderr.contains("panicked") {
                Ok(())
            } else {
                Err(format!("exit 2 with stderr: {stderr}"))
            }
        }
        code => Err(format!("exit {code:?}: {stderr}")),
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("impedance-mutations-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    dir.join(name)
}

proptest! {
    #![proptest_config(config(600, 0x5eed_0002))]

    #[test]
    fn inspect_refuses_a_damaged_cases_file_or_prints_finite_json(
        ms in prop::collection::vec(mutation(&JSON_NUMBERS), 1..4),
    ) {
        let text = mutated(&read("tests/hostile/cases/arm.json"), &ms, false);
        let cases = scratch("cases.json");
        std::fs::write(&cases, text).expect("write");
        let urdf = root().join("tests/hostile/urdf/arm.urdf");
        let r = inspect(&urdf, &cases, &["cases.json"]);
        if let Err(why) = r {
            prop_assert!(false, "{why}");
        }
    }

    #[test]
    fn inspect_refuses_a_damaged_urdf_or_prints_finite_json(
        ms in prop::collection::vec(mutation(&XML_NUMBERS), 1..4),
    ) {
        let text = mutated(&read("tests/hostile/urdf/arm.urdf"), &ms, true);
        let urdf = scratch("arm.urdf");
        std::fs::write(&urdf, text).expect("write");
        let cases = root().join("tests/hostile/cases/arm.json");
        // A damaged URDF may change the joint count: the cases file is then
        // the one named as mismatching.
        let r = inspect(&urdf, &cases, &["arm.urdf", "arm.json"]);
        if let Err(why) = r {
            prop_assert!(false, "{why}");
        }
    }
}

/// Extreme and malformed values for a TOML number (most valid TOML).
const TOML_NUMBERS: [&str; 14] = [
    "nan", "inf", "-inf", "1e308", "-1e308", "1e400", "1e155", "5e-324", "-0", "0", "1e300",
    "-1e300", "\"x\"", "[]",
];

/// The scenarios mutated in process: an impedance run, a gravity PD with
/// an event and an environment, and the suite's short hold.
const SCENARIOS: [&str; 3] = [
    "scenarios/paper/damping-factorization-0.7.toml",
    "scenarios/sim/wrench.toml",
    "tests/hostile/scenarios/short_hold.toml",
];

/// Plant steps run of each damaged scenario that sets up.
const STEPS: usize = 300;

/// `null` in a summary means "absent" in these fields and nowhere else.
const SUMMARY_MAY_BE_NULL: [&str; 4] = [
    ".error",
    ".first_fallback_t",
    ".non_finite.first_t",
    ".non_finite.first",
];

fn json_nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(xs) => xs
            .iter()
            .enumerate()
            .for_each(|(i, x)| json_nulls(x, &format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| json_nulls(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// Loads, sets up and runs the first steps of a damaged scenario; what is
/// wrong with the outcome.
fn scenario_outcome(file: &Path, text: &str) -> Result<(), String> {
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    let named = |e: impedance_sim::SimError| {
        let msg = e.to_string();
        if [name, ".toml", ".urdf"].iter().any(|n| msg.contains(n)) {
            Ok(())
        } else {
            Err(format!("an error naming no file: {msg}"))
        }
    };
    let sc = match Scenario::parse(text, file) {
        Ok(sc) => sc,
        Err(e) => return named(e),
    };
    let mut sim = match DynSimulator::with_log(&sc, LogMode::Stream) {
        Ok(sim) => sim,
        Err(e) => return named(e),
    };
    for _ in 0..STEPS {
        if sim.done() {
            break;
        }
        if sim.step().is_err() {
            // A run-time error (non-finite state): the run stops there.
            return Ok(());
        }
    }
    let summary = sim.summary(1.0);
    match summary.status.as_str() {
        "completed" => {
            let log = sim.log();
            for r in 0..log.rows() {
                if let Some(c) = log.row(r).iter().position(|v| !v.is_finite()) {
                    return Err(format!("completed, with {} in row {r}", log.columns[c]));
                }
            }
            let v = serde_json::to_value(&summary).map_err(|e| e.to_string())?;
            let mut found = Vec::new();
            json_nulls(&v, "", &mut found);
            found.retain(|p| !SUMMARY_MAY_BE_NULL.contains(&p.as_str()));
            if found.is_empty() {
                Ok(())
            } else {
                Err(format!("completed, with null at {found:?}"))
            }
        }
        "non_finite" if summary.non_finite.any() => Ok(()),
        s => Err(format!("status `{s}` with {:?}", summary.non_finite)),
    }
}

proptest! {
    #![proptest_config(config(300, 0x5eed_0003))]

    #[test]
    fn a_damaged_scenario_is_refused_or_runs_finite_or_flagged(
        which in 0..SCENARIOS.len(),
        ms in prop::collection::vec(mutation(&TOML_NUMBERS), 1..4),
    ) {
        let file = SCENARIOS[which];
        let text = mutated(&read(file), &ms, false);
        if let Err(why) = scenario_outcome(&root().join(file), &text) {
            prop_assert!(false, "{file}: {why}");
        }
    }
}
