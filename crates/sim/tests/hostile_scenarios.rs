//! Scenarios that used to run to a misleading end, crash or fail late: each
//! is now refused when it is set up (naming the key), or runs and says what
//! went wrong in its summary.
//!
//! - every `[[events]]` entry is checked at set-up; a change the controller
//!   refuses at run time is counted in the summary and logged;
//! - values that overflow during the run flag the summary (`non_finite`),
//!   never `completed`;
//! - a `name` that cannot name a file, a massless robot, a bound that needs
//!   an absurd rate: refused at set-up, with short numbers;
//! - long durations: an in-memory log above its limit is refused before it
//!   is allocated, a streamed one keeps memory bounded; more than 2^53 steps
//!   are refused;
//! - a summary that cannot be written leaves no `summary.json.partial`.

mod support;

use impedance_control::{ConfigError, Controller, ControllerFactory, Input, Output};
use impedance_sim::runner::STREAM_ROWS;
use impedance_sim::{
    run_scenario, AnyController, AnyFactory, BuildContext, DynSimulator, GravityPd,
    GravityPdFactory, LogMode, PdCommand, Run, Scenario, SimError, Summary, MAX_LOG_VALUES,
};
use nalgebra::SVector;
use serde_json::Value;
use support::{root, scenario, scenario_result};

const IMPEDANCE: &str = r#"
robot = "../../robots/lwr/lwr.toml"
duration = 0.3
[controller]
type = "impedance"
[controller.stiffness]
translational = [1000, 1000, 1000]
rotational = [100, 100, 100]
[controller.damping]
design = "factorization"
xi = 0.7
"#;

const PD: &str = r#"
robot = "../../robots/lwr/lwr.toml"
duration = 0.3
[controller]
type = "gravity_pd"
"#;

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("impedance-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn setup(text: &str) -> Result<DynSimulator, SimError> {
    DynSimulator::new(&scenario_result("bad", text)?)
}

/// A good event first, so that the index in the message is the bad one's.
fn with_event(base: &str, event: &str) -> String {
    format!(
        "{base}\n[[events]]\nt = 0.05\n{}\n[[events]]\nt = 0.1\n{event}\n",
        good_event(base)
    )
}

fn good_event(base: &str) -> &'static str {
    if base.contains("impedance") {
        "projection = \"n1\""
    } else {
        "type = \"gravity\"\non = true"
    }
}

#[test]
fn every_event_is_checked_when_the_scenario_is_set_up() {
    let cases = [
        (
            IMPEDANCE,
            "stiffness = { translational = [-1, 1000, 1000], rotational = [100, 100, 100] }",
            "stiffness",
        ),
        (
            IMPEDANCE,
            "stiffness = { translational = [nan, 1000, 1000], rotational = [100, 100, 100] }",
            "stiffness",
        ),
        (
            IMPEDANCE,
            "xi = [3, 0.7, 0.7, 0.7, 0.7, 0.7]",
            "damping.xi[0]",
        ),
        (
            IMPEDANCE,
            "law = \"inertia_shaping\"",
            "inertia_shaping.lambda_d",
        ),
        (
            IMPEDANCE,
            "type = \"gains\"\nk_trans = [10, 10, 10]",
            "gravity_pd",
        ),
        (PD, "projection = \"n3\"", "impedance"),
        (PD, "type = \"gains\"\nk_trans = [-10, 10, 10]", "k_trans"),
    ];
    for (base, event, key) in cases {
        let text = with_event(base, event);
        let err = match setup(&text) {
            Ok(_) => panic!("accepted the event `{event}`"),
            Err(e) => e,
        };
        let msg = err.to_string();
        assert!(
            matches!(&err, SimError::Controller { key, .. } if key == "events[1]"),
            "{event}: {msg}"
        );
        assert!(
            msg.contains("bad.toml") && msg.contains(key),
            "{event}: {msg}"
        );
    }
    // The good events alone are fine.
    setup(&with_event(IMPEDANCE, "projection = \"n3\"")).expect("good events");
    setup(&with_event(PD, "type = \"gains\"\nk_trans = [10, 10, 10]")).expect("good events");
}

/// A gravity PD that refuses every change once it has run a cycle: the
/// check at set-up (on a controller that has not run) cannot foresee that.
struct Picky(GravityPd<7>, u64);

