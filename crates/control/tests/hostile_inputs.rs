//! The impedance controller under hostile inputs:
//!
//! - before any finite pose (no reset, a NaN first position) the fallback
//!   is zero torque, not the gravity torque of `q = 0`; after a reset it is
//!   the gravity torque of the reset pose;
//! - an `x_d` whose rotation is not a rotation matrix is rejected and
//!   flagged (and refused by `DynController::set_setpoint`);
//! - property: random NaN, infinite, huge and tiny values in `q`, `q̇`, `τ`,
//!   the wrench, the setpoint and the period, for every law, projection and
//!   damping design: no panic, a finite `τ_d` within the torque limits, a
//!   fallback exactly when the input is unusable or the cycle failed, no
//!   allocation, and a normal cycle again at the next valid input.

mod common;

use allocation_counter::measure;
use common::Rng as Lcg;
use common::*;
use impedance_control::{DynController, ImpedanceController, Input, Output};
use impedance_rbd::Placement;
use nalgebra::{SVector, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

type V7 = SVector<f64, 7>;

const LIMITS: [f64; 7] = [176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0];

fn limited_toml(law: &str, projection: &str, design: &str) -> String {
    format!(
        r#"
law = "{law}"
projection = "{projection}"
period = 0.001
[stiffness]
translational = [4000, 4000, 4000]
rotational = [300, 300, 300]
[damping]
design = "{design}"
xi = [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]
[nullspace]
stiffness = 10.0
damping = 2.0
[reduced_inertia]
motor_inertia = [3.1, 3.2, 2.01, 1.92, 0.776, 0.391, 0.399]
torque_gain = 4.0
[inertia_shaping]
lambda_d = [5, 5, 5, 0.1, 0.1, 0.1]
[limits]
torque = {LIMITS:?}
torque_rate = 5000.0
"#
    )
}

#[test]
fn without_a_finite_pose_the_fallback_is_zero_torque() {
    let model = panda();
    let g0 = gravity_torque(&model, &V7::zeros());
    assert!(max_abs(&g0) > 1.0, "g(0) of the Panda is not zero: {g0:?}");
    let cfg = config(&base_toml(""));
    let q0 = SVector::from_column_slice(&[0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]);
    let x_d = ee_pose(&model, &q0);
    let mut nan = Input::hold(q0, V7::zeros(), x_d);
    nan.q[0] = f64::NAN;
    // A fresh controller has no pose: zero torque, flagged.
    let mut ctrl = ImpedanceController::new(&model, &cfg).expect("config");
    let mut out = Output::default();
    ctrl.update(&nan, &mut out);
    assert!(out.diagnostics.fallback);
    assert_eq!(out.tau_d, V7::zeros(), "not g(0) = {g0:?}");
    // After a reset at q0, the gravity torque of q0.
    ctrl.reset(&q0, &V7::zeros());
    ctrl.update(&nan, &mut out);
    assert!(out.diagnostics.fallback);
    let g = gravity_torque(&model, &q0);
    assert!(
        (out.tau_d - g).abs().max() <= 1e-12 * max_abs(&g),
        "{:?}",
        out.tau_d
    );
    // A NaN velocity with a finite position: the position is the pose.
    let mut ctrl = ImpedanceController::new(&model, &cfg).expect("config");
    let mut nan_qd = Input::hold(q0, V7::zeros(), x_d);
    nan_qd.qd[3] = f64::NAN;
    ctrl.update(&nan_qd, &mut out);
    assert!(out.diagnostics.fallback);
    assert!((out.tau_d - g).abs().max() <= 1e-12 * max_abs(&g));
}

#[test]
fn an_x_d_that_is_not_a_rotation_is_rejected() {
    let model = lwr();
    let cfg = config(&base_toml(""));
    let q = lwr_q0();
    let x0 = ee_pose(&model, &q);
    let g = gravity_torque(&model, &q);
    for (what, rot, accepted) in [
        ("the rotation", x0.rot, true),
        ("rounded to f32", x0.rot.map(|x| f64::from(x as f32)), true),
        ("scaled by 1.01", x0.rot * 1.01, false),
        ("a reflection", -x0.rot, false),
        ("zero", nalgebra::Matrix3::zeros(), false),
    ] {
        let mut ctrl = ImpedanceController::new(&model, &cfg).expect("config");
        let out = step(&mut ctrl, &q, &V7::zeros(), &Placement::new(rot, x0.trans));
        assert_eq!(out.diagnostics.fallback, !accepted, "{what}");
        assert_eq!(
            out.diagnostics.rejected_inputs,
            u64::from(!accepted),
            "{what}"
        );
        if !accepted {
            assert!((out.tau_d - g).abs().max() <= 1e-12 * max_abs(&g), "{what}");
        }
    }
    // The runtime-DOF controller refuses it when it is set.
    let robot = repo("robots/lwr/lwr.toml");
    let mut dynamic =
        DynController::from_toml_str(&robot, &base_toml(""), "test").expect("controller");
    let scaled: Vec<f64> = (0..9).map(|k| 1.01 * x0.rot[(k / 3, k % 3)]).collect();
    let err = dynamic
        .set_setpoint(x0.trans.as_slice(), &scaled, None, None)
        .expect_err("not a rotation");
    assert!(err.to_string().contains("rotation"), "{err}");
}

/// Extreme values for an input signal.
const EXTREMES: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
    -1e300,
    1e155,
    -1e155,
    1e20,
    5e-324,
    -0.0,
    f64::MAX,
    1e-300,
];

