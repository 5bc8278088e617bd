//! `run_scenario`: the CSV and `summary.json`, fault reports, and no CSV
//! after a failed run.

mod support;

use impedance_sim::{run_scenario, GravityPdFactory, Scenario, SimError};
use support::{root, scenario};

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("impedance-sim-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn faults_scenario_writes_csv_and_summary() {
    let sc = Scenario::load(&root().join("scenarios/sim/faults.toml")).expect("loads");
    let dir = out_dir("faults");
    let mut calls = 0;
    let s = run_scenario::<7, GravityPdFactory>(&sc, &dir, &mut |_| calls += 1).expect("runs");
    assert!(calls >= 90, "progress reported {calls} times");
    let csv = std::fs::read_to_string(dir.join("faults.csv")).expect("csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("header");
    assert!(header.starts_with("t[s],q1[rad],"));
    assert!(
        header.contains("tau_m7[N*m]")
            && header.contains("e_rz[rad]")
            && header.contains("pd_e_pos_norm[m]")
    );
    let cols = header.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4000, "4 s at 1 kHz: t = 0 to 3.999 s");
    assert!(rows.iter().all(|r| r.split(',').count() == cols));
    // No temporary file is left.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("json"))
            .expect("valid json");
    assert_eq!(json["status"], "completed");
    assert_eq!(json["rows"], 4000);
    // What happened: 5 lost cycles from 2.5 s; the spike lasted 3 torque
    // samples; the frozen J2 torque sensor 100 ms at 3 kHz = 300 samples;
    // the lowered J2 limit saturated tau_m.
    assert_eq!(s.lost_cycles, 5);
    let count = |kind: &str| {
        s.faults
            .iter()
            .filter(|f| f.kind == kind)
            .map(|f| f.count)
            .collect::<Vec<_>>()
    };
    assert_eq!(count("lost_cycle"), vec![5]);
    assert_eq!(count("torque_spike"), vec![3]);
    assert_eq!(count("torque_dropout"), vec![300, 150]);
    assert_eq!(count("stuck_position"), vec![600]);
    let sat = s
        .saturation
        .iter()
        .find(|r| r.joint == 2)
        .expect("J2 saturated");
    assert!(sat.count > 0 && sat.first.expect("time") >= 3.0 && sat.last.expect("time") < 3.2);
    assert_eq!(json["saturation"][0]["joint"], 2);
    assert_eq!(json["faults"].as_array().expect("faults").len(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_run_leaves_no_csv() {
    // Velocities so large that the dynamics overflow at the first step.
    let text = r#"
name = "blowup"
robot = "../../robots/lwr/lwr.toml"
duration = 0.1
[initial]
qd = [1e200, 0, 0, 0, 0, 0, 0]
[integrator]
method = "rk4"
rate = 9000
[controller]
type = "gravity_pd"
"#;
    let sc = scenario("blowup", text);
    let dir = out_dir("blowup");
    std::fs::create_dir_all(&dir).expect("dir");
    // A stale result under the final name must not survive a failed run.
    std::fs::write(dir.join("blowup.csv"), "stale").expect("write");
    let err = run_scenario::<7, GravityPdFactory>(&sc, &dir, &mut |_| {}).expect_err("must fail");
    assert!(matches!(err, SimError::NonFinite { .. }), "{err}");
    assert!(err.to_string().contains("non-finite"));
    assert!(!dir.join("blowup.csv").exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("json"))
            .expect("valid json");
    assert_eq!(json["status"], "failed");
    assert!(json["error"]
        .as_str()
        .expect("error")
        .contains("non-finite"));
    let _ = std::fs::remove_dir_all(&dir);
}
