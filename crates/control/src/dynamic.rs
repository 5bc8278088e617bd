//! Runtime degrees of freedom: one non-generic type for "an arm of 1 to 12
//! joints" each for the rigid-body model ([`DynModel`]) and the controller
//! ([`DynController`]) (the simulator's is `impedance_sim::dynamic`), with
//! flat slices in and out (matrices row-major) and typed length errors, for
//! bindings, drivers and command-line tools that learn the number of joints
//! at run time. Code that must stay generic over `N` (benchmarks) reaches
//! the typed model through [`DynModel::visit`].
//!
//! [`DynController::update`] allocates nothing: the slices are copied into
//! the controller's fixed-size [`Input`] and its `τ_d` into the caller's
//! buffer.

use std::path::Path;

use impedance_rbd::{
    coriolis_matrix, crba, ee_jacobian, ee_jdot_qd, forward_dynamics, gravity, linalg::Cholesky,
    nonlinear_effects, rnea, Data, JointLimits, Model, OpSpace, Placement,
};
use impedance_urdf::{load_chain, LoadOptions, LoadedChain};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};
use thiserror::Error;

use crate::config::{ConfigError, Projection};
use crate::controller::{Controller, Diagnostics, Input, Output};
use crate::damping::DampingDesign;
use crate::dof::MAX_DOF;
use crate::factory::{AnyCommand, AnyController, AnyFactory, BuildContext, ControllerFactory};
use crate::impedance::ImpedanceCommand;
use crate::robot::{load_robot, robot_dof, Robot, RobotError, RobotParams};

/// What the runtime-DOF types refuse.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DynError {
    /// A chain with a number of joints outside `1..=MAX_DOF`.
    #[error("{file}: {}", dof_message(*.found))]
    Dof {
        /// The robot file or URDF of the chain.
        file: String,
        /// Its number of joints.
        found: usize,
    },
    /// A slice of the wrong length.
    #[error("`{what}`: {found} values, {expected} expected")]
    Length {
        /// The argument.
        what: &'static str,
        /// Its expected length.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// A quantity that does not exist at this state (a singular `M` or a
    /// rank-deficient `J`).
    #[error("{what} is singular at this state")]
    Singular {
        /// Which quantity.
        what: &'static str,
    },
    /// The robot file or the URDF.
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// The controller configuration or a command.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

impl DynError {
    /// The argument or dotted configuration key the error is about, where
    /// it names one (`q`, `damping.xi[1]`, `joints.stiffness[2]`).
    pub fn key(&self) -> Option<String> {
        match self {
            DynError::Length { what, .. } => Some((*what).to_string()),
            DynError::Robot(e) => e.key(),
            DynError::Config(e) => e.key(),
            DynError::Dof { .. } | DynError::Singular { .. } => None,
        }
    }
}

fn dof_message(n: usize) -> String {
    if n == 0 {
        "the chain to the end-effector frame has no movable joint".into()
    } else {
        format!("the chain has {n} joints; this build handles 1 to {MAX_DOF}")
    }
}

fn check(what: &'static str, v: &[f64], expected: usize) -> Result<(), DynError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(DynError::Length {
            what,
            expected,
            found: v.len(),
        })
    }
}

fn vector<const R: usize>(what: &'static str, v: &[f64]) -> Result<SVector<f64, R>, DynError> {
    check(what, v, R)?;
    Ok(SVector::from_column_slice(v))
}

/// Writes `m` row-major into `out`.
fn write<const R: usize, const C: usize>(
    what: &'static str,
    m: &SMatrix<f64, R, C>,
    out: &mut [f64],
) -> Result<(), DynError> {
    check(what, out, R * C)?;
    for r in 0..R {
        for c in 0..C {
            out[r * C + c] = m[(r, c)];
        }
    }
    Ok(())
}

/// A computation generic over the number of joints, run by
/// [`DynModel::visit`] with the typed model.
pub trait DofVisitor {
    /// What it returns.
    type Output;
    /// Runs on the model of `N` joints.
    fn visit<const N: usize>(self, model: &Model<N>) -> Self::Output;
}

