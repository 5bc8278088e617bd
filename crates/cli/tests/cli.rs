//! The `impedance` binary end to end: `inspect` reproduces the Pinocchio
//! fixtures through its JSON output, bad input exits with code 2 and a
//! message naming the file, element and value, and `bench dynamics --json`
//! prints every algorithm.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn impedance(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_impedance"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("binary runs")
}

fn max_rel(a: &Value, b: &Value) -> f64 {
    fn flat(v: &Value, out: &mut Vec<f64>) {
        match v {
            Value::Array(xs) => xs.iter().for_each(|x| flat(x, out)),
            Value::Number(n) => out.push(n.as_f64().expect("f64")),
            Value::Object(m) => m.values().for_each(|x| flat(x, out)),
            _ => {}
        }
    }
    let (mut x, mut y) = (Vec::new(), Vec::new());
    flat(a, &mut x);
    flat(b, &mut y);
    assert_eq!(x.len(), y.len(), "shapes differ: {a} vs {b}");
    let scale = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
    x.iter()
        .zip(&y)
        .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()))
        / scale
}

#[test]
fn inspect_reproduces_the_fixture() {
    let fixture = root().join("fixtures/rail_arm.json");
    let fx: Value =
        serde_json::from_str(&std::fs::read_to_string(&fixture).expect("read")).expect("json");
    let out = impedance(&[
        "inspect",
        "--urdf",
        "tests/urdf/rail_arm.urdf",
        "--ee",
        fx["ee_frame"].as_str().expect("ee"),
        "--cases",
        "fixtures/rail_arm.json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(got["joint_names"], fx["joint_names"]);
    let cases = got["cases"].as_array().expect("cases");
    assert_eq!(cases.len(), fx["cases"].as_array().expect("cases").len());
    for (mine, theirs) in cases.iter().zip(fx["cases"].as_array().expect("cases")) {
        assert_eq!(mine["id"], theirs["id"]);
        let (r, t) = (&mine["results"], &theirs["results"]);
        for field in [
            "M", "g", "nle", "C", "tau_rnea", "qdd_aba", "ee_pose", "J", "Jdot_qd",
        ] {
            let e = max_rel(&r[field], &t[field]);
            assert!(e < 1e-9, "case {} {field}: {e:e}", mine["id"]);
        }
        assert_eq!(r["Lambda"].is_null(), t["Lambda"].is_null());
        assert_eq!(r["N3"].is_null(), t["N3"].is_null());
        if !t["Lambda"].is_null() {
            let tol = (1e-14 * t["cond_Lambda"].as_f64().expect("cond")).max(1e-9);
            assert!(max_rel(&r["Lambda"], &t["Lambda"]) < tol);
            assert!(max_rel(&r["N3"], &t["N3"]) < tol);
            assert!(max_rel(&r["N1"], &t["N1"]) < 1e-9);
        }
    }
}

fn expect_bad_input(args: &[&str], must_contain: &[&str]) {
    let out = impedance(args);
    assert_eq!(out.status.code(), Some(2), "exit code for {args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    for s in must_contain {
        assert!(err.contains(s), "stderr of {args:?} lacks `{s}`: {err}");
    }
}

#[test]
fn bad_input_exits_with_2_and_names_it() {
    let dir = std::env::temp_dir().join(format!("impedance-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    // A wrong-length vector in a case.
    let mut fx: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/panda.json")).expect("read"),
    )
    .expect("json");
    let qd = fx["cases"][3]["qd"].as_array_mut().expect("qd");
    qd.pop();
    let id = fx["cases"][3]["id"].to_string();
    let bad_cases = dir.join("bad_cases.json");
    std::fs::write(&bad_cases, fx.to_string()).expect("write");
    let bad = bad_cases.to_str().expect("utf8");
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            "robots/panda/panda.urdf",
            "--ee",
            "panda_hand_tcp",
            "--cases",
            bad,
        ],
        &["bad_cases.json", &format!("case {id}"), "`qd`", "6 values"],
    );
    // A NaN in a joint origin.
    let urdf = std::fs::read_to_string(root().join("tests/urdf/rail_arm.urdf")).expect("read");
    let first = urdf.find("xyz=\"").expect("an origin") + 5;
    let mut broken = urdf.clone();
    broken.insert_str(first, "nan ");
    let end = broken[first + 4..].find('"').expect("quote") + first + 4;
    let value: Vec<&str> = broken[first + 4..end].split_whitespace().collect();
    broken.replace_range(first..end, &format!("nan {} {}", value[1], value[2]));
    let nan_urdf = dir.join("nan.urdf");
    std::fs::write(&nan_urdf, broken).expect("write");
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            nan_urdf.to_str().expect("utf8"),
            "--ee",
            "tool",
            "--cases",
            "fixtures/rail_arm.json",
        ],
        &["nan.urdf", "NaN"],
    );
    // An unknown frame, a missing file, a bad lock.
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            "robots/panda/panda.urdf",
            "--ee",
            "no_such_link",
            "--cases",
            "fixtures/panda.json",
        ],
        &["panda.urdf", "no_such_link"],
    );
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            "robots/nope.urdf",
            "--ee",
            "x",
            "--cases",
            "fixtures/panda.json",
        ],
        &["robots/nope.urdf"],
    );
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            "robots/panda/panda.urdf",
            "--ee",
            "panda_hand_tcp",
            "--lock",
            "panda_joint9=0.1",
            "--cases",
            "fixtures/panda.json",
        ],
        &["panda_joint9"],
    );
    expect_bad_input(
        &[
            "bench",
            "dynamics",
            "--urdf",
            "robots/panda/panda.urdf",
            "--ee",
            "panda_hand_tcp",
            "--lock",
            "x=abc",
        ],
        &["abc"],
    );
    // A cases file that is not JSON.
    let not_json = dir.join("not.json");
    std::fs::write(&not_json, "{ cases: [").expect("write");
    expect_bad_input(
        &[
            "inspect",
            "--urdf",
            "robots/panda/panda.urdf",
            "--ee",
            "panda_hand_tcp",
            "--cases",
            not_json.to_str().expect("utf8"),
        ],
        &["not.json", "JSON"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_dynamics_json_lists_every_algorithm() {
    let out = impedance(&[
        "bench",
        "dynamics",
        "--urdf",
        "robots/lwr/lwr.urdf",
        "--ee",
        "lwr_tcp",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(v["robot"].is_string());
    for k in [
        "fk",
        "jacobian",
        "jdot_qd",
        "rnea",
        "gravity",
        "nle",
        "crba",
        "coriolis",
        "forward_dynamics",
        "lambda",
        "n3",
        "all_terms",
    ] {
        let ns = v["ns"][k].as_f64().unwrap_or(f64::NAN);
        assert!(ns > 0.0 && ns.is_finite(), "{k}: {}", v["ns"][k]);
    }
}

#[test]
fn bench_sim_json_reports_the_method_the_reference_error_and_the_split() {
    let out = impedance(&["bench", "sim", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for k in [
        "ns_per_step",
        "realtime_factor",
        "max_q_error_rad",
        "plant_hz",
    ] {
        assert!(v[k].as_f64().is_some_and(|x| x > 0.0), "{k}: {v}");
    }
    assert_eq!(v["method"], "ros2");
    assert_eq!(v["plant_hz"].as_f64(), Some(3000.0));
    // RK4 at 36 kHz is an independent reference: ROS2 at 3 kHz stays close.
    let e = v["max_q_error_vs_fine_rk4_rad"].as_f64().expect("error");
    assert!(e > 0.0 && e < 1.2e-5, "{e}");
    for k in ["plant", "torque_loop", "controller", "logging"] {
        assert!(
            v["wall_split_s"][k].as_f64().is_some_and(|x| x > 0.0),
            "{k}: {v}"
        );
    }
    // RK4 on request, at its own default step (9 kHz on this arm).
    let out = impedance(&["bench", "sim", "--json", "--method", "rk4"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["method"], "rk4");
    assert_eq!(v["plant_hz"].as_f64(), Some(9000.0));
    let bad = impedance(&["bench", "sim", "--method", "euler"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("euler"));
}

#[test]
fn bench_sim_parallel_reports_runs_per_second_and_scaling() {
    let out = impedance(&["bench", "sim", "--parallel", "--runs", "2", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["runs"].as_u64(), Some(2));
    assert!(v["cores"].as_u64().is_some_and(|c| c >= 1));
    for k in ["runs_per_s_1_core", "runs_per_s_all_cores", "scaling"] {
        assert!(v[k].as_f64().is_some_and(|x| x > 0.0), "{k}: {v}");
    }
}
