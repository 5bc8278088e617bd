//! One scenario as a sweep point: the step schedule read from the
//! trajectory, overrides merged into a scenario, and the metrics of the
//! run against the paper's claims for the damping experiment (Fig. 6).

use std::path::Path;

use impedance_experiments::runs::{run_metrics, scenario_with_overrides, step_schedule, StepSpec};
use impedance_sim::Scenario;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_schedule_is_the_trajectory_s_steps() {
    let sc = Scenario::load(&root().join("scenarios/paper/damping-factorization-0.3-1.0-0.3.toml"))
        .expect("loads");
    // hold 1 s, then 40 mm in x (2.5 s), in y (2.5 s), in z (3 s).
    let expected = [(0, 1.0, 3.5), (1, 3.5, 6.0), (2, 6.0, 9.0)].map(|(axis, t0, t1)| StepSpec {
        axis,
        t_start: t0,
        t_end: t1,
        step: 0.04,
    });
    assert_eq!(step_schedule(&sc), expected);
}

#[test]
fn a_sweep_point_measures_the_paper_s_damping_claims() {
    let file = root().join("scenarios/paper/damping-factorization-0.3-1.0-0.3.toml");
    let text = std::fs::read_to_string(&file).expect("text");
    let base: toml::Table = text.parse().expect("TOML");
    let overrides: toml::Table = r#"
        "plant.friction_scale" = 0.0
        "log.decimation" = 1
        [controller.stiffness]
        translational = [4000.0, 4000.0, 4000.0]
    "#
    .parse()
    .expect("TOML");
    let sc = scenario_with_overrides(&base, &overrides, &file).expect("scenario");
    assert_eq!(sc.spec.plant.friction_scale, 0.0);
    assert_eq!(sc.spec.log.decimation, 1);
    let m = run_metrics(&sc).expect("runs");
    assert_eq!(m.status, "completed");
    assert_eq!(m.steps.len(), 3);
    let (x, y) = (&m.steps[0].metrics, &m.steps[1].metrics);
    // ξ = 0.3 on x overshoots by about 37 % (exp(−π ξ/√(1 − ξ²))), ξ = 1
    // on y hardly at all.
    assert!((x.overshoot_pct - 37.2).abs() < 5.0, "{x:?}");
    assert!((x.xi_estimated - 0.3).abs() < 0.05, "{x:?}");
    assert!(y.overshoot_pct < 2.0, "{y:?}");
    assert_eq!(
        m.overshoot_pct,
        Some(x.overshoot_pct.max(m.steps[2].metrics.overshoot_pct))
    );
    assert!(m.xi_estimated <= Some(x.xi_estimated));
    assert!(m.steady_state_error_mm.expect("steps") < 1.0);
    assert!(m.max_torque_nm.is_finite() && m.max_torque_nm > 0.0);
    assert!((m.simulated_s - 9.0).abs() < 1e-3);

    let bad: toml::Table = "\"duration.x\" = 1\n".parse().expect("TOML");
    let e = scenario_with_overrides(&base, &bad, &file).expect_err("duration is no table");
    assert_eq!(e.key().as_deref(), Some("duration"), "{e}");
    let bad: toml::Table = "[controller.damping]\nzeta = 1\n".parse().expect("TOML");
    let e = run_metrics(&scenario_with_overrides(&base, &bad, &file).expect("scenario"))
        .expect_err("unknown key");
    assert_eq!(e.key().as_deref(), Some("controller.damping.zeta"), "{e}");
}