/// A model with its workspace.
#[derive(Clone, Debug)]
pub struct ModelState<const N: usize> {
    model: Model<N>,
    data: Data<N>,
    ops: OpSpace<N>,
}

impl<const N: usize> ModelState<N> {
    fn new(model: Model<N>) -> Self {
        Self {
            data: model.make_data(),
            model,
            ops: OpSpace::default(),
        }
    }
}

crate::dof_enum!(
    #[derive(Clone, Debug)]
    enum ModelInner of ModelState
);

/// A rigid-body model of 1 to [`MAX_DOF`] joints behind one type, with its
/// workspace: every quantity of the dynamics crate on slices (joint vectors
/// of length `dof()`, matrices row-major; the Jacobian `6 × dof`,
/// LOCAL_WORLD_ALIGNED, `[linear; angular]`). Each method checks the
/// lengths and does not allocate.
#[derive(Clone, Debug)]
pub struct DynModel(ModelInner);

macro_rules! model_from {
    ($($n:literal $v:ident),*) => {$(
        impl From<Model<$n>> for DynModel {
            fn from(model: Model<$n>) -> Self {
                DynModel(ModelInner::$v(Box::new(ModelState::new(model))))
            }
        }
    )*};
}
model_from!(1 D1, 2 D2, 3 D3, 4 D4, 5 D5, 6 D6, 7 D7, 8 D8, 9 D9, 10 D10, 11 D11, 12 D12);

impl DynModel {
    /// The model of a loaded URDF chain.
    ///
    /// # Errors
    /// [`DynError::Dof`] for a chain of more than [`MAX_DOF`] or no joints,
    /// [`DynError::Robot`] if the chain cannot be built.
    pub fn from_chain(chain: &LoadedChain) -> Result<Self, DynError> {
        let urdf = |e: impedance_urdf::UrdfError| DynError::Robot(RobotError::Urdf(e.to_string()));
        crate::dof_build!(chain.dof(), ModelInner, N => chain.into_model::<N>().map(ModelState::new).map_err(urdf),
            otherwise => Err(DynError::Dof { file: chain.file.clone(), found: chain.dof() }))
        .map(DynModel)
    }

    /// Loads the chain from the URDF root to `options.ee_frame`.
    ///
    /// # Errors
    /// As [`DynModel::from_chain`], and the loader's errors (file, element,
    /// value).
    pub fn load(urdf: &Path, options: &LoadOptions) -> Result<Self, DynError> {
        let chain = load_chain(urdf, options)
            .map_err(|e| DynError::Robot(RobotError::Urdf(e.to_string())))?;
        Self::from_chain(&chain)
    }

    /// Runs `visitor` with the typed model.
    pub fn visit<V: DofVisitor>(&self, visitor: V) -> V::Output {
        crate::dof_match!(&self.0, ModelInner, s => visitor.visit(&s.model))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        crate::dof_match!(&self.0, ModelInner, s => s.model.joint_names().len())
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        crate::dof_match!(&self.0, ModelInner, s => s.model.name())
    }

    /// The joint names, base to tip.
    pub fn joint_names(&self) -> &[String] {
        crate::dof_match!(&self.0, ModelInner, s => s.model.joint_names())
    }

    /// The joint limits of the URDF, base to tip: position (rad or m;
    /// infinite for a continuous joint), velocity (rad/s or m/s) and effort
    /// (N·m or N; infinite where not given).
    pub fn limits(&self) -> &[JointLimits] {
        crate::dof_match!(&self.0, ModelInner, s => &s.model.limits()[..])
    }

    /// The name of the end-effector frame.
    pub fn ee_frame_name(&self) -> &str {
        crate::dof_match!(&self.0, ModelInner, s => s.model.ee_frame_name())
    }

