//! Friction compensation in the joint torque loop, on one LWR joint (joint
//! 1 of `robots/lwr/lwr.toml`: B = 3.1 kg·m², F_c = 11.9 N·m,
//! F_v = 14.4 N·m·s/rad, ε = 0.01 rad/s) with its motor on a joint spring
//! K = 15000 N·m/rad to a held link, the torque loop (3) at 3 kHz and the
//! motor integrated by RK4 at 9 kHz between the ticks.
//!
//! The passivity of the friction observer is checked against the storage
//! function of `impedance_control::friction`, computed here independently
//! from the friction law by bisection and quadrature: the energy that
//! friction and compensation supply to the motor never exceeds the initial
//! storage, over a long hold and over motions, when `L (B − B_n) ≤ F_v`,
//! and does exceed it when the condition is broken.

use impedance_control::{
    FrictionCompensation, FrictionCompensationParams, JointTorqueController, TorqueLoopInput,
};
use nalgebra::SVector;

const B: f64 = 3.1;
const FC: f64 = 11.9;
const FV: f64 = 14.4;
const EPS: f64 = 0.01;
const K: f64 = 15000.0;
const K_T: f64 = 4.0;
const K_S: f64 = 0.045;
const H: f64 = 1.0 / 3000.0;
const SUBSTEPS: usize = 3;

/// The plant's motor friction `F_v v + F_c tanh(v/ε)`, N·m.
fn friction(v: f64) -> f64 {
    FV * v + FC * (v / EPS).tanh()
}

fn params(mode: FrictionCompensation, gain: f64, b_n: f64) -> FrictionCompensationParams<1> {
    FrictionCompensationParams {
        mode,
        coulomb: SVector::repeat(FC),
        viscous: SVector::repeat(FV),
        smoothing: 0.05,
        observer_gain: gain,
        nominal_inertia: SVector::repeat(b_n),
    }
}

/// One sample per torque-loop tick.
struct Tick {
    /// Motor velocity, rad/s.
    theta_dot: f64,
    /// The compensation torque applied over the next period, N·m.
    tau_hat: f64,
    /// Energy supplied to the motor by friction and compensation so far, J.
    supplied: f64,
    /// Energy dissipated by the plant's friction so far, J.
    dissipated: f64,
}

/// Runs the joint for `duration` s with the desired torque `tau_d(t)`,
/// starting at rest with the spring unloaded; the friction parameters of
/// the plant are scaled by `plant_friction`.
fn simulate(
    comp: FrictionCompensationParams<1>,
    plant_friction: f64,
    duration: f64,
    tau_d: impl Fn(f64) -> f64,
) -> Vec<Tick> {
    let mut tl = JointTorqueController::<1>::with_compensation(
        SVector::repeat(K_T),
        SVector::repeat(K_S),
        comp,
    );
    // State: θ, θ̇, supplied energy, dissipated energy.
    let mut x = [0.0_f64; 4];
    let mut tau_m_prev = 0.0;
    let mut ticks = Vec::new();
    let n = (duration / H).round() as usize;
    for k in 0..n {
        let t = k as f64 * H;
        let (theta, theta_dot) = (x[0], x[1]);
        let input = TorqueLoopInput {
            tau_d: SVector::repeat(tau_d(t)),
            tau: SVector::repeat(K * theta),
            tau_dot: SVector::repeat(K * theta_dot),
            theta_dot: SVector::repeat(theta_dot),
            tau_m_applied: SVector::repeat(tau_m_prev),
            dt: H,
        };
        let tau_m = tl.command(&input)[0];
        let tau_hat = tl.compensation_torque()[0];
        ticks.push(Tick {
            theta_dot,
            tau_hat,
            supplied: x[2],
            dissipated: x[3],
        });
        let f = |s: &[f64; 4]| {
            let tf = plant_friction * friction(s[1]);
            [
                s[1],
                (tau_m - K * s[0] - tf) / B,
                s[1] * (tau_hat - tf),
                s[1] * tf,
            ]
        };
        let h = H / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let k1 = f(&x);
            let x2 = std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]);
            let k2 = f(&x2);
            let x3 = std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]);
            let k3 = f(&x3);
            let x4 = std::array::from_fn(|i| x[i] + h * k3[i]);
            let k4 = f(&x4);
            x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        tau_m_prev = tau_m;
    }
    ticks
}

