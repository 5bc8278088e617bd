//! The runtime-DOF facade: the model on slices agrees with Pinocchio's
//! values in `fixtures/lwr.json`; a chain of another size dispatches to its
//! own model; lengths are checked; the controller on slices computes what
//! the typed controller computes, applies changes like it, and allocates
//! nothing per cycle.

mod common;

use common::repo;
use impedance_control::robot::load_robot;
use impedance_control::{
    BuildContext, Controller, ControllerFactory, DynController, DynError, DynModel, DynRobot,
    ImpedanceFactory, Input, Output,
};
use impedance_urdf::{load_model, LoadOptions};
use nalgebra::{Matrix6, SVector, Vector6};
use serde_json::Value;

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        x => vec![x.as_f64().expect("number")],
    }
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn the_model_on_slices_agrees_with_pinocchio() {
    let text = std::fs::read_to_string(repo("fixtures/lwr.json")).expect("fixture");
    let fixture: Value = serde_json::from_str(&text).expect("JSON");
    let mut model =
        DynModel::load(&repo("robots/lwr/lwr.urdf"), &LoadOptions::new("lwr_tcp")).expect("loads");
    assert_eq!(model.dof(), 7);
    let n = model.dof();
    let mut checked = 0;
    for case in fixture["cases"].as_array().expect("cases") {
        if case["singular"].as_bool() == Some(true) {
            continue;
        }
        let (q, qd, qdd, tau) = (
            flat(&case["q"]),
            flat(&case["qd"]),
            flat(&case["qdd"]),
            flat(&case["tau"]),
        );
        let r = &case["results"];
        let mut nn = vec![0.0; n * n];
        let mut v = vec![0.0; n];
        let mut six = vec![0.0; 6];
        let mut j = vec![0.0; 6 * n];
        let mut lambda = vec![0.0; 36];
        let (mut p, mut rot) = (vec![0.0; 3], vec![0.0; 9]);
        model.mass_matrix(&q, &mut nn).expect("M");
        assert!(rel(&nn, &flat(&r["M"])) < 1e-9);
        model.gravity(&q, &mut v).expect("g");
        assert!(rel(&v, &flat(&r["g"])) < 1e-9);
        model.nle(&q, &qd, &mut v).expect("nle");
        assert!(rel(&v, &flat(&r["nle"])) < 1e-9);
        model.coriolis(&q, &qd, &mut nn).expect("C");
        assert!(rel(&nn, &flat(&r["C"])) < 1e-9);
        model.rnea(&q, &qd, &qdd, &mut v).expect("rnea");
        assert!(rel(&v, &flat(&r["tau_rnea"])) < 1e-9);
        model.aba(&q, &qd, &tau, &mut v).expect("aba");
        assert!(rel(&v, &flat(&r["qdd_aba"])) < 1e-9);
        model.ee_pose(&q, &mut p, &mut rot).expect("pose");
        assert!(rel(&p, &flat(&r["ee_pose"]["position"])) < 1e-9);
        assert!(rel(&rot, &flat(&r["ee_pose"]["rotation"])) < 1e-9);
        model.jacobian(&q, &mut j).expect("J");
        assert!(rel(&j, &flat(&r["J"])) < 1e-9);
        model.jdot_qd(&q, &qd, &mut six).expect("J̇q̇");
        assert!(rel(&six, &flat(&r["Jdot_qd"])) < 1e-9);
        model.n1(&q, &mut nn).expect("N1");
        assert!(rel(&nn, &flat(&r["N1"])) < 1e-9);
        if r["Lambda"].is_array() {
            let tol = 1e-9_f64.max(1e-14 * r["cond_Lambda"].as_f64().unwrap_or(0.0));
            model.op_space_inertia(&q, &mut lambda).expect("Λ");
            assert!(rel(&lambda, &flat(&r["Lambda"])) < tol);
            model.n3(&q, &mut nn).expect("N3");
            assert!(rel(&nn, &flat(&r["N3"])) < tol);
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked} cases");
}

#[test]
fn a_shorter_chain_dispatches_to_its_own_size_and_lengths_are_checked() {
    let urdf = repo("robots/lwr/lwr.urdf");
    let mut model = DynModel::load(&urdf, &LoadOptions::new("lwr_link_4")).expect("loads");
    assert_eq!(model.dof(), 4);
    let typed = load_model::<4>(&urdf, &LoadOptions::new("lwr_link_4")).expect("typed");
    let q = [0.1, -0.4, 0.3, 1.2];
    let mut m = vec![0.0; 16];
    model.mass_matrix(&q, &mut m).expect("M");
    let mut data = typed.make_data();
    let expected = impedance_rbd::crba(&typed, &mut data, &SVector::from_column_slice(&q));
    assert!(rel(&m, expected.transpose().as_slice()) < 1e-15);
    let mut short = vec![0.0; 15];
    assert_eq!(
        model.mass_matrix(&q, &mut short),
        Err(DynError::Length {
            what: "out",
            expected: 16,
            found: 15
        })
    );
    assert!(matches!(
        model.gravity(&q[..3], &mut [0.0; 4]),
        Err(DynError::Length { what: "q", .. })
    ));
}

const CONFIG: &str = r#"
law = "passive"
projection = "n3"
[stiffness]
translational = [4000, 4000, 4000]
rotational = [300, 300, 300]
[damping]
design = "double_diagonalization"
xi = [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]
[nullspace]
stiffness = 10.0
damping = 1.0
[limits]
torque_rate = 2000.0
[smoothing]
stiffness = 0.05
"#;

#[test]
fn the_controller_on_slices_is_the_typed_controller() {
    let robot_file = repo("robots/lwr/lwr.toml");
    let mut dynamic = DynController::from_toml_str(&robot_file, CONFIG, "test").expect("builds");
    assert_eq!((dynamic.dof(), dynamic.type_name()), (7, "impedance"));
    let robot = load_robot::<7>(&robot_file).expect("robot");
    let ctx = BuildContext {
        model: &robot.model,
        robot: &robot.params,
        torque_loop: true,
        period: 1e-3,
    };
    let mut table: toml::Table = CONFIG.parse().expect("TOML");
    table.insert("type".into(), "impedance".into());
    let mut typed =
        <ImpedanceFactory as ControllerFactory<7>>::build(&ctx, &toml::Value::Table(table))
            .expect("typed");
    let q0 = common::lwr_q0();
    let mut x_d = common::ee_pose(&robot.model, &q0);
    x_d.trans.x += 0.03;
    let rot: Vec<f64> = (0..9).map(|k| x_d.rot[(k / 3, k % 3)]).collect();
    dynamic
        .set_setpoint(x_d.trans.as_slice(), &rot, None, None)
        .expect("setpoint");
    Controller::reset(&mut typed, &q0, &SVector::zeros());
    dynamic.reset(q0.as_slice(), &[0.0; 7]).expect("reset");
    let mut rng = common::Rng(5);
    let mut out = Output::default();
    let mut tau_d = [0.0; 7];
    let k_new = Matrix6::from_diagonal(&Vector6::new(2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0));
    let k_flat: Vec<f64> = k_new.transpose().iter().copied().collect();
    for k in 0..200 {
        if k == 50 {
            typed.set_stiffness(&k_new).expect("typed stiffness");
            dynamic.set_stiffness(&k_flat).expect("stiffness");
        }
        let (q, qd) = (q0 + rng.vec7(0.02), rng.vec7(0.2));
        let wrench = rng.vec6(3.0);
        let mut input = Input::hold(q, qd, x_d);
        input.t = k as f64 * 2e-3;
        input.dt = 2e-3;
        input.f_ext = Some(wrench);
        typed.update(&input, &mut out);
        dynamic
            .update(
                input.t,
                input.dt,
                q.as_slice(),
                qd.as_slice(),
                &[0.0; 7],
                Some(wrench.as_slice()),
                &mut tau_d,
            )
            .expect("update");
        assert_eq!(&tau_d[..], out.tau_d.as_slice(), "cycle {k}");
    }
    assert_eq!(dynamic.last_diagnostics(), out.diagnostics);
    let names = dynamic.diagnostic_names();
    let mut values = vec![0.0; names.len()];
    dynamic.diagnostics(&mut values).expect("diagnostics");
    assert!(values.iter().all(|x| x.is_finite()));
    assert!(matches!(
        dynamic.update(0.0, 0.0, &[0.0; 6], &[0.0; 7], &[0.0; 7], None, &mut tau_d),
        Err(DynError::Length { what: "q", .. })
    ));
    assert!(dynamic.set_damping(None, Some(&[-1.0; 6])).is_err());
}

#[test]
fn a_cycle_on_slices_does_not_allocate() {
    let mut c =
        DynController::from_toml_str(&repo("robots/lwr/lwr.toml"), CONFIG, "test").expect("builds");
    let q0 = common::lwr_q0();
    let mut tau_d = [0.0; 7];
    let wrench = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    c.update(
        0.0,
        1e-3,
        q0.as_slice(),
        &[0.0; 7],
        &[0.0; 7],
        None,
        &mut tau_d,
    )
    .expect("first");
    let info = allocation_counter::measure(|| {
        for k in 0..500 {
            let mut q = q0;
            q[1] += 1e-4 * k as f64;
            c.update(
                k as f64 * 1e-3,
                1e-3,
                q.as_slice(),
                &[0.0; 7],
                &[0.0; 7],
                Some(&wrench),
                &mut tau_d,
            )
            .expect("update");
            c.update_stamped(None, q.as_slice(), &[0.0; 7], None, None, &mut tau_d)
                .expect("stamped");
        }
    });
    assert_eq!(info.count_total, 0);
    assert!(tau_d.iter().all(|x| x.is_finite()));
}

#[test]
fn the_model_s_limits_are_the_urdf_s() {
    let text = std::fs::read_to_string(repo("fixtures/lwr.json")).expect("fixture");
    let fixture: Value = serde_json::from_str(&text).expect("JSON");
    let model =
        DynModel::load(&repo("robots/lwr/lwr.urdf"), &LoadOptions::new("lwr_tcp")).expect("loads");
    let limits = model.limits();
    let lim = &fixture["joint_limits"];
    assert_eq!(limits.len(), 7);
    for (i, l) in limits.iter().enumerate() {
        assert!((l.lower - lim["lower"][i].as_f64().expect("lower")).abs() < 1e-12);
        assert!((l.upper - lim["upper"][i].as_f64().expect("upper")).abs() < 1e-12);
        assert_eq!(l.effort, lim["effort"][i].as_f64().expect("effort"));
    }
    assert_eq!(model.ee_frame_name(), "lwr_tcp");
}

/// The robot file's own numbers, read with the TOML parser.
fn robot_file_values(key: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(repo("robots/lwr/lwr.toml")).expect("robot file");
    let table: toml::Table = text.parse().expect("TOML");
    let (section, name) = key.split_once('.').expect("dotted");
    table[section][name]
        .as_array()
        .expect("array")
        .iter()
        .map(|v| {
            v.as_float()
                .or(v.as_integer().map(|i| i as f64))
                .expect("number")
        })
        .collect()
}

#[test]
fn a_robot_on_slices_has_the_robot_file_s_parameters() {
    let robot = DynRobot::load(&repo("robots/lwr/lwr.toml")).expect("loads");
    assert_eq!((robot.dof(), robot.name()), (7, "lwr"));
    let q0: Vec<f64> = robot_file_values("initial.q_deg")
        .iter()
        .map(|d| d.to_radians())
        .collect();
    assert_eq!(robot.q0(), &q0[..]);
    for (name, key) in [
        ("motor_inertia", "joints.motor_inertia"),
        ("stiffness", "joints.stiffness"),
        ("damping", "joints.damping"),
        ("tau_max", "joints.tau_max"),
        ("k_t", "torque_loop.k_t"),
        ("k_s", "torque_loop.k_s"),
    ] {
        assert_eq!(
            robot.joint_parameter(name).expect(name),
            &robot_file_values(key)[..]
        );
    }
    let vmax: Vec<f64> = robot_file_values("joints.velocity_max_deg")
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let got = robot.joint_parameter("velocity_max").expect("velocity");
    assert!(got.iter().zip(&vmax).all(|(a, b)| (a - b).abs() < 1e-12));
    assert!(robot.joint_parameter("gear_ratio").is_none());
    for name in DynRobot::JOINT_PARAMETERS {
        assert_eq!(robot.joint_parameter(name).expect(name).len(), 7);
    }
    let mut model = robot.model();
    assert_eq!(model.ee_frame_name(), "lwr_tcp");
    let mut m = vec![0.0; 49];
    model.mass_matrix(robot.q0(), &mut m).expect("M");
    let typed = common::lwr();
    let mut data = typed.make_data();
    let q0 = SVector::<f64, 7>::from_column_slice(robot.q0());
    let expected = impedance_rbd::crba(&typed, &mut data, &q0);
    assert!(rel(&m, expected.transpose().as_slice()) < 1e-15);
    let e = DynRobot::load(&repo("robots/lwr/lwr.urdf")).expect_err("a URDF is no robot file");
    assert!(e.to_string().contains("lwr.urdf"), "{e}");
}

/// The controller of a model alone is that of the robot file with no motor
/// inertia in `M̄` (so `M̄ = M`), cycle by cycle.
#[test]
fn a_controller_for_a_model_alone_uses_the_rigid_body_inertia() {
    let robot_file = repo("robots/lwr/lwr.toml");
    let model =
        DynModel::load(&repo("robots/lwr/lwr.urdf"), &LoadOptions::new("lwr_tcp")).expect("loads");
    let config: toml::Value = toml::Value::Table(CONFIG.parse().expect("TOML"));
    let mut rigid = DynController::for_model(&model, &config).expect("rigid");
    let with_b = format!("{CONFIG}\n[reduced_inertia]\nmotor_inertia = 0.0\n");
    let mut zero_b = DynController::from_toml_str(&robot_file, &with_b, "test").expect("B = 0");
    let q0 = common::lwr_q0();
    let mut x_d = [0.0; 3];
    let mut rot = [0.0; 9];
    let mut m = model.clone();
    m.ee_pose(q0.as_slice(), &mut x_d, &mut rot).expect("pose");
    x_d[2] += 0.02;
    for c in [&mut rigid, &mut zero_b] {
        c.set_setpoint(&x_d, &rot, None, None).expect("setpoint");
        c.reset(q0.as_slice(), &[0.0; 7]).expect("reset");
    }
    let mut rng = common::Rng(11);
    let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
    let mut differs_from_robot = false;
    let mut robot = DynController::from_toml_str(&robot_file, CONFIG, "test").expect("robot");
    robot
        .set_setpoint(&x_d, &rot, None, None)
        .expect("setpoint");
    robot.reset(q0.as_slice(), &[0.0; 7]).expect("reset");
    let mut r = [0.0; 7];
    for k in 0..100 {
        let (q, qd) = (q0 + rng.vec7(0.02), rng.vec7(0.2));
        let t = k as f64 * 1e-3;
        rigid
            .update(
                t,
                1e-3,
                q.as_slice(),
                qd.as_slice(),
                &[0.0; 7],
                None,
                &mut a,
            )
            .expect("rigid");
        zero_b
            .update(
                t,
                1e-3,
                q.as_slice(),
                qd.as_slice(),
                &[0.0; 7],
                None,
                &mut b,
            )
            .expect("zero B");
        robot
            .update(
                t,
                1e-3,
                q.as_slice(),
                qd.as_slice(),
                &[0.0; 7],
                None,
                &mut r,
            )
            .expect("robot");
        assert_eq!(a, b, "cycle {k}");
        differs_from_robot |= a != r;
    }
    assert!(differs_from_robot, "B of the robot file has no effect");
}

/// Time stamps: without `t` the cycles advance by the configured period;
/// with `t` the period is the difference of the stamps.
#[test]
fn stamped_cycles_measure_their_period() {
    let robot_file = repo("robots/lwr/lwr.toml");
    let text = format!("period = 2e-3\n{CONFIG}");
    let mut stamped = DynController::from_toml_str(&robot_file, &text, "test").expect("builds");
    let mut explicit = stamped.clone();
    assert_eq!(stamped.period(), 2e-3);
    let q0 = common::lwr_q0();
    let mut x_d = [0.0; 3];
    let mut rot = [0.0; 9];
    let mut model =
        DynModel::load(&repo("robots/lwr/lwr.urdf"), &LoadOptions::new("lwr_tcp")).expect("loads");
    model
        .ee_pose(q0.as_slice(), &mut x_d, &mut rot)
        .expect("pose");
    stamped.hold(q0.as_slice()).expect("hold");
    assert_eq!(stamped.setpoint(), (x_d, rot));
    x_d[0] += 0.03;
    for c in [&mut stamped, &mut explicit] {
        c.set_setpoint(&x_d, &rot, None, None).expect("setpoint");
        c.reset(q0.as_slice(), &[0.0; 7]).expect("reset");
    }
    let mut rng = common::Rng(3);
    let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
    let stamps = [
        None,
        None,
        None,
        Some(0.0105),
        Some(0.0105),
        Some(0.02),
        None,
    ];
    let expected_t = [0.0, 2e-3, 4e-3, 0.0105, 0.0105, 0.02, 0.02 + 2e-3];
    let expected_dt = [
        -1.0,
        2e-3,
        2e-3,
        0.0105 - 4e-3,
        -1.0,
        0.02 - 0.0105,
        (0.02 + 2e-3) - 0.02,
    ];
    for k in 0..stamps.len() {
        let (q, qd) = (q0 + rng.vec7(0.02), rng.vec7(0.2));
        stamped
            .update_stamped(stamps[k], q.as_slice(), qd.as_slice(), None, None, &mut a)
            .expect("stamped");
        explicit
            .update(
                expected_t[k],
                expected_dt[k],
                q.as_slice(),
                qd.as_slice(),
                &[0.0; 7],
                None,
                &mut b,
            )
            .expect("explicit");
        assert_eq!(a, b, "cycle {k}");
    }
    assert!(stamped
        .update_stamped(None, &[0.0; 6], &[0.0; 7], None, None, &mut a)
        .is_err());
}

#[test]
fn errors_name_their_key() {
    let robot_file = repo("robots/lwr/lwr.toml");
    let key = |text: &str| {
        DynController::from_toml_str(&robot_file, text, "cfg")
            .expect_err(text)
            .key()
    };
    assert_eq!(
        key("[damping]\nzeta = 1.0\n").as_deref(),
        Some("damping.zeta")
    );
    assert_eq!(
        key("[damping]\nxi = \"a\"\n").as_deref(),
        Some("damping.xi")
    );
    assert_eq!(key("law = 3\n").as_deref(), Some("law"));
    assert_eq!(key("bogus = 3\n").as_deref(), Some("bogus"));
    let out_of_range = CONFIG
        .replace("double_diagonalization", "factorization")
        .replace("xi = [0.3,", "xi = [1.5,");
    assert_eq!(key(&out_of_range).as_deref(), Some("damping.xi[0]"));
    assert_eq!(key("law = = 3\n"), None, "a syntax error names no key");
    assert_eq!(
        DynError::Length {
            what: "qd",
            expected: 7,
            found: 6
        }
        .key()
        .as_deref(),
        Some("qd")
    );
    use impedance_control::config::toml_error_key;
    assert_eq!(
        toml_error_key("TOML parse error at line 3, column 1\n  |\n3 | zeta = 1\n  | ^^^^\nunknown field `zeta`, expected one of `design`").as_deref(),
        Some("zeta")
    );
    assert_eq!(
        toml_error_key("missing field `robot`").as_deref(),
        Some("robot")
    );
    assert_eq!(toml_error_key("expected `=`"), None);
}

/// A robot file with no joints or more than the build handles: the error
/// names the file.
#[test]
fn an_unsupported_joint_count_names_the_robot_file() {
    let dir = std::env::temp_dir().join(format!("impedance-dof-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for n in [0, impedance_control::dof::MAX_DOF + 1] {
        let list = |x: f64| format!("[{}]", vec![x.to_string(); n].join(", "));
        let text = format!(
            "name = \"odd\"\nurdf = \"odd.urdf\"\nee_frame = \"tool\"\n[initial]\nq = {}\n\
             [joints]\nmotor_inertia = {}\nstiffness = {}\ndamping = {}\ncoulomb = {}\n\
             viscous = {}\nfriction_smoothing = 0.01\ntau_max = {}\nvelocity_max_deg = {}\n\
             [torque_loop]\nk_t = {}\nk_s = {}\n",
            list(0.0),
            list(0.1),
            list(1000.0),
            list(1.0),
            list(0.0),
            list(0.0),
            list(100.0),
            list(100.0),
            list(1.0),
            list(0.0)
        );
        let path = dir.join(format!("odd{n}.toml"));
        std::fs::write(&path, text).expect("writes");
        let config: toml::Value = toml::from_str(
            "type = \"impedance\"\n[stiffness]\ntranslational = [1000, 1000, 1000]\nrotational = [50, 50, 50]\n",
        )
        .expect("toml");
        let Err(e) = DynController::from_toml_value(&path, &config) else {
            panic!("{n} joints accepted");
        };
        let msg = e.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        let what = if n == 0 {
            "no movable joint".to_string()
        } else {
            format!("{n} joints")
        };
        assert!(msg.contains(&what), "{msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