    /// Joint-space inertia `M(q)` (N×N, kg·m²).
    ///
    /// # Errors
    /// [`DynError::Length`] for a slice of the wrong length.
    pub fn mass_matrix(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            write("out", crba(&s.model, &mut s.data, &q), out)
        })
    }

    /// Gravity torque `g(q)` (N·m).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn gravity(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            write("out", gravity(&s.model, &mut s.data, &q), out)
        })
    }

    /// `C(q, q̇) q̇ + g(q)` (N·m).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn nle(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
            write("out", nonlinear_effects(&s.model, &mut s.data, &q, &qd), out)
        })
    }

    /// The Christoffel-symbol Coriolis matrix `C(q, q̇)` (N×N, N·m·s).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn coriolis(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
            write("out", coriolis_matrix(&s.model, &mut s.data, &q, &qd), out)
        })
    }

    /// Inverse dynamics `τ = M q̈ + C q̇ + g` by RNEA (N·m).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn rnea(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let (q, qd, qdd) = (vector("q", q)?, vector("qd", qd)?, vector("qdd", qdd)?);
            write("out", rnea(&s.model, &mut s.data, &q, &qd, &qdd), out)
        })
    }

    /// Forward dynamics `q̈ = M⁻¹ (τ − C q̇ − g)` (rad/s²).
    ///
    /// # Errors
    /// [`DynError::Length`]; [`DynError::Singular`] if `M` is not positive
    /// definite.
    pub fn aba(
        &mut self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let (q, qd, tau) = (vector("q", q)?, vector("qd", qd)?, vector("tau", tau)?);
            let qdd = forward_dynamics(&s.model, &mut s.data, &q, &qd, &tau)
                .map_err(|_| DynError::Singular { what: "M" })?;
            write("out", qdd, out)
        })
    }

    /// End-effector placement: `position` (3, m) and `rotation` (3×3
    /// row-major), world frame.
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn ee_pose(
        &mut self,
        q: &[f64],
        position: &mut [f64],
        rotation: &mut [f64],
    ) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            ee_jacobian(&s.model, &mut s.data, &q);
            let x = s.data.o_m_ee;
            write("position", &x.trans, position)?;
            write("rotation", &x.rot, rotation)
        })
    }

    /// End-effector Jacobian (6×N, LOCAL_WORLD_ALIGNED, `[linear; angular]`).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn jacobian(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            write("out", ee_jacobian(&s.model, &mut s.data, &q), out)
        })
    }

    /// `J̇ q̇` (6, `[m/s²; rad/s²]`).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn jdot_qd(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
            write("out", ee_jdot_qd(&s.model, &mut s.data, &q, &qd), out)
        })
    }

    /// Operational-space inertia `Λ = (J M⁻¹ Jᵀ)⁻¹` (6×6; kg, kg·m).
    ///
    /// # Errors
    /// [`DynError::Length`]; [`DynError::Singular`] where `J` has lost rank.
    pub fn op_space_inertia(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            lambda(s, &q)?;
            write("out", &s.ops.lambda, out)
        })
    }

    /// The static null-space projector `N1 = I − J⁺J` (15) (N×N).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn n1(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            let j = *ee_jacobian(&s.model, &mut s.data, &q);
            write("out", s.ops.compute_n1(&j), out)
        })
    }

    /// The dynamically consistent projector `N3 = I − Jᵀ Λ J M⁻¹` (18)
    /// with the rigid-body `M` (N×N).
    ///
    /// # Errors
    /// [`DynError::Length`]; [`DynError::Singular`] where `J` has lost rank.
    pub fn n3(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ModelInner, s => {
            let q = vector("q", q)?;
            let j = lambda(s, &q)?;
            write("out", s.ops.compute_n3(&j), out)
        })
    }
}

/// `Λ` into `s.ops` at `q`; returns `J`.
fn lambda<const N: usize>(
    s: &mut ModelState<N>,
    q: &SVector<f64, N>,
) -> Result<SMatrix<f64, 6, N>, DynError> {
    let m = *crba(&s.model, &mut s.data, q);
    let j = *ee_jacobian(&s.model, &mut s.data, q);
    let chol = Cholesky::new(&m).ok_or(DynError::Singular { what: "M" })?;
    s.ops
        .compute_lambda(&chol, &j)
        .map_err(|_| DynError::Singular {
            what: "J M⁻¹ Jᵀ"
        })?;
    Ok(j)
}