impl Controller<7> for Picky {
    type Command = PdCommand;
    fn reset(&mut self, q: &SVector<f64, 7>, qd: &SVector<f64, 7>) {
        self.0.reset(q, qd);
    }
    fn update(&mut self, input: &Input<7>, output: &mut Output<7>) {
        self.1 += 1;
        self.0.update(input, output);
    }
    fn apply(&mut self, command: &PdCommand) -> Result<(), ConfigError> {
        if self.1 > 0 {
            return Err(ConfigError::Invalid {
                key: "k_trans",
                reason: "refused once running".into(),
            });
        }
        self.0.apply(command)
    }
    fn diagnostic_names(&self) -> Vec<String> {
        self.0.diagnostic_names()
    }
    fn diagnostics(&self, out: &mut [f64]) {
        self.0.diagnostics(out);
    }
}

struct PickyFactory;

impl ControllerFactory<7> for PickyFactory {
    type Controller = Picky;
    fn build(ctx: &BuildContext<'_, 7>, config: &toml::Value) -> Result<Picky, ConfigError> {
        Ok(Picky(GravityPdFactory::build(ctx, config)?, 0))
    }
    fn parse_event(value: &toml::Value) -> Result<Vec<PdCommand>, ConfigError> {
        <GravityPdFactory as ControllerFactory<7>>::parse_event(value)
    }
}

#[test]
fn a_change_refused_at_run_time_is_counted_and_logged() {
    let text = format!(
        "{PD}\n[[events]]\nt = 0.1\ntype = \"gains\"\nk_trans = [10, 10, 10]\n[log]\nchannels = [\"q\", \"diagnostics\"]\n"
    );
    let sc = scenario("picky", &text);
    let mut run = Run::<7, Picky>::new::<PickyFactory>(&sc).expect("builds: the probe accepts");
    run.run(&mut |_| {}).expect("runs");
    let s = run.summary(1.0, "", None);
    assert_eq!(s.events_rejected, 1);
    assert_eq!(s.events_applied, 0);
    assert!(
        s.event_errors[0].contains("events[0]")
            && s.event_errors[0].contains("refused once running"),
        "{:?}",
        s.event_errors
    );
    let c = run.log.column("events_rejected[count]").expect("logged");
    let t = run.log.column("t[s]").expect("time");
    for r in 0..run.log.rows() {
        let row = run.log.row(r);
        let expected = if row[t] < 0.1 - 1e-9 { 0.0 } else { 1.0 };
        assert_eq!(row[c], expected, "t = {}", row[t]);
    }
}

/// Every `null` of a summary's JSON, as a path.
fn nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_string()),
        Value::Array(xs) => xs
            .iter()
            .enumerate()
            .for_each(|(i, x)| nulls(x, &format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| nulls(x, &format!("{path}.{k}"), out)),
        _ => {}
    }
}

/// The `null`s a summary may have: optional fields that are absent.
fn unexplained_nulls(s: &Summary) -> Vec<String> {
    let json = serde_json::to_value(s).expect("serialises");
    let mut found = Vec::new();
    nulls(&json, "", &mut found);
    found
        .into_iter()
        .filter(|p| {
            let optional = [
                ".error",
                ".first_fallback_t",
                ".non_finite.first_t",
                ".non_finite.first",
            ];
            !optional.contains(&p.as_str())
                && !s
                    .non_finite
                    .summary_fields
                    .iter()
                    .any(|f| p.starts_with(&format!(".{f}")))
        })
        .collect()
}

#[test]
fn overflowing_values_flag_the_summary() {
    let cases = [
        ("setpoint 1e300", format!("{IMPEDANCE}\n[[trajectory]]\ntype = \"step\"\nduration = 0.3\noffset = [1e300, 0, 0]\n")),
        ("q noise 1e300", format!("{IMPEDANCE}\n[sensors]\nq_noise = 1e300\n")),
        ("setpoint 1e300, gravity PD", format!("{PD}\n[[trajectory]]\ntype = \"step\"\nduration = 0.3\noffset = [1e300, 0, 0]\n")),
    ];
    for (what, text) in cases {
        let mut sim = setup(&text).expect("builds");
        sim.run(&mut |_| {}).expect("the plant stays finite");
        let s = sim.summary(1.0);
        assert_eq!(s.status, "non_finite", "{what}");
        let nf = &s.non_finite;
        assert!(nf.values + nf.stats_ticks > 0, "{what}");
        let t = nf.first_t.expect("first time");
        assert!((0.0..=0.3).contains(&t), "{what}: {t}");
        assert!(!nf.first.clone().unwrap_or_default().is_empty(), "{what}");
        assert!(sim.non_finite_log().is_some());
        assert!(
            unexplained_nulls(&s).is_empty(),
            "{what}: {:?}",
            unexplained_nulls(&s)
        );
    }
    // The same scenarios without the overflow complete, and their summaries
    // have no null but the absent optional fields.
    for text in [IMPEDANCE, PD] {
        let mut sim = setup(text).expect("builds");
        sim.run(&mut |_| {}).expect("runs");
        let s = sim.summary(1.0);
        assert_eq!(s.status, "completed");
        assert!(
            unexplained_nulls(&s).is_empty(),
            "{:?}",
            unexplained_nulls(&s)
        );
    }
}

