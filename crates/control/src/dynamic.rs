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
    nonlinear_effects, rnea, Data, Model, OpSpace, Placement,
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
use crate::robot::{load_robot, robot_dof, RobotError};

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

/// A controller with its input and output buffers.
#[derive(Clone, Debug)]
pub struct ControllerState<const N: usize> {
    controller: AnyController<N>,
    input: Input<N>,
    output: Output<N>,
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
        let mut config = config.clone();
        if let Some(t) = config.as_table_mut() {
            t.entry("type")
                .or_insert_with(|| toml::Value::String("impedance".into()));
        }
        let dof = robot_dof(robot_file)?;
        crate::dof_build!(dof, ControllerInner, N => {
            load_robot::<N>(robot_file).map_err(DynError::from).and_then(|robot| {
                let ctx = BuildContext {
                    model: &robot.model,
                    robot: &robot.params,
                    torque_loop: true,
                    period: DEFAULT_PERIOD,
                };
                let controller = <AnyFactory as ControllerFactory<N>>::build(&ctx, &config)?;
                let mut input = Input::hold(robot.q0, SVector::zeros(), Placement::identity());
                input.x_d = ee_pose_at(&robot.model, &robot.q0);
                Ok(ControllerState { controller, input, output: Output::default() })
            })
        }, otherwise => Err(DynError::Dof { file: robot_file.display().to_string(), found: dof }))
        .map(DynController)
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

    /// Forgets the run-time state and prepares the first cycle at `(q, q̇)`
    /// (rad, rad/s).
    ///
    /// # Errors
    /// [`DynError::Length`].
    pub fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), DynError> {
        crate::dof_match!(&mut self.0, ControllerInner, s => {
            let (q, qd) = (vector("q", q)?, vector("qd", qd)?);
            s.controller.reset(&q, &qd);
            Ok(())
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