crate::dof_enum!(
    #[derive(Clone, Debug)]
    enum RobotInner of Robot
);

/// A robot file loaded for 1 to [`MAX_DOF`] joints behind one type: the
/// rigid-body model of its URDF chain, its flexible-joint and drive
/// parameters ([`RobotParams`]) and its start pose, on slices (base to tip,
/// link-side units).
#[derive(Clone, Debug)]
pub struct DynRobot(RobotInner);

impl DynRobot {
    /// Loads a robot file (the number of joints is read from it).
    ///
    /// # Errors
    /// The robot file's and the URDF's errors (naming the file and key),
    /// [`DynError::Dof`].
    pub fn load(robot_file: &Path) -> Result<Self, DynError> {
        let dof = robot_dof(robot_file)?;
        crate::dof_build!(dof, RobotInner, N => load_robot::<N>(robot_file).map_err(DynError::from),
            otherwise => Err(DynError::Dof { file: robot_file.display().to_string(), found: dof }))
        .map(DynRobot)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        crate::dof_match!(&self.0, RobotInner, r => r.q0.len())
    }

    /// The robot's name.
    pub fn name(&self) -> &str {
        crate::dof_match!(&self.0, RobotInner, r => &r.name)
    }

    /// The robot file.
    pub fn file(&self) -> &Path {
        crate::dof_match!(&self.0, RobotInner, r => &r.file)
    }

    /// The URDF the robot file names.
    pub fn urdf(&self) -> &Path {
        crate::dof_match!(&self.0, RobotInner, r => &r.urdf)
    }

    /// The rigid-body model of the links (end effector: the robot file's
    /// `ee_frame`), with a workspace of its own.
    pub fn model(&self) -> DynModel {
        crate::dof_match!(&self.0, RobotInner, r => DynModel::from(r.model.clone()))
    }

    /// The start pose of the robot file, rad.
    pub fn q0(&self) -> &[f64] {
        crate::dof_match!(&self.0, RobotInner, r => r.q0.as_slice())
    }

    /// One of the per-joint parameters, by its robot-file name:
    /// `motor_inertia` (`B`, kg·m²), `stiffness` (`K`, N·m/rad), `damping`
    /// (`D`, N·m·s/rad), `coulomb` (N·m), `viscous` (N·m·s/rad), `tau_max`
    /// (N·m), `velocity_max` (rad/s), `k_t` (`K_T` of (3)), `k_s` (`K_S` of
    /// (3), s); `None` for another name.
    pub fn joint_parameter(&self, name: &str) -> Option<&[f64]> {
        crate::dof_match!(&self.0, RobotInner, r => {
            let p = &r.params;
            Some(match name {
                "motor_inertia" => p.b.as_slice(),
                "stiffness" => p.k.as_slice(),
                "damping" => p.d.as_slice(),
                "coulomb" => p.coulomb.as_slice(),
                "viscous" => p.viscous.as_slice(),
                "tau_max" => p.tau_max.as_slice(),
                "velocity_max" => p.qd_max.as_slice(),
                "k_t" => p.k_t.as_slice(),
                "k_s" => p.k_s.as_slice(),
                _ => return None,
            })
        })
    }

    /// The names [`DynRobot::joint_parameter`] knows.
    pub const JOINT_PARAMETERS: [&'static str; 9] = [
        "motor_inertia",
        "stiffness",
        "damping",
        "coulomb",
        "viscous",
        "tau_max",
        "velocity_max",
        "k_t",
        "k_s",
    ];

    /// Velocity scale `ε` of the smoothed sign of the motor friction, rad/s.
    pub fn friction_smoothing(&self) -> f64 {
        crate::dof_match!(&self.0, RobotInner, r => r.params.friction_eps)
    }
}

