//! Helpers shared by the simulator's integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use impedance_sim::{load_robot, Integrator, Plant, PlantMode, PlantState, Robot, Scenario};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The LWR-like robot file.
pub fn lwr_file() -> PathBuf {
    root().join("robots/lwr/lwr.toml")
}

/// The LWR-like robot.
pub fn lwr() -> Robot<7> {
    load_robot::<7>(&lwr_file()).expect("the LWR robot file loads")
}

/// A scenario from text, as if it were `scenarios/sim/<name>.toml` (so a
/// `robot = "../../robots/..."` path resolves).
pub fn scenario(name: &str, text: &str) -> Scenario {
    let path = root().join("scenarios/sim").join(format!("{name}.toml"));
    Scenario::parse(text, &path).expect("test scenario parses")
}

/// The same, returning the error.
pub fn scenario_result(name: &str, text: &str) -> Result<Scenario, impedance_sim::SimError> {
    let path = root().join("scenarios/sim").join(format!("{name}.toml"));
    Scenario::parse(text, &path)
}

/// A conservative LWR plant (no joint damping, no friction) at `state`.
pub fn conservative_plant(integrator: Integrator, dt: f64, state: PlantState<7>) -> Plant<7> {
    let r = lwr();
    let mut params = r.params.clone();
    params.d.fill(0.0);
    let mut p = Plant::new(r.model, params, PlantMode::Flexible, integrator, dt, state);
    p.friction = false;
    p
}

/// A non-equilibrium start: the default pose with relaxed springs (the arm
/// falls onto them) and some joint and motor velocity.
pub fn moving_start() -> PlantState<7> {
    let r = lwr();
    let mut s = PlantState::at_rest(r.q0);
    s.qd = nalgebra::SVector::<f64, 7>::from_column_slice(&[0.3, -0.2, 0.4, 0.3, -0.5, 0.6, 0.8]);
    s.theta_dot = s.qd * 0.5;
    s
}

/// A swing about the hanging configuration: the arm points down from the
/// shoulder (joint 2 near π; the simulator has no collisions) and starts
/// 0.2–0.5 rad away from that stable equilibrium, springs relaxed, at rest.
pub fn swinging_start() -> PlantState<7> {
    let q = nalgebra::SVector::<f64, 7>::from_column_slice(&[0.3, 2.7, 0.4, 0.5, -0.3, 0.4, 0.2]);
    PlantState::at_rest(q)
}

/// Largest absolute difference of the link positions.
pub fn max_q_diff(a: &PlantState<7>, b: &PlantState<7>) -> f64 {
    (a.q - b.q).amax()
}
