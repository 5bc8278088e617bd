//! `impedance reproduce --sweep stiffness`: the damping experiment over the
//! translational stiffness, requested against achieved ξ; and
//! `--sweep joint-stiffness`: the same experiment over the joint stiffness
//! of the flexible plant, towards the rigid limit.

use rayon::prelude::*;

use impedance_sim::{PlantMode, Robot, Scenario};
use nalgebra::SVector;

use super::eigen::{mode_ratios_both, scaled_joint_params, start, xi_of_axis};
use super::measure::{step_run, StepRun};
use super::output::Outputs;
use super::run::{execute, load, variant, RunResult, RunSpec, Variant};
use super::{figures, run_error, Options, ReproduceError, AXES};
use crate::analysis::{cartesian_mode_ratios, Plant};
use crate::metrics::{overshoot_from_xi, JointStiffnessSweepPoint, SweepPoint};
use crate::report::{joint_stiffness_sweep_report, sweep_report};

/// Translational stiffness values of `--sweep stiffness`, N/m.
pub const SWEEP_STIFFNESS: [f64; 5] = [500.0, 1000.0, 2000.0, 4000.0, 8000.0];

/// The damping designs compared by the sweep.
const SWEEP_DESIGNS: [&str; 2] = ["factorization", "double_diagonalization"];