/// A controller with its input and output buffers, the model it was built
/// on (for [`DynController::hold`]), its period and the last time stamp.
#[derive(Clone, Debug)]
pub struct ControllerState<const N: usize> {
    controller: AnyController<N>,
    input: Input<N>,
    output: Output<N>,
    model: Model<N>,
    period: f64,
    last_t: Option<f64>,
}

macro_rules! controller_from {
    ($($n:literal $v:ident),*) => {$(
        impl From<ControllerState<$n>> for DynController {
            fn from(state: ControllerState<$n>) -> Self {
                DynController(ControllerInner::$v(Box::new(state)))
            }
        }
    )*};
}
controller_from!(1 D1, 2 D2, 3 D3, 4 D4, 5 D5, 6 D6, 7 D7, 8 D8, 9 D9, 10 D10, 11 D11, 12 D12);

/// The parameters of links driven without a flexible-joint or motor model:
/// no motor inertia, no torque loop; the ratings are the URDF's limits.
fn rigid_params<const N: usize>(model: &Model<N>) -> RobotParams<N> {
    let limits = model.limits();
    RobotParams {
        b: SVector::zeros(),
        k: SVector::zeros(),
        d: SVector::zeros(),
        coulomb: SVector::zeros(),
        viscous: SVector::zeros(),
        friction_eps: 1.0,
        k_t: SVector::zeros(),
        k_s: SVector::zeros(),
        tau_max: SVector::from_fn(|i, _| limits[i].effort),
        qd_max: SVector::from_fn(|i, _| limits[i].velocity),
        compensation: crate::friction::FrictionCompensationParams::none(),
    }
}

/// `config` with `type = "impedance"` where it has no `type`.
fn with_type(config: &toml::Value) -> toml::Value {
    let mut config = config.clone();
    if let Some(t) = config.as_table_mut() {
        t.entry("type")
            .or_insert_with(|| toml::Value::String("impedance".into()));
    }
    config
}

/// Builds the controller of `config` (with its `type`) for `model`, the
/// setpoint at the end-effector pose at `q0`.
fn build_state<const N: usize>(
    model: &Model<N>,
    params: &RobotParams<N>,
    torque_loop: bool,
    q0: &SVector<f64, N>,
    config: &toml::Value,
) -> Result<ControllerState<N>, DynError> {
    let ctx = BuildContext {
        model,
        robot: params,
        torque_loop,
        period: DEFAULT_PERIOD,
    };
    let controller = <AnyFactory as ControllerFactory<N>>::build(&ctx, config)?;
    let period = config
        .get("period")
        .and_then(|p| p.as_float().or_else(|| p.as_integer().map(|i| i as f64)))
        .unwrap_or(DEFAULT_PERIOD);
    let mut input = Input::hold(*q0, SVector::zeros(), Placement::identity());
    input.x_d = ee_pose_at(model, q0);
    Ok(ControllerState {
        controller,
        input,
        output: Output::default(),
        model: model.clone(),
        period,
        last_t: None,
    })
}

crate::dof_enum!(
    #[derive(Clone, Debug)]
    enum ControllerInner of ControllerState
);

/// A controller (`type = "impedance"` or `"gravity_pd"`, see
/// [`crate::factory`]) for an arm of 1 to [`MAX_DOF`] joints behind one
/// type, on slices. It holds the setpoint ([`DynController::set_setpoint`];
/// the `smoothing.setpoint` filter smooths its changes) and applies online
/// changes as the scenario events do, with the same smoothing.
#[derive(Clone, Debug)]
pub struct DynController(ControllerInner);

/// The default controller period where neither the configuration nor the
/// caller gives one, s.
pub const DEFAULT_PERIOD: f64 = 1e-3;

