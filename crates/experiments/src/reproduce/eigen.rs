//! The linearised closed loop at the start pose: the Cartesian modes and
//! their damping ratios on the rigid reduced and on the flexible plant, from
//! `crate::analysis`.

use impedance_control::config::ScalarOrVector;
use impedance_control::{ControllerConfig, DampingDesign, Projection, RobotParams};
use impedance_sim::{load_robot, Robot, Scenario};
use nalgebra::SVector;
use rayon::prelude::*;

use super::run::{controller_config, load};
use super::sweep::joint_stiffness_factors;
use super::{run_error, Options, ReproduceError};
use crate::analysis::{cartesian_mode_ratios, nullspace_mode, ModeRatio, Plant};
use crate::metrics::{EigenEntry, JointStiffnessPoint, PeriodPrediction};

/// The robot of a scenario and its start pose `q₀`.
pub(super) fn start(
    base: &Scenario,
    name: &str,
) -> Result<(Robot<7>, SVector<f64, 7>), ReproduceError> {
    let robot = load_robot::<7>(&base.robot_file).map_err(|e| run_error(name, e))?;
    let q0 = SVector::<f64, 7>::from_iterator(
        base.spec
            .initial
            .q_deg
            .clone()
            .unwrap_or_default()
            .into_iter()
            .map(f64::to_radians),
    );
    Ok((robot, q0))
}

/// Cartesian mode damping ratios on the rigid reduced and on the flexible
/// plant, at `q0`.
pub(super) fn mode_ratios_both(
    robot: &Robot<7>,
    cfg: &ControllerConfig,
    q0: &SVector<f64, 7>,
) -> Result<(Vec<ModeRatio>, Vec<ModeRatio>), String> {
    Ok((
        cartesian_mode_ratios(&robot.model, &robot.params, cfg, q0, Plant::RigidReduced)?,
        cartesian_mode_ratios(
            &robot.model,
            &robot.params,
            cfg,
            q0,
            Plant::FlexibleWithTorqueLoop,
        )?,
    ))
}

/// The achieved damping ratio of the mode labelled `axis`; NaN if none is.
pub(super) fn xi_of_axis(modes: &[ModeRatio], axis: &str) -> f64 {
    modes
        .iter()
        .find(|mr| mr.axis == axis)
        .map_or(f64::NAN, |mr| mr.xi_achieved)
}

/// The closed-loop damping ratios at the start pose of the damping
/// experiment, for each design and each of the paper's two ξ sets.
pub(super) fn eigen_entries(opts: &Options) -> Result<Vec<EigenEntry>, ReproduceError> {
    let base = load(opts, "damping-factorization-0.7")?;
    let err = |m: String| run_error("eigen", m);
    let (robot, q0) = start(&base, "eigen")?;
    let cfg0 = controller_config(&base).map_err(err)?;
    let sets: [[f64; 6]; 2] = [[0.7; 6], [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]];
    let jobs: Vec<(DampingDesign, [f64; 6])> = DampingDesign::ALL
        .iter()
        .flat_map(|d| sets.iter().map(move |xi| (*d, *xi)))
        .collect();
    jobs.par_iter()
        .map(|(d, xi)| {
            let mut cfg = cfg0.clone();
            cfg.damping.design = *d;
            cfg.damping.xi = ScalarOrVector::Vector(xi.to_vec());
            let (rigid, flex) = mode_ratios_both(&robot, &cfg, &q0).map_err(err)?;
            Ok(EigenEntry {
                design: d.name().to_string(),
                xi_requested: *xi,
                rigid_reduced: rigid,
                flexible: flex,
            })
        })
        .collect()
}