#[test]
fn a_name_that_cannot_name_a_file_is_refused_at_load() {
    for name in ["a/b", "..", ".hidden", "", "tab\there", "back\\\\slash"] {
        let text = format!("name = \"{name}\"\n{PD}");
        let err = scenario_result("bad", &text).expect_err(name);
        let msg = err.to_string();
        assert!(
            msg.contains("`name`") && msg.contains("bad.toml"),
            "{name}: {msg}"
        );
    }
    scenario_result("bad", &format!("name = \"run-1_b.2\"\n{PD}")).expect("a plain name");
}

#[test]
fn a_massless_robot_is_refused_at_set_up() {
    let text = "robot = \"../../tests/hostile/robots/massless.toml\"\nduration = 1.0\n[controller]\ntype = \"gravity_pd\"\n";
    let start = std::time::Instant::now();
    let err = match setup(text) {
        Ok(_) => panic!("a massless robot was set up"),
        Err(e) => e,
    };
    let msg = err.to_string();
    assert!(err.is_input(), "{msg}");
    assert!(
        msg.contains("`robot`") && msg.contains("massless.toml"),
        "{msg}"
    );
    assert!(
        msg.contains("not positive definite") && msg.contains("<inertial>"),
        "{msg}"
    );
    // In rigid mode the motor inertia alone makes M + B positive definite.
    setup(&format!("{text}[plant]\nmode = \"rigid\"\n")).expect("rigid: M + B > 0");
    assert!(start.elapsed().as_secs_f64() < 60.0);
}