impl DynController {
    /// Builds the controller of the TOML table `config` for the robot of the
    /// robot file `robot_file` (its URDF and its `B` and `K_T`, with the
    /// joint torque loop in place). Without a `type` key the table is an
    /// impedance controller's configuration; `period` defaults to
    /// [`DEFAULT_PERIOD`].
    ///
    /// # Errors
    /// The robot file's errors, [`DynError::Dof`], and the configuration's
    /// (naming the key).
    pub fn from_toml_value(robot_file: &Path, config: &toml::Value) -> Result<Self, DynError> {
        Self::for_robot(&DynRobot::load(robot_file)?, config)
    }

    /// Builds the controller of the TOML table `config` for a loaded robot
    /// file: its model, its `B` and `K_T` with the joint torque loop in
    /// place; the setpoint at the end-effector pose of its start pose.
    ///
    /// # Errors
    /// The configuration's errors (naming the key).
    pub fn for_robot(robot: &DynRobot, config: &toml::Value) -> Result<Self, DynError> {
        let config = with_type(config);
        crate::dof_match!(&robot.0, RobotInner, r => {
            build_state(&r.model, &r.params, true, &r.q0, &config).map(DynController::from)
        })
    }

    /// Builds the controller of the TOML table `config` for a rigid-body
    /// model alone: no motor inertia and no torque loop, so `M̄ = M` unless
    /// the table's `[reduced_inertia]` gives `B` and `K_T` (4); the setpoint
    /// at the end-effector pose at `q = 0`.
    ///
    /// # Errors
    /// The configuration's errors (naming the key).
    pub fn for_model(model: &DynModel, config: &toml::Value) -> Result<Self, DynError> {
        let config = with_type(config);
        crate::dof_match!(&model.0, ModelInner, s => {
            let q0 = SVector::zeros();
            build_state(&s.model, &rigid_params(&s.model), false, &q0, &config)
                .map(DynController::from)
        })
    }

    /// As [`DynController::from_toml_value`] from TOML text.
    ///
    /// # Errors
    /// As [`DynController::from_toml_value`]; a TOML syntax error names
    /// `source_name`.
    pub fn from_toml_str(
        robot_file: &Path,
        config: &str,
        source_name: &str,
    ) -> Result<Self, DynError> {
        let value: toml::Table = config.parse().map_err(|e: toml::de::Error| {
            DynError::Config(ConfigError::Toml {
                source_name: source_name.to_string(),
                message: e.to_string().trim_end().to_string(),
            })
        })?;
        Self::from_toml_value(robot_file, &toml::Value::Table(value))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        crate::dof_match!(&self.0, ControllerInner, s => s.input.q.len())
    }