/// One damage to an input: which signal (0..11), which entry, which value.
#[derive(Clone, Copy, Debug)]
struct Damage {
    signal: usize,
    entry: usize,
    value: f64,
}

fn damage(input: &mut Input<7>, d: Damage) {
    let v = d.value;
    match d.signal {
        0 => input.q[d.entry % 7] = v,
        1 => input.qd[d.entry % 7] = v,
        2 => input.tau[d.entry % 7] = v,
        3 => {
            let mut f = input.f_ext.unwrap_or_else(Vector6::zeros);
            f[d.entry % 6] = v;
            input.f_ext = Some(f);
        }
        4 => input.x_d.trans[d.entry % 3] = v,
        5 => input.x_d.rot[(d.entry % 3, (d.entry / 3) % 3)] = v,
        6 => input.v_d[d.entry % 6] = v,
        7 => input.a_d[d.entry % 6] = v,
        8 => input.f_cmd[d.entry % 6] = v,
        9 => input.dt = v,
        _ => input.t = v,
    }
}

fn damage_strategy() -> impl Strategy<Value = Damage> {
    (0..11usize, 0..9usize, prop::sample::select(&EXTREMES[..])).prop_map(
        |(signal, entry, value)| Damage {
            signal,
            entry,
            value,
        },
    )
}

const LAWS: [&str; 3] = ["passive", "inertia_shaping", "basic"];
const PROJECTIONS: [&str; 4] = ["none", "n1", "n2", "n3"];
const DESIGNS: [&str; 3] = ["constant", "factorization", "double_diagonalization"];

fn check(out: &Output<7>, what: &str) -> Result<(), TestCaseError> {
    for (i, t) in out.tau_d.iter().enumerate() {
        prop_assert!(t.is_finite(), "{what}: τ_d[{i}] = {t}");
        prop_assert!(
            t.abs() <= LIMITS[i],
            "{what}: |τ_d[{i}]| = {t} > {}",
            LIMITS[i]
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config({
        let mut c = Config::with_cases(96);
        c.failure_persistence = None;
        if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
            c.rng_seed = RngSeed::Fixed(0x5eed_c0de);
        }
        c
    })]

    #[test]
    fn hostile_inputs_give_a_bounded_torque_or_a_flagged_fallback(
        law in 0..3usize,
        projection in 0..4usize,
        design in 0..3usize,
        damages in prop::collection::vec(prop::collection::vec(damage_strategy(), 1..4), 1..4),
        seed in 0..1000u64,
    ) {
        let model = lwr();
        let cfg = config(&limited_toml(LAWS[law], PROJECTIONS[projection], DESIGNS[design]));
        let mut ctrl = ImpedanceController::new(&model, &cfg).expect("config");
        let mut rng = Lcg(seed);
        let q = lwr_q0() + rng.vec7(0.2);
        let x_d = ee_pose(&model, &q);
        let x_d = Placement::new(x_d.rot, x_d.trans + Vector3::new(0.02, -0.01, 0.03));
        let valid = |k: usize, rng: &mut Lcg| {
            let mut input = Input::hold(q + rng.vec7(0.01), rng.vec7(0.2), x_d);
            input.f_ext = Some(rng.vec6(5.0));
            input.t = k as f64 * 1e-3;
            input.dt = 1e-3;
            input
        };
        let mut out = Output::default();
        // The first cycle may set up; the ones after it must not allocate.
        ctrl.update(&valid(0, &mut rng), &mut out);
        check(&out, "first valid cycle")?;
        prop_assert!(!out.diagnostics.fallback);
        let mut k = 1;
        for burst in &damages {
            let mut input = valid(k, &mut rng);
            for d in burst {
                damage(&mut input, *d);
            }
            k += 1;
            let before = out.diagnostics.rejected_inputs + out.diagnostics.internal_failures;
            let info = measure(|| ctrl.update(&input, &mut out));
            prop_assert_eq!(info.count_total, 0, "allocated under {:?}", burst);
            check(&out, &format!("{burst:?}"))?;
            let after = out.diagnostics.rejected_inputs + out.diagnostics.internal_failures;
            // A fallback is counted, and only a fallback is.
            prop_assert_eq!(out.diagnostics.fallback, after > before, "{:?}", burst);
            // Non-finite signals the controller uses are always rejected.
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            let unusable = !(finite(input.q.as_slice())
                && finite(input.qd.as_slice())
                && input.f_ext.is_none_or(|f| finite(f.as_slice()))
                && finite(input.x_d.trans.as_slice())
                && finite(input.x_d.rot.as_slice())
                && finite(input.v_d.as_slice())
                && finite(input.a_d.as_slice())
                && finite(input.f_cmd.as_slice()));
            if unusable {
                prop_assert!(out.diagnostics.fallback, "{:?} accepted", burst);
            }
            // The next valid input is a normal cycle again.
            let next = valid(k, &mut rng);
            k += 1;
            let info = measure(|| ctrl.update(&next, &mut out));
            prop_assert_eq!(info.count_total, 0);
            check(&out, "recovery")?;
            prop_assert!(!out.diagnostics.fallback, "no recovery after {:?}", burst);
        }
    }
}