/// The null-space mode of each projection (N1, N3, N2) from the closed loop
/// of the null-space experiment linearised at its equilibrium, on both
/// plants.
pub(super) fn period_predictions(opts: &Options) -> Result<Vec<PeriodPrediction>, ReproduceError> {
    let base = load(opts, "nullspace")?;
    let err = |m: String| run_error("periods", m);
    let (robot, q0) = start(&base, "periods")?;
    let cfg0 = controller_config(&base).map_err(err)?;
    [Projection::N1, Projection::N3, Projection::N2]
        .par_iter()
        .map(|p| {
            let mut cfg = cfg0.clone();
            cfg.projection = *p;
            let mode = |plant| nullspace_mode(&robot.model, &robot.params, &cfg, &q0, plant);
            Ok(PeriodPrediction {
                projection: p.name().to_uppercase(),
                rigid_reduced: mode(Plant::RigidReduced).map_err(err)?,
                flexible: mode(Plant::FlexibleWithTorqueLoop).map_err(err)?,
            })
        })
        .collect()
}

/// The robot's parameters with the joint stiffness scaled by `scale` and
/// `K_S`, `D` following it ([`joint_stiffness_factors`]) or held.
pub(super) fn scaled_joint_params(
    params: &RobotParams<7>,
    scale: f64,
    follow: bool,
) -> RobotParams<7> {
    let (k, k_s, d) = joint_stiffness_factors(scale);
    let mut p = params.clone();
    p.k *= k;
    if follow {
        p.k_s *= k_s;
        p.d *= d;
    }
    p
}

/// Joint-stiffness factors of the linearised analysis in the report (the
/// sweep's and beyond, towards the rigid limit).
pub const ANALYSIS_JOINT_STIFFNESS: [f64; 8] = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0];

/// Factors at which the analysis also holds `K_S` and `D`.
const HELD_JOINT_STIFFNESS: [f64; 2] = [8.0, 64.0];

/// The Cartesian modes of Figs. 6 and 7's closed loops (ξ = (0.3, 1, 0.3),
/// both designs) linearised on the flexible plant at each joint stiffness of
/// [`ANALYSIS_JOINT_STIFFNESS`] with `K_S` and `D` following, at
/// [`HELD_JOINT_STIFFNESS`] with them held, and in the rigid limit (the
/// reduced model (4)).
pub(super) fn joint_stiffness_entries(
    opts: &Options,
) -> Result<Vec<JointStiffnessPoint>, ReproduceError> {
    let base = load(opts, "damping-double-diag-0.3-1.0-0.3")?;
    let err = |m: String| run_error("joint stiffness", m);
    let (robot, q0) = start(&base, "joint stiffness")?;
    let cfg0 = controller_config(&base).map_err(err)?;
    let xi = [0.3, 1.0, 0.3, 0.7, 0.7, 0.7];
    let cases: Vec<(Option<f64>, bool)> = ANALYSIS_JOINT_STIFFNESS
        .iter()
        .map(|s| (Some(*s), true))
        .chain(HELD_JOINT_STIFFNESS.iter().map(|s| (Some(*s), false)))
        .chain(std::iter::once((None, true)))
        .collect();
    let jobs: Vec<(DampingDesign, Option<f64>, bool)> = [
        DampingDesign::Factorization,
        DampingDesign::DoubleDiagonalization,
    ]
    .iter()
    .flat_map(|d| cases.iter().map(move |(s, f)| (*d, *s, *f)))
    .collect();
    jobs.par_iter()
        .map(|(d, scale, follow)| {
            let mut cfg = cfg0.clone();
            cfg.damping.design = *d;
            cfg.damping.xi = ScalarOrVector::Vector(xi.to_vec());
            let modes = match scale {
                Some(s) => cartesian_mode_ratios(
                    &robot.model,
                    &scaled_joint_params(&robot.params, *s, *follow),
                    &cfg,
                    &q0,
                    Plant::FlexibleWithTorqueLoop,
                ),
                None => cartesian_mode_ratios(
                    &robot.model,
                    &robot.params,
                    &cfg,
                    &q0,
                    Plant::RigidReduced,
                ),
            }
            .map_err(err)?;
            Ok(JointStiffnessPoint {
                design: d.name().to_string(),
                xi_requested: xi,
                scale: *scale,
                k_s_follows: *follow,
                modes,
            })
        })
        .collect()
}