/// The longest run of digits in `s`.
fn longest_number(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn bound_messages_keep_numbers_short() {
    // Joint damping 1e300 times the LWR's: a real eigenvalue near −1e300 1/s
    // (RK4); stiffness 1e300 times: modes near 1e152 rad/s (the
    // semi-implicit scheme treats the damping implicitly); the default rate.
    for (plant, integrator) in [
        ("damping_scale", "rate = 9000"),
        ("stiffness_scale", "method = \"semi_implicit\"\nrate = 9000"),
        ("damping_scale", ""),
    ] {
        let text = format!("{PD}\n[plant]\n{plant} = 1e300\n[integrator]\n{integrator}\n");
        let Err(err) = setup(&text) else {
            panic!("{plant} {integrator}: accepted");
        };
        let msg = err.to_string();
        assert!(msg.contains("stability bound"), "{msg}");
        assert!(longest_number(&msg) <= 12, "{msg}");
    }
}

#[test]
fn the_default_step_comes_from_the_robots_stability_bound() {
    // The LWR-like arm: RK4 bound 8.6 kHz, the next multiple of the 3 kHz
    // torque loop is 9 kHz.
    let sim = setup(PD).expect("builds");
    let s = {
        let mut sim = sim;
        sim.summary(0.0)
    };
    assert_eq!(s.step_from, "stability bound");
    assert!(s.dt <= s.dt_max);
    assert_eq!(s.rates.plant_hz, 9000.0);
    // A stiffer plant (K × 4: twice the frequencies): the default follows its
    // bound instead of failing against it.
    for (scale, method) in [(4.0, "rk4"), (4.0, "semi_implicit"), (0.25, "rk4")] {
        let text = format!(
            "{PD}\n[plant]\nstiffness_scale = {scale}\n[integrator]\nmethod = \"{method}\"\n"
        );
        let mut sim = setup(&text).unwrap_or_else(|e| panic!("{scale} {method}: {e}"));
        let s = sim.summary(0.0);
        let torque = s.rates.torque_hz;
        let m = (s.rates.plant_hz / torque).round();
        assert_eq!(
            s.rates.plant_hz,
            m * torque,
            "a multiple of the torque loop"
        );
        assert!(s.dt <= s.dt_max, "{scale} {method}: stable");
        assert!(
            m == 1.0 || 1.0 / ((m - 1.0) * torque) > s.dt_max,
            "{scale} {method}: the lowest stable multiple ({m} × {torque} Hz, bound {} Hz)",
            1.0 / s.dt_max
        );
        // The bound's own check accepts the chosen rate when it is given.
        let given = format!("{text}rate = {}\n", s.rates.plant_hz);
        setup(&given).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn long_runs_are_refused_in_memory_and_streamed_to_disk() {
    // 3e5 s at 1 kHz would need 3e8 rows: refused before the allocation
    // (which aborted the process).
    let long = PD.replace("duration = 0.3", "duration = 3e5");
    let sc = scenario("long", &long);
    match DynSimulator::new(&sc) {
        Err(SimError::LogTooLarge {
            rows,
            columns,
            limit,
            ..
        }) => {
            assert!(rows as f64 * columns as f64 > limit as f64);
            assert_eq!(limit, MAX_LOG_VALUES);
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("a 3e5 s log in memory"),
    }
    // Streamed, it sets up with a log of STREAM_ROWS rows.
    let sim = DynSimulator::with_log(&sc, LogMode::Stream).expect("a streamed log has no limit");
    assert!(sim.log().rows() == 0);
    // 1e14 s is 9e17 plant steps, beyond 2^53: refused in both modes.
    let sc = scenario("longer", &PD.replace("duration = 0.3", "duration = 1e14"));
    for mode in [LogMode::Memory, LogMode::Stream] {
        let err = DynSimulator::with_log(&sc, mode).err().expect("refused");
        let msg = err.to_string();
        assert!(msg.contains("`duration`") && msg.contains("2^53"), "{msg}");
    }
}

/// Peak heap bytes of a streamed run to disk of `duration` s.
fn peak_bytes(duration: f64) -> (u64, usize) {
    let text = format!(
        "name = \"stream\"\n{}",
        IMPEDANCE.replace("duration = 0.3", &format!("duration = {duration}"))
    );
    let sc = scenario("stream", &text);
    let dir = out_dir(&format!("stream-{duration}"));
    let mut rows = 0;
    let info = allocation_counter::measure(|| {
        let s = run_scenario::<7, AnyFactory>(&sc, &dir, &mut |_| {}).expect("runs");
        rows = s.rows;
    });
    let csv = std::fs::read_to_string(dir.join("stream.csv")).expect("csv");
    assert_eq!(csv.lines().count(), rows + 1, "every row reached the file");
    let _ = std::fs::remove_dir_all(&dir);
    (info.bytes_max, rows)
}

#[test]
fn a_streamed_log_keeps_memory_bounded() {
    let (short, short_rows) = peak_bytes(1.0);
    let (long, long_rows) = peak_bytes(6.0);
    assert_eq!((short_rows, long_rows), (1000, 6000));
    // 6000 rows of 82 values would be 3.9 MB in memory; streamed, the
    // peak is the set-up plus STREAM_ROWS rows, whatever the duration.
    let row_bytes = 82 * 8;
    eprintln!("peak heap: 1 s {short} B, 6 s {long} B; one row {row_bytes} B");
    assert!(long < short + 64 * 1024, "{long} vs {short}");
    assert!(long < (STREAM_ROWS * row_bytes) as u64 * 4, "{long}");
}

#[test]
fn a_summary_that_cannot_be_written_leaves_no_partial_file() {
    let sc = scenario("nosummary", &format!("name = \"nosummary\"\n{PD}"));
    let dir = out_dir("nosummary");
    // A folder where summary.json goes: the temporary file is written, the
    // rename onto it fails.
    std::fs::create_dir_all(dir.join("summary.json")).expect("dir");
    let err =
        run_scenario::<7, GravityPdFactory>(&sc, &dir, &mut |_| {}).expect_err("cannot write");
    assert!(matches!(err, SimError::Output { .. }), "{err}");
    assert!(!err.is_input());
    assert!(
        !dir.join("summary.json.partial").exists(),
        "a partial summary is left"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // The same for the CSV: no `.nosummary.csv.partial`, no CSV.
    let dir = out_dir("nocsv");
    std::fs::create_dir_all(dir.join("nosummary.csv")).expect("dir");
    let err =
        run_scenario::<7, GravityPdFactory>(&sc, &dir, &mut |_| {}).expect_err("cannot write");
    assert!(matches!(err, SimError::Output { .. }), "{err}");
    assert!(!dir.join(".nosummary.csv.partial").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_scenarios_keep_working_with_events_checked() {
    // The paper's null-space scenario switches projections online.
    let sc = Scenario::load(&root().join("scenarios/paper/nullspace.toml")).expect("loads");
    let run = Run::<7, AnyController<7>>::new::<AnyFactory>(&sc).expect("builds");
    assert!(run.event_errors.is_empty());
}