/// `impedance reproduce --sweep stiffness`: the damping experiment with
/// ξ = (0.3, 1.0, 0.3) for both designs over [`SWEEP_STIFFNESS`] (no
/// friction), requested against achieved ξ per axis from the step responses
/// and the linearised closed loop. Writes `sweep-stiffness.{json,md,png,svg}`.
///
/// # Errors
/// The first failing run or output.
pub fn sweep_stiffness(
    opts: &Options,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Vec<SweepPoint>, ReproduceError> {
    let out = Outputs::create(&opts.out)?;
    let base = load(opts, "damping-factorization-0.3-1.0-0.3")?;
    let (robot, q0) = start(&base, "sweep")?;
    let points: Vec<Vec<SweepPoint>> = sweep_scenarios(&base)?
        .into_par_iter()
        .map(|(design, k, sc)| sweep_points(design, k, sc, &robot, &q0, progress))
        .collect::<Result<_, ReproduceError>>()?;
    let points: Vec<SweepPoint> = points.into_iter().flatten().collect();
    out.figure("sweep-stiffness", &figures::sweep(&points, &SWEEP_DESIGNS))?;
    out.json("sweep-stiffness.json", &points)?;
    out.text("sweep-stiffness.md", &sweep_report(&points))?;
    Ok(points)
}

/// The damping scenario without friction, for each design and stiffness.
fn sweep_scenarios(base: &Scenario) -> Result<Vec<(&'static str, f64, Scenario)>, ReproduceError> {
    let mut jobs = Vec::new();
    for design in SWEEP_DESIGNS {
        for k in SWEEP_STIFFNESS {
            let name = format!("sweep-{design}-{k}");
            let sc = variant(base, &name, Variant::Frictionless, |s| {
                if let Some(toml::Value::Table(st)) = s.controller.get_mut("stiffness") {
                    st.insert(
                        "translational".into(),
                        toml::Value::Array(vec![toml::Value::Float(k); 3]),
                    );
                }
                if let Some(toml::Value::Table(d)) = s.controller.get_mut("damping") {
                    d.insert("design".into(), toml::Value::String(design.into()));
                }
            })?;
            jobs.push((design, k, sc));
        }
    }
    Ok(jobs)
}

/// Runs one frictionless sweep scenario and measures its steps.
fn run_steps(
    sc: Scenario,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<(RunResult, StepRun), ReproduceError> {
    let spec = RunSpec {
        name: sc.name.clone(),
        experiment: "sweep".into(),
        scenario: sc,
        variant: Variant::Frictionless,
        single: None,
    };
    let r = execute(spec, progress)?;
    let run = step_run(&r)?;
    Ok((r, run))
}

/// Runs one sweep scenario and compares, per stepped axis, the requested ξ
/// with the ξ of the step response and of the linearised closed loop.
fn sweep_points(
    design: &str,
    k: f64,
    sc: Scenario,
    robot: &Robot<7>,
    q0: &SVector<f64, 7>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Vec<SweepPoint>, ReproduceError> {
    let (r, run) = run_steps(sc, progress)?;
    let (rigid, flex) =
        mode_ratios_both(robot, &run.cfg, q0).map_err(|m| run_error(&r.spec.name, m))?;
    Ok(run
        .steps
        .iter()
        .map(|(axis, m)| SweepPoint {
            design: design.to_string(),
            stiffness_n_per_m: k,
            axis: AXES[*axis].to_string(),
            xi_requested: run.settings.xi[*axis],
            xi_step: m.xi_estimated,
            overshoot_pct: m.overshoot_pct,
            xi_rigid: xi_of_axis(&rigid, AXES[*axis]),
            xi_flexible: xi_of_axis(&flex, AXES[*axis]),
        })
        .collect())
}

/// Factors on the robot file's joint stiffness `K` of
/// `--sweep joint-stiffness` (with the rigid limit after them): 0.5 to 8,
/// and 16 and 32 to show where the overshoot reaches the design's.
pub const SWEEP_JOINT_STIFFNESS: [f64; 7] = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// The factors `(K, K_S, D)` for the joint stiffness `K ← s K`: `K_S`
/// follows as `1/√s`, as the locked-link design
/// `K_S = 2 ζ_t √((1 + K_T) B / K)` does at a fixed torque-loop damping
/// `ζ_t` (with `K_S` held, the torque loop's lag `K_S / (1 + K_T)` would
/// stay and the Cartesian damping would not converge to the design), and
/// the joint damping follows as `√s`, the rule `D = 2 ζ_j √(K B)` of the
/// robot file at a fixed `ζ_j`. As `s → ∞` the loop tends to the ideal
/// torque loop of the reduced model (4).
pub fn joint_stiffness_factors(s: f64) -> (f64, f64, f64) {
    (s, 1.0 / s.sqrt(), s.sqrt())
}

/// The damping designs of Figs. 6 and 7, with their scenario files.
const JOINT_SWEEP_RUNS: [(&str, &str); 2] = [
    ("factorization", "damping-factorization-0.3-1.0-0.3"),
    ("double_diagonalization", "damping-double-diag-0.3-1.0-0.3"),
];

/// `impedance reproduce --sweep joint-stiffness`: the damping experiments
/// of Figs. 6 and 7 (ξ = (0.3, 1, 0.3), no friction) on the flexible plant
/// with the joint stiffness `K ← s K` for `s` in [`SWEEP_JOINT_STIFFNESS`]
/// (`K_S` and `D` following by [`joint_stiffness_factors`]) and on the
/// reduced model (4), the rigid limit: the overshoot and ξ of each step
/// against the linearised flexible-plant and rigid damping. Writes
/// `sweep-joint-stiffness.{json,md,png,svg}`.
///
/// # Errors
/// The first failing run or output.
pub fn sweep_joint_stiffness(
    opts: &Options,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Vec<JointStiffnessSweepPoint>, ReproduceError> {
    let out = Outputs::create(&opts.out)?;
    let mut jobs = Vec::new();
    for (design, stem) in JOINT_SWEEP_RUNS {
        let base = load(opts, stem)?;
        let (robot, q0) = start(&base, "sweep")?;
        let scales = SWEEP_JOINT_STIFFNESS
            .iter()
            .map(|s| Some(*s))
            .chain(std::iter::once(None));
        for scale in scales {
            jobs.push((
                design,
                scale,
                joint_sweep_scenario(&base, design, scale)?,
                robot.clone(),
                q0,
            ));
        }
    }
    let points: Vec<Vec<JointStiffnessSweepPoint>> = jobs
        .into_par_iter()
        .map(|(design, scale, sc, robot, q0)| {
            joint_sweep_points(design, scale, sc, &robot, &q0, progress)
        })
        .collect::<Result<_, ReproduceError>>()?;
    let points: Vec<JointStiffnessSweepPoint> = points.into_iter().flatten().collect();
    out.figure(
        "sweep-joint-stiffness",
        &figures::joint_stiffness_sweep(&points, &JOINT_SWEEP_RUNS.map(|r| r.0)),
    )?;
    out.json("sweep-joint-stiffness.json", &points)?;
    out.text(
        "sweep-joint-stiffness.md",
        &joint_stiffness_sweep_report(&points),
    )?;
    Ok(points)
}

/// The damping scenario without friction at joint stiffness factor
/// `scale` (`None`: the reduced model (4)). A stiffer joint raises the
/// plant's fastest frequencies as `√s`; the plant rate is raised by
/// `⌈√s⌉` to stay within the integrator's stability bound.
fn joint_sweep_scenario(
    base: &Scenario,
    design: &str,
    scale: Option<f64>,
) -> Result<Scenario, ReproduceError> {
    let name = match scale {
        Some(s) => format!("sweep-joint-{design}-{s}"),
        None => format!("sweep-joint-{design}-rigid"),
    };
    variant(base, &name, Variant::Frictionless, |spec| match scale {
        Some(s) => {
            let (k, k_s, d) = joint_stiffness_factors(s);
            spec.plant.stiffness_scale = k;
            spec.plant.k_s_scale = k_s;
            spec.plant.damping_scale = d;
            let factor = s.sqrt().ceil().max(1.0);
            match spec.integrator.dt {
                Some(dt) => spec.integrator.dt = Some(dt / factor),
                None => {
                    let rate = spec
                        .integrator
                        .rate
                        .unwrap_or(impedance_sim::scenario::DEFAULT_RATE);
                    spec.integrator.rate = Some(rate * factor);
                }
            }
        }
        None => {
            spec.plant.mode = PlantMode::Reduced;
            spec.plant.friction_compensation = None;
        }
    })
}

/// Runs one joint-stiffness scenario and measures its steps beside the
/// linearised damping of the same plant.
fn joint_sweep_points(
    design: &str,
    scale: Option<f64>,
    sc: Scenario,
    robot: &Robot<7>,
    q0: &SVector<f64, 7>,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Vec<JointStiffnessSweepPoint>, ReproduceError> {
    let (r, run) = run_steps(sc, progress)?;
    let err = |m: String| run_error(&r.spec.name, m);
    let (params, plant) = match scale {
        Some(s) => (
            scaled_joint_params(&robot.params, s, true),
            Plant::FlexibleWithTorqueLoop,
        ),
        None => (robot.params.clone(), Plant::RigidReduced),
    };
    let modes = cartesian_mode_ratios(&robot.model, &params, &run.cfg, q0, plant).map_err(err)?;
    let rigid = cartesian_mode_ratios(
        &robot.model,
        &robot.params,
        &run.cfg,
        q0,
        Plant::RigidReduced,
    )
    .map_err(err)?;
    Ok(run
        .steps
        .iter()
        .map(|(axis, m)| {
            let xi_requested = run.settings.xi[*axis];
            JointStiffnessSweepPoint {
                design: design.to_string(),
                scale,
                joint_stiffness_n_m_per_rad: params.k.iter().copied().collect(),
                k_s_s: params.k_s.iter().copied().collect(),
                axis: AXES[*axis].to_string(),
                xi_requested,
                overshoot_pct: m.overshoot_pct,
                overshoot_requested_pct: 100.0 * overshoot_from_xi(xi_requested),
                xi_step: m.xi_estimated,
                xi_linearised: xi_of_axis(&modes, AXES[*axis]),
                xi_rigid: xi_of_axis(&rigid, AXES[*axis]),
            }
        })
        .collect())
}