/// The observer's storage `W(r) = (1/L) ∫₀^r f̃⁻¹(s) ds`, with
/// `f̃(v) = τ_f(v) + L (B_n − B) v` inverted by bisection and the integral
/// by Simpson's rule, J.
fn storage(r: f64, gain: f64, b_n: f64) -> f64 {
    let f_tilde = |v: f64| friction(v) + gain * (b_n - B) * v;
    let inverse = |s: f64| {
        let (mut lo, mut hi) = (-1e3, 1e3);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f_tilde(mid) < s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let n = 100;
    let h = r / n as f64;
    let mut sum = inverse(0.0) + inverse(r);
    for i in 1..n {
        sum += inverse(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0 / gain
}

/// A hold: the torque loop holds 40 N·m, the motor creeps to rest.
fn hold(t: f64) -> f64 {
    40.0 * (t > 0.01) as u8 as f64
}

/// Motions: a slow and a fast sine through zero velocity and a reversal
/// (the motor speeds reach about 1 rad/s).
fn motion(t: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    60.0 * (tau * 0.7 * t).sin() + 25.0 * (tau * 9.0 * t).sin() + 10.0 * (tau * 31.0 * t).sin()
}

/// The largest excess of `E(t) + W(r(t)) − W(r(0))` over the run, and the
/// energy the friction dissipated, J.
fn storage_excess(ticks: &[Tick], gain: f64, b_n: f64) -> (f64, f64) {
    let r = |k: &Tick| k.tau_hat + gain * (b_n - B) * k.theta_dot;
    let w0 = storage(r(&ticks[0]), gain, b_n);
    // W is evaluated every 30th tick (it is a quadrature).
    let excess = ticks
        .iter()
        .step_by(30)
        .map(|k| k.supplied + storage(r(k), gain, b_n) - w0)
        .fold(f64::NEG_INFINITY, f64::max);
    (excess, ticks.last().map_or(0.0, |k| k.dissipated))
}

#[test]
fn the_observer_never_supplies_more_than_its_storage() {
    // L (B − B_n) ≤ F_v: matched, larger, and smaller by 0.9 F_v / L.
    let gain = 300.0;
    for b_n in [B, 1.3 * B, B - 0.9 * FV / gain] {
        for (name, input, duration) in [
            ("hold", &hold as &dyn Fn(f64) -> f64, 10.0),
            ("motion", &motion, 4.0),
        ] {
            let ticks = simulate(
                params(FrictionCompensation::Observer, gain, b_n),
                1.0,
                duration,
                input,
            );
            let (excess, dissipated) = storage_excess(&ticks, gain, b_n);
            let supplied_max = ticks
                .iter()
                .map(|k| k.supplied)
                .fold(f64::NEG_INFINITY, f64::max);
            // The observer starts at rest with τ̂ = 0: W(r(0)) = 0.
            assert!(
                supplied_max <= 1e-3 * dissipated.max(1e-3),
                "{name}, B_n = {b_n}: supplied {supplied_max} J (dissipated {dissipated} J)"
            );
            assert!(
                excess <= 1e-3 * dissipated.max(1e-3),
                "{name}, B_n = {b_n}: E + W − W(0) reaches {excess} J (dissipated {dissipated} J)"
            );
        }
    }
}

#[test]
fn an_observer_below_the_passivity_bound_supplies_energy() {
    // L (B − B_n) = 300 × 1.55 = 465 N·m·s/rad ≫ F_v = 14.4: the observer
    // adds a negative damper at speed and pumps energy into fast motion.
    let gain = 300.0;
    let b_n = 0.5 * B;
    let ticks = simulate(
        params(FrictionCompensation::Observer, gain, b_n),
        1.0,
        4.0,
        motion,
    );
    let supplied_max = ticks
        .iter()
        .map(|k| k.supplied)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(supplied_max > 1.0, "supplied at most {supplied_max} J");
}

#[test]
fn the_feedforward_is_passive_with_an_exact_model_and_not_when_it_overestimates() {
    // ε_ff = 0.05 ≥ ε: θ̇ (τ̂ − τ_f) ≤ 0 at every instant.
    for (name, input, duration) in [
        ("hold", &hold as &dyn Fn(f64) -> f64, 10.0),
        ("motion", &motion, 4.0),
    ] {
        let ticks = simulate(
            params(FrictionCompensation::Feedforward, 0.0, B),
            1.0,
            duration,
            input,
        );
        let supplied_max = ticks
            .iter()
            .map(|k| k.supplied)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(supplied_max <= 1e-9, "{name}: supplied {supplied_max} J");
    }
    // The plant has half the modelled friction: the feed-forward pushes.
    let ticks = simulate(
        params(FrictionCompensation::Feedforward, 0.0, B),
        0.5,
        4.0,
        motion,
    );
    let supplied = ticks.last().map_or(0.0, |k| k.supplied);
    assert!(supplied > 1.0, "supplied {supplied} J");
}

#[test]
fn the_observer_removes_the_friction_it_sees() {
    // Under a constant motor velocity the estimate converges to the
    // friction torque (the first-order observer's steady state with B_n = B).
    let mut tl = JointTorqueController::<1>::with_compensation(
        SVector::repeat(0.0),
        SVector::repeat(0.0),
        params(FrictionCompensation::Observer, 300.0, B),
    );
    let v = 0.4;
    let mut tau_m = 0.0;
    for _ in 0..3000 {
        // The motor at constant velocity with no spring: the applied torque
        // equals the friction exactly, so the nominal model accelerates by
        // what the observer has not yet taken over.
        let input = TorqueLoopInput {
            tau_d: SVector::repeat(0.0),
            tau: SVector::repeat(0.0),
            tau_dot: SVector::repeat(0.0),
            theta_dot: SVector::repeat(v),
            tau_m_applied: SVector::repeat(tau_m),
            dt: H,
        };
        tl.command(&input);
        tau_m = friction(v);
    }
    let est = tl.compensation_torque()[0];
    assert!(
        (est - friction(v)).abs() < 1e-6 * friction(v),
        "{est} vs {}",
        friction(v)
    );
}

#[test]
fn without_compensation_the_loop_is_exactly_equation_3() {
    let mut tl = JointTorqueController::<3>::new(
        SVector::from([4.0, 2.0, 0.5]),
        SVector::from([0.045, 0.01, 0.0]),
    );
    let mut seed = 7_u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0
    };
    for _ in 0..1000 {
        let input = TorqueLoopInput {
            tau_d: SVector::from([next(), next(), next()]),
            tau: SVector::from([next(), next(), next()]),
            tau_dot: SVector::from([next(), next(), next()]),
            theta_dot: SVector::from([next(), next(), next()]),
            tau_m_applied: SVector::from([next(), next(), next()]),
            dt: H,
        };
        let expected = SVector::<f64, 3>::from_fn(|i, _| {
            input.tau_d[i]
                - tl.k_t[i] * (input.tau[i] - input.tau_d[i])
                - tl.k_s[i] * input.tau_dot[i]
        });
        assert_eq!(tl.command(&input), expected);
        assert_eq!(
            tl.update(&input.tau_d, &input.tau, &input.tau_dot),
            expected
        );
        assert_eq!(tl.compensation_torque(), &SVector::<f64, 3>::zeros());
    }
}

#[test]
fn non_finite_readings_give_no_compensation_and_restart_the_observer() {
    for mode in [
        FrictionCompensation::Feedforward,
        FrictionCompensation::Observer,
    ] {
        let mut tl = JointTorqueController::<1>::with_compensation(
            SVector::repeat(K_T),
            SVector::repeat(K_S),
            params(mode, 300.0, B),
        );
        let mut input = TorqueLoopInput {
            tau_d: SVector::repeat(10.0),
            tau: SVector::repeat(5.0),
            tau_dot: SVector::repeat(0.0),
            theta_dot: SVector::repeat(0.2),
            tau_m_applied: SVector::repeat(12.0),
            dt: H,
        };
        tl.command(&input);
        tl.command(&input);
        input.theta_dot[0] = f64::NAN;
        let out = tl.command(&input);
        assert_eq!(tl.compensation_torque()[0], 0.0, "{mode:?}");
        assert!(out[0].is_finite(), "{mode:?}: {out}");
        // The next finite reading starts the observer afresh (τ̂ = 0).
        input.theta_dot[0] = 0.2;
        tl.command(&input);
        if mode == FrictionCompensation::Observer {
            assert_eq!(tl.compensation_torque()[0], 0.0);
        }
        assert!(tl.compensation_torque()[0].is_finite());
    }
}

/// The LWR robot file with its `[torque_loop]` compensation keys replaced by
/// `keys`, written to a temporary file that names the URDF by its absolute
/// path; the result of loading it.
fn load_lwr_with(
    tag: &str,
    keys: &str,
) -> Result<impedance_control::Robot<7>, impedance_control::robot::RobotError> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/lwr");
    let text = std::fs::read_to_string(dir.join("lwr.toml")).expect("robot file");
    let urdf = dir.join("lwr.urdf").canonicalize().expect("urdf");
    let text: String = text
        .lines()
        .filter(|l| {
            ![
                "friction_compensation",
                "feedforward_smoothing",
                "observer_gain",
            ]
            .iter()
            .any(|k| l.starts_with(k))
        })
        .map(|l| {
            if l.starts_with("urdf") {
                format!("urdf = {:?}", urdf.display().to_string())
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = std::env::temp_dir().join(format!(
        "impedance-friction-{}-{tag}.toml",
        std::process::id()
    ));
    std::fs::write(&path, format!("{text}\n{keys}\n")).expect("write");
    let r = impedance_control::robot::load_robot::<7>(&path);
    std::fs::remove_file(&path).ok();
    r
}

#[test]
fn the_robot_file_selects_the_compensation_and_refuses_an_active_observer() {
    let r = load_lwr_with(
        "ok",
        "friction_compensation = \"observer\"\nobserver_gain = 300.0",
    )
    .expect("loads");
    let c = &r.params.compensation;
    assert_eq!(c.mode, FrictionCompensation::Observer);
    assert_eq!(c.nominal_inertia, r.params.b, "B_n defaults to B");
    assert_eq!(c.coulomb, r.params.coulomb);
    assert_eq!(c.viscous, r.params.viscous);
    assert_eq!(r.params.torque_loop().compensation, *c);
    // B_n = B / 2 with L = 300: L (B − B_n) far above F_v.
    let b0 = r.params.b[0];
    let half: Vec<String> = r.params.b.iter().map(|b| format!("{}", 0.5 * b)).collect();
    let e = load_lwr_with(
        "active",
        &format!(
            "friction_compensation = \"observer\"\nobserver_gain = 300.0\nobserver_inertia = [{}]",
            half.join(", ")
        ),
    )
    .expect_err("refused")
    .to_string();
    assert!(
        e.contains("torque_loop.observer_inertia[0]") && e.contains("not passive"),
        "{e} (B = {b0})"
    );
    for (tag, keys, key) in [
        (
            "mode",
            "friction_compensation = \"magic\"",
            "friction_compensation",
        ),
        (
            "gain",
            "friction_compensation = \"observer\"\nobserver_gain = -1.0",
            "torque_loop.observer_gain",
        ),
        (
            "nogain",
            "friction_compensation = \"observer\"",
            "torque_loop.observer_gain",
        ),
        (
            "smooth",
            "friction_compensation = \"feedforward\"\nfeedforward_smoothing = 0.0",
            "torque_loop.feedforward_smoothing",
        ),
    ] {
        let e = load_lwr_with(tag, keys).expect_err(tag).to_string();
        assert!(
            e.contains(key) && e.contains("impedance-friction"),
            "{tag}: {e}"
        );
    }
}
