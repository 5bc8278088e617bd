//! Singular perturbation: with the torque loop (3) closed, the flexible
//! plant approaches the reduced rigid model (4) `M̄ q̈ + C q̇ + g = τ_d`,
//! `M̄ = M + (I + K_T)⁻¹ B`, as the joint stiffness grows.

mod support;

use impedance_sim::{GravityPd, GravityPdFactory, Integrator, Log, Run};
use support::scenario;

/// The same 40 mm move under the same PD law (1 kHz), friction off; the
/// torque loop runs at 36 kHz so that its sampling does not blur the limit.
fn text(mode: &str, scale: f64, rate: f64, method: Integrator) -> String {
    format!(
        r#"
robot = "../../robots/lwr/lwr.toml"
duration = 1.5
[plant]
mode = "{mode}"
stiffness_scale = {scale}
damping_scale = {d}
k_s_scale = {ks}
friction_scale = 0.0
[integrator]
method = "{m}"
rate = {rate}
[rates]
torque = 36000
controller = 1000
[controller]
type = "gravity_pd"
[[trajectory]]
type = "hold"
duration = 0.2
[[trajectory]]
type = "smooth"
duration = 0.5
offset = [0.04, 0.0, -0.02]
[log]
channels = ["q"]
"#,
        d = scale.sqrt(),
        ks = 1.0 / scale.sqrt(),
        m = method.name(),
    )
}

fn run(mode: &str, scale: f64, rate: f64, method: Integrator) -> Log {
    let sc = scenario("sp", &text(mode, scale, rate, method));
    let mut r = Run::<7, GravityPd<7>>::new::<GravityPdFactory>(&sc).expect("builds");
    r.run(&mut |_| {}).expect("runs");
    r.log
}

#[test]
fn flexible_plant_approaches_the_reduced_model() {
    approaches_the_reduced_model(Integrator::Rk4);
}

#[test]
fn flexible_plant_approaches_the_reduced_model_with_ros2() {
    approaches_the_reduced_model(Integrator::Ros2);
}

fn approaches_the_reduced_model(method: Integrator) {
    // K_S ∝ 1/√K keeps the damping ratio of the torque loop, D ∝ √K keeps
    // that of the joint; the plant rate grows with the stiffest mode.
    let reduced = run("reduced", 1.0, 36_000.0, method);
    let cases = [
        (1.0, 36_000.0),
        (4.0, 36_000.0),
        (16.0, 72_000.0),
        (64.0, 144_000.0),
    ];
    let mut errors = Vec::new();
    for (scale, rate) in cases {
        let flex = run("flexible", scale, rate, method);
        assert_eq!(flex.rows(), reduced.rows());
        let mut e: f64 = 0.0;
        for r in 0..flex.rows() {
            for c in 1..=7 {
                e = e.max((flex.row(r)[c] - reduced.row(r)[c]).abs());
            }
        }
        errors.push(e);
    }
    eprintln!(
        "{}: max |q_flex − q_reduced| for K × 1, 4, 16, 64: {errors:?}",
        method.name()
    );
    // Monotone, and at the rate of the theory: the perturbation parameter
    // is ε ∝ 1/√K, so each ×4 in K should halve the error.
    for w in errors.windows(2) {
        let ratio = w[1] / w[0];
        assert!(
            (0.35..0.65).contains(&ratio),
            "error ratio {ratio} for K × 4: {errors:?}"
        );
    }
    // The motion is not trivial: the reduced model moves by centimetres.
    let first = reduced.row(0)[2];
    let last = reduced.row(reduced.rows() - 1)[2];
    assert!((first - last).abs() > 1e-2);
}