    /// The controller's `type`.
    pub fn type_name(&self) -> &'static str {
        crate::dof_match!(&self.0, ControllerInner, s => s.controller.type_name())
    }

    /// The controller period: the configuration's `period` or
    /// [`DEFAULT_PERIOD`], s.
    pub fn period(&self) -> f64 {
        crate::dof_match!(&self.0, ControllerInner, s => s.period)
    }

    /// Forgets the run-time state (and the last time stamp of
    /// [`DynController::update_stamped`]) and prepares the first cycle at
    /// `(q, q̇)` (rad, rad/s). The setpoint is kept.
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ControllerInner, s => {
            let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
            s.controller.reset(&q, &qd);
            s.last_t = None;
            Ok(())
        })
    }

    /// Sets the setpoint to the end-effector pose (world frame) at `q`
    /// (rad), at rest: zero twist and acceleration.
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn hold(&mut self, q: &[f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ControllerInner, s => {
            let q = vector("q", q)?;
            s.input.x_d = ee_pose_at(&s.model, &q);
            s.input.v_d = Vector6::zeros();
            s.input.a_d = Vector6::zeros();
            Ok(())
        })
    }

    /// The setpoint pose: position (m) and rotation (3×3 row-major), world
    /// frame.
    pub fn setpoint(&self) -> ([f64; 3], [f64; 9]) {
        crate::dof_match!(&self.0, ControllerInner, s => {
            let x = &s.input.x_d;
            let mut rotation = [0.0; 9];
            for r in 0..3 {
                for c in 0..3 {
                    rotation[3 * r + c] = x.rot[(r, c)];
                }
            }
            ([x.trans.x, x.trans.y, x.trans.z], rotation)
        })
    }

    /// The setpoint the next cycles use: `position` (3, m) and `rotation`
    /// (3×3 row-major) of the end effector in the world frame, and its twist
    /// and acceleration (6 each, `[linear; angular]`, world axes; zero if
    /// `None`).
    ///
    /// # Errors
    /// [`DynError::Length`]; [`DynError::Config`] naming `rotation` if it is
    /// not a rotation matrix ([`crate::orientation::is_rotation`]: finite,
    /// orthonormal within [`crate::tolerances::ROTATION_TOL`], `det = +1`).
    /// Nothing is changed then.
    pub fn set_setpoint(
        &mut self,
        position: &[f64],
        rotation: &[f64],
        twist: Option<&[f64]>,
        acceleration: Option<&[f64]>,
    ) -> Result<(), DynError> {
        let p: Vector3<f64> = vector("position", position)?;
        check("rotation", rotation, 9)?;
        let r = Matrix3::from_row_slice(rotation);
        if !crate::orientation::is_rotation(&r) {
            return Err(DynError::Config(ConfigError::Invalid {
                key: "rotation",
                reason: format!(
                    "{rotation:?} is not a rotation matrix (RᵀR = I within {:e}, det R = +1)",
                    crate::tolerances::ROTATION_TOL
                ),
            }));
        }
        let six = |what, v: Option<&[f64]>| v.map_or(Ok(Vector6::zeros()), |v| vector(what, v));
        let (v_d, a_d) = (six("twist", twist)?, six("acceleration", acceleration)?);
        crate::dof_match!(&mut self.0, ControllerInner, s => {
            s.input.x_d = Placement::new(r, p);
            s.input.v_d = v_d;
            s.input.a_d = a_d;
            Ok(())
        })
    }

    /// One control cycle: the time stamp `t` and measured period `dt` (s;
    /// `dt ≤ 0` for the configured period), `q`, `q̇`, the measured joint
    /// torque `tau` (N·m) and optionally the measured end-effector wrench
    /// (6, `[N; N·m]`, world axes) in; `τ_d` (N·m) written to `tau_d`.
    /// No allocation.
    ///
    /// # Errors
    /// [`DynError::Length`] (nothing is computed then).
    #[allow(clippy::too_many_arguments)] // the measured signals of one cycle
    pub fn update(
        &mut self,
        t: f64,
        dt: f64,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        wrench: Option<&[f64]>,
        tau_d: &mut [f64],
    ) -> Result<(), DynError> {
        let f_ext = match wrench {
            Some(w) => Some(vector::<6>("wrench", w)?),
            None => None,
        };
        crate::dof_match!(&mut self.0, ControllerInner, s => {
            let n = s.input.q.len();
            check("tau_d", tau_d, n)?;
            s.input.t = t;
            s.input.dt = dt;
            s.input.q = vector("q", q)?;
            s.input.qd = vector("qd", qd)?;
            s.input.tau = vector("tau", tau)?;
            s.input.f_ext = f_ext;
            s.controller.update(&s.input, &mut s.output);
            tau_d.copy_from_slice(s.output.tau_d.as_slice());
            Ok(())
        })
    }

    /// [`DynController::update`] with the period measured from the time
    /// stamps: `t` (s) or, without one, the last time stamp plus
    /// [`DynController::period`] (0 at the first cycle); `dt` is the time
    /// since the last cycle, the configured period at the first cycle after
    /// a reset or for a time stamp that does not advance. Without `tau`
    /// the measured joint torque is zero (the impedance controller and the
    /// gravity PD do not use it). No allocation.
    ///
    /// # Errors
    /// [`DynError::Length`] (nothing is computed then, and the time stamp
    /// is not taken).
    #[allow(clippy::too_many_arguments)] // the measured signals of one cycle
    pub fn update_stamped(
        &mut self,
        t: Option<f64>,
        q: &[f64],
        qd: &[f64],
        tau: Option<&[f64]>,
        wrench: Option<&[f64]>,
        tau_d: &mut [f64],
    ) -> Result<(), DynError> {
        let (period, last) = crate::dof_match!(&self.0, ControllerInner, s => (s.period, s.last_t));
        let t = t.unwrap_or_else(|| last.map_or(0.0, |l| l + period));
        let dt = match last {
            Some(l) if t > l => t - l,
            _ => -1.0,
        };
        const ZEROS: [f64; MAX_DOF] = [0.0; MAX_DOF];
        let n = self.dof();
        let tau = tau.unwrap_or(&ZEROS[..n]);
        self.update(t, dt, q, qd, tau, wrench, tau_d)?;
        crate::dof_match!(&mut self.0, ControllerInner, s => s.last_t = Some(t));
        Ok(())
    }

    /// The diagnostics of the last cycle.
    pub fn last_diagnostics(&self) -> Diagnostics {
        crate::dof_match!(&self.0, ControllerInner, s => s.output.diagnostics)
    }

    /// Names of the diagnostic channels, with units. Allocates.
    pub fn diagnostic_names(&self) -> Vec<String> {
        crate::dof_match!(&self.0, ControllerInner, s => s.controller.diagnostic_names())
    }

    /// The diagnostic channels of the last cycle, in the order of
    /// [`DynController::diagnostic_names`].
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn diagnostics(&self, out: &mut [f64]) -> Result<(), DynError> {
        let n = self.diagnostic_names().len();
        check("out", out, n)?;
        crate::dof_match!(&self.0, ControllerInner, s => s.controller.diagnostics(out));
        Ok(())
    }

    /// Applies an online change (as a scenario event does).
    ///
    /// # Errors
    /// [`DynError::Config`] if the controller refuses it.
    pub fn apply(&mut self, command: &AnyCommand) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ControllerInner, s => s.controller.apply(command))?;
        Ok(())
    }

    /// New stiffness `K_d` (6×6 row-major, symmetric positive definite;
    /// N/m, N·m/rad), approached with the `smoothing.stiffness` time constant.
    ///
    /// # Errors
    /// [`DynError::Length`], or the controller's refusal.
    pub fn set_stiffness(&mut self, k: &[f64]) -> Result<(), DynError> {
        check("stiffness", k, 36)?;
        let k = nalgebra::Matrix6::from_row_slice(k);
        self.apply(&AnyCommand::Impedance(ImpedanceCommand::Stiffness(
            Box::new(k),
        )))
    }

    /// A new damping design and/or damping ratios (6: x, y, z, roll, pitch,
    /// yaw), the ratios approached like the stiffness.
    ///
    /// # Errors
    /// [`DynError::Length`], or the controller's refusal (a ξ out of the
    /// design's range).
    pub fn set_damping(
        &mut self,
        design: Option<DampingDesign>,
        xi: Option<&[f64]>,
    ) -> Result<(), DynError> {
        if let Some(d) = design {
            self.apply(&AnyCommand::Impedance(ImpedanceCommand::Damping(d)))?;
        }
        if let Some(xi) = xi {
            let xi = vector::<6>("xi", xi)?;
            self.apply(&AnyCommand::Impedance(ImpedanceCommand::DampingRatios(xi)))?;
        }
        Ok(())
    }

    /// Switches the null-space projection (blended over
    /// `nullspace.switch_time`).
    ///
    /// # Errors
    /// The controller's refusal.
    pub fn set_projection(&mut self, projection: Projection) -> Result<(), DynError> {
        self.apply(&AnyCommand::Impedance(ImpedanceCommand::Projection(
            projection,
        )))
    }
}

fn ee_pose_at<const N: usize>(model: &Model<N>, q: &SVector<f64, N>) -> Placement {
    let mut data = model.make_data();
    ee_jacobian(model, &mut data, q);
    data.o_m_ee
}
