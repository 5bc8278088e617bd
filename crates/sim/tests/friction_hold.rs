//! A held pose on the LWR-like arm with its motor friction: the Cartesian
//! impedance controller of `scenarios/paper/damping-factorization-0.7.toml`
//! (with a null-space stiffness, so that the pose and the posture are both
//! held) makes a 40 mm step in x at 1 s and holds it for 9 s. Coulomb
//! friction makes the motors stick short of the setpoint; the friction
//! observer of the torque loop removes most of that steady-state error, and
//! the hold stays at rest: no limit cycle at zero velocity. The
//! frictionless plant is the reference.

mod support;

use impedance_control::FrictionCompensation;
use impedance_control::ImpedanceController;
use impedance_sim::{ImpedanceFactory, Run, Scenario};
use support::root;

/// The step and hold with friction scaled by `friction` and the
/// compensation `mode`.
fn hold(friction: f64, mode: FrictionCompensation) -> Run<7, ImpedanceController<7>> {
    let path = root().join("scenarios/paper/damping-factorization-0.7.toml");
    let mut spec = Scenario::load(&path).expect("loads").spec;
    spec.duration = 10.0;
    spec.trajectory.truncate(2);
    spec.trajectory[1].duration = 9.0;
    spec.plant.friction_scale = friction;
    spec.plant.friction_compensation = Some(mode);
    let mut nullspace = toml::Table::new();
    nullspace.insert("stiffness".into(), toml::Value::Float(10.0));
    nullspace.insert("damping".into(), toml::Value::Float(2.0));
    spec.controller
        .insert("nullspace".into(), toml::Value::Table(nullspace));
    let sc = Scenario::from_spec(spec, &path).expect("builds");
    Run::<7, ImpedanceController<7>>::new::<ImpedanceFactory>(&sc).expect("run builds")
}

/// What a hold ends with.
struct End {
    /// Steady-state position error ‖p − p_d‖ at the end, m.
    error: f64,
    /// Largest motor speed over the last 2 s, rad/s.
    speed: f64,
    /// Largest change of the compensation torque over the last 2 s, N·m.
    spread: f64,
    /// Largest compensation torque at the end, N·m.
    compensation: f64,
}

fn settle(friction: f64, mode: FrictionCompensation) -> End {
    let mut r = hold(friction, mode);
    let target = r.sim.initial.x0.trans + nalgebra::Vector3::new(0.04, 0.0, 0.0);
    let steps = r.sim.total_steps;
    let tail = (2.0 / r.sim.plant.dt).round() as u64;
    let mut speed: f64 = 0.0;
    let mut lo = [f64::INFINITY; 7];
    let mut hi = [f64::NEG_INFINITY; 7];
    for k in 0..steps {
        r.step().expect("step");
        if k + tail >= steps {
            speed = speed.max(r.sim.plant.state.theta_dot.amax());
            if let Some(tl) = r.sim.torque_loop() {
                let c = tl.compensation_torque();
                for i in 0..7 {
                    lo[i] = lo[i].min(c[i]);
                    hi[i] = hi[i].max(c[i]);
                }
            }
        }
    }
    let spread = (0..7).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    End {
        error: (r.sim.truth().x.trans - target).norm(),
        speed,
        spread,
        compensation: r
            .sim
            .torque_loop()
            .map_or(0.0, |tl| tl.compensation_torque().amax()),
    }
}

#[test]
fn the_observer_removes_the_friction_s_steady_state_error_without_a_limit_cycle() {
    let none = settle(1.0, FrictionCompensation::None);
    let obs = settle(1.0, FrictionCompensation::Observer);
    let free = settle(0.0, FrictionCompensation::None);
    eprintln!(
        "held pose error: uncompensated {:.4} mm, observer {:.2e} mm, no friction {:.2e} mm (factor {:.0}); \
         last 2 s: |θ̇| ≤ {:.1e} / {:.1e} / {:.1e} rad/s, observer τ̂ varies by {:.1e} N·m (|τ̂| ≤ {:.2} N·m)",
        1e3 * none.error,
        1e3 * obs.error,
        1e3 * free.error,
        none.error / obs.error,
        none.speed,
        obs.speed,
        free.speed,
        obs.spread,
        obs.compensation
    );
    // The friction holds the arm visibly off the setpoint...
    assert!(none.error > 0.1e-3, "uncompensated error {} m", none.error);
    // ...the observer brings it at least 20 times closer, to within 10 µm.
    assert!(
        obs.error * 20.0 < none.error,
        "observer {} m vs uncompensated {} m",
        obs.error,
        none.error
    );
    assert!(obs.error < 10e-6, "observer {} m", obs.error);
    // No limit cycle at zero velocity: over the last 2 s of the hold the
    // motors are at rest (a limit cycle of this loop moves them by
    // centiradians per second and swings τ̂ by newton-metres), and the
    // estimate settles with them.
    assert!(
        obs.speed < 1e-4,
        "motor speed {} rad/s at the end",
        obs.speed
    );
    assert!(
        obs.spread < 0.05,
        "τ̂ varies by {} N·m at the end",
        obs.spread
    );
}
