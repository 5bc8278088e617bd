//! Steady states: the static hold under gravity compensation and the
//! contact force against a plane.

mod support;

use impedance_rbd::gravity;
use impedance_sim::{GravityPd, GravityPdFactory, Integrator, Run, Scenario};
use support::root;

/// The scenario's run with the plant integrated by `method` (at the file's
/// step for its own method, else at the default step of `method`).
fn run(file: &str, method: Integrator) -> Run<7, GravityPd<7>> {
    let path = root().join("scenarios/sim").join(file);
    let mut spec = Scenario::load(&path).expect("scenario loads").spec;
    if spec.integrator.method != method {
        spec.integrator.method = method;
        spec.integrator.rate = None;
        spec.integrator.dt = None;
    }
    let sc = Scenario::from_spec(spec, &path).expect("scenario builds");
    let mut run = Run::<7, GravityPd<7>>::new::<GravityPdFactory>(&sc).expect("scenario builds");
    run.run(&mut |_| {}).expect("run completes");
    run
}

#[test]
fn static_hold_settles_on_the_gravity_deflection() {
    for method in [Integrator::Rk4, Integrator::Ros2] {
        static_hold(method);
    }
}

fn static_hold(method: Integrator) {
    // Released with relaxed springs (θ = q); the deflection must build up to
    // K⁻¹ g(q) at the configuration where the arm comes to rest.
    let mut r = run("hold.toml", method);
    let s = r.sim.plant.state;
    let k = r.sim.plant.params.k;
    let mut data = r.sim.plant.model.make_data();
    let g = *gravity(&r.sim.plant.model, &mut data, &s.q);
    let expected = g.component_div(&k);
    let deflection = s.theta - s.q;
    let err = (deflection - expected).amax();
    eprintln!(
        "hold ({}): |qd| = {:.2e} rad/s, deflection {:.4e} rad (max), error {err:.2e} rad",
        method.name(),
        s.qd.amax(),
        expected.amax()
    );
    assert!(expected.amax() > 1e-3, "gravity must load the springs");
    assert!(
        s.qd.amax() < 1e-3 && s.theta_dot.amax() < 1e-3,
        "nearly at rest"
    );
    assert!(err < 1e-3 * expected.amax(), "θ − q − K⁻¹g = {err:e} rad");
    // The start was far from it: the springs were relaxed.
    assert!(r.sim.initial.theta == r.sim.initial.q);
    let _ = r.summary(0.0, "", None);
}

#[test]
fn contact_force_matches_the_series_springs() {
    for method in [Integrator::Rk4, Integrator::Ros2] {
        contact_force(method);
    }
}

fn contact_force(method: Integrator) {
    // Controller stiffness k_c along z in series with the plane k_e: with the
    // setpoint d below the surface, k_c (p − d) + k_e p = 0 at rest, so
    // p = k_c d / (k_c + k_e) and F = k_e p = k_c k_e d / (k_c + k_e).
    let r = run("contact.toml", method);
    let spec = &r.scenario.spec;
    let kc = spec.controller["k_trans"].as_array().expect("k_trans")[2]
        .as_float()
        .expect("k_trans[2]");
    let plane = &spec.environment.plane[0];
    let ke = plane.stiffness;
    let d = -spec.trajectory[1].offset.expect("offset")[2];
    let predicted = kc * ke * d / (kc + ke);
    let f = r.sim.truth().f_ext;
    let surface = r.sim.initial.x0.trans.z;
    let penetration = surface - r.sim.truth().x.trans.z;
    eprintln!(
        "contact ({}): F = {:.4} N (predicted {predicted:.4} N), penetration {:.4e} m (predicted {:.4e} m)",
        method.name(),
        f[2],
        penetration,
        predicted / ke
    );
    assert!(
        (f[2] - predicted).abs() < 0.01 * predicted,
        "force {} N vs {predicted} N",
        f[2]
    );
    assert!((penetration - predicted / ke).abs() < 0.01 * predicted / ke);
    assert!(
        f[0].abs() < 1e-12 && f[1].abs() < 1e-12,
        "a frictionless plane pushes along its normal only"
    );
    // The plane never pulls.
    let c = r.log.column("f_ext_z[N]").expect("f_ext logged");
    assert!(r.log.series(c).all(|v| v >= 0.0));
}
