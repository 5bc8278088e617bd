//! The one coupling to the simulator and the controller crates: the
//! flexible-joint plant of the FR3 with the robot's own joint torque loop
//! (3) and its internal gravity compensation, behind the small interface the
//! virtual robot needs.
//!
//! Per millisecond (one robot cycle) the plant takes `n` integration steps
//! (RK4, `n` from the stability bound of the plant at its start pose,
//! a multiple of 3) and the torque loop runs every `n / 3` steps (3 kHz):
//! `τ_d = τ_J,d + g(q)` (the client's command excludes gravity, the robot
//! adds it once per command, at the `q` of the state the command answers),
//! then (3) `τ_m = τ_d − K_T (τ − τ_d) − K_S τ̇` with the measured
//! joint torque `τ = K (θ − q)`, clamped at `±τ_max`.
//!
//! Simulator and controller items used (all public API):
//! `impedance_sim::{load_robot, Robot, RobotParams, Plant, PlantMode::Flexible,
//! PlantState, Integrator::Rk4, step_bound}` and the plant's `state`,
//! `advance`, `spring_torque`, `spring_torque_rate`; `RobotParams::torque_loop`
//! giving `impedance_control::JointTorqueController::update`; the rigid-body
//! model `impedance_rbd::{Model, Data, all_terms_with_coriolis, gravity}`
//! for the robot's own model quantities.

use std::path::Path;

use impedance_control::JointTorqueController;
use impedance_rbd::{all_terms_with_coriolis, Data, JointLimits, Model, Placement};
use impedance_sim::{load_robot, step_bound, Integrator, Plant, PlantMode, PlantState};
use nalgebra::{SMatrix, SVector};
use thiserror::Error;

/// Number of joints of the FR3.
pub const DOF: usize = 7;

/// Joint-space vector of the FR3.
pub type JVec = SVector<f64, DOF>;

/// Robot cycle, s (the 1 kHz of the FCI).
pub const CYCLE: f64 = 1e-3;

/// Torque-loop ticks per robot cycle (3 kHz).
pub const TORQUE_TICKS: usize = 3;

/// Failures of the plant adapter.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlantError {
    /// The robot file or its URDF could not be loaded.
    #[error("{0}")]
    Load(String),
    /// The robot file does not describe a 7-joint arm.
    #[error("{file}: the FCI describes 7 joints; this robot has {found}")]
    Dof {
        /// The robot file.
        file: String,
        /// Its number of joints.
        found: usize,
    },
    /// The integration failed (non-finite state, singular inertia).
    #[error("simulation failed: {0}")]
    Step(String),
}

/// What the joint sensors of the robot read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Link positions `q`, rad.
    pub q: JVec,
    /// Link velocities `q̇`, rad/s.
    pub dq: JVec,
    /// Motor positions `θ` (link side), rad.
    pub theta: JVec,
    /// Motor velocities `θ̇`, rad/s.
    pub dtheta: JVec,
    /// Joint torque `τ = K (θ − q)`, N·m.
    pub tau_j: JVec,
    /// Its rate `K (θ̇ − q̇)`, N·m/s.
    pub dtau_j: JVec,
}

/// The robot's model quantities at one state (its own rigid-body model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelTerms {
    /// Joint-space inertia `M(q)`, kg·m².
    pub m: SMatrix<f64, DOF, DOF>,
    /// Coriolis matrix `C(q, q̇)` (Christoffel), N·m·s/rad.
    pub c: SMatrix<f64, DOF, DOF>,
    /// Gravity torque `g(q)`, N·m.
    pub g: JVec,
    /// End-effector (flange) placement in the base frame.
    pub o_m_ee: Placement,
    /// End-effector Jacobian, LOCAL_WORLD_ALIGNED, `[v; ω]`.
    pub j: SMatrix<f64, 6, DOF>,
}

/// The FR3 plant with its torque loop.
#[derive(Clone, Debug)]
pub struct FlexiblePlant {
    plant: Plant<DOF>,
    torque_loop: JointTorqueController<DOF>,
    model: Model<DOF>,
    data: Data<DOF>,
    steps_per_cycle: usize,
    tau_max: JVec,
    qd_max: JVec,
    k: JVec,
    q0: JVec,
    name: String,
    urdf_path: std::path::PathBuf,
}

impl FlexiblePlant {
    /// Loads a robot file (TOML + URDF, the simulator's format) and builds
    /// the plant at rest at the file's initial pose, the springs carrying
    /// gravity.
    ///
    /// # Errors
    /// The file cannot be loaded, or it is not a 7-joint arm.
    pub fn load(path: &Path) -> Result<Self, PlantError> {
        let dof = impedance_sim::robot_dof(path).map_err(|e| PlantError::Load(e.to_string()))?;
        if dof != DOF {
            return Err(PlantError::Dof {
                file: path.display().to_string(),
                found: dof,
            });
        }
        let robot = load_robot::<DOF>(path).map_err(|e| PlantError::Load(e.to_string()))?;
        let model = robot.model.clone();
        let data = model.make_data();
        let mut plant = Plant::new(
            robot.model,
            robot.params.clone(),
            PlantMode::Flexible,
            Integrator::Rk4,
            CYCLE,
            PlantState::at_rest(robot.q0),
        );
        let bound = step_bound(&mut plant, Integrator::Rk4);
        let per_tick = (CYCLE / TORQUE_TICKS as f64 / bound.dt_max).ceil().max(1.0) as usize;
        let steps_per_cycle = per_tick * TORQUE_TICKS;
        plant.dt = CYCLE / steps_per_cycle as f64;
        let mut me = Self {
            torque_loop: robot.params.torque_loop(),
            tau_max: robot.params.tau_max,
            qd_max: robot.params.qd_max,
            k: robot.params.k,
            plant,
            model,
            data,
            steps_per_cycle,
            q0: robot.q0,
            name: robot.name,
            urdf_path: robot.urdf,
        };
        me.hold(&robot.q0);
        Ok(me)
    }

    /// Robot name from the file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The URDF the robot file names.
    pub fn urdf_path(&self) -> &Path {
        &self.urdf_path
    }

    /// The initial pose of the robot file, rad.
    pub fn q0(&self) -> &JVec {
        &self.q0
    }

    /// Plant integration steps per robot cycle.
    pub fn steps_per_cycle(&self) -> usize {
        self.steps_per_cycle
    }

    /// Joint limits of the URDF (position rad, velocity rad/s, effort N·m).
    pub fn limits(&self) -> &[JointLimits; DOF] {
        self.model.limits()
    }

    /// Torque limits `τ_max`, N·m.
    pub fn tau_max(&self) -> &JVec {
        &self.tau_max
    }

    /// Velocity limits, rad/s.
    pub fn qd_max(&self) -> &JVec {
        &self.qd_max
    }

    /// Brakes on: the arm at rest at `q`, the springs carrying gravity
    /// (`θ = q + K⁻¹ g(q)`, so `τ = g(q)`), velocities zero.
    pub fn hold(&mut self, q: &JVec) {
        let g = *impedance_rbd::gravity(&self.model, &mut self.data, q);
        self.plant.state = PlantState {
            q: *q,
            qd: JVec::zeros(),
            theta: q + g.component_div(&self.k),
            theta_dot: JVec::zeros(),
        };
    }

    /// Holds the arm where it is (after a reflex or at the end of a motion).
    pub fn hold_here(&mut self) {
        let q = self.plant.state.q;
        self.hold(&q);
    }

    /// One robot cycle (1 ms) under the client's torque command `tau_j_d`
    /// (N·m, without gravity): the torque loop (3) on `τ_d = τ_J,d + g(q_k)`
    /// at 3 kHz, the plant (1)–(2) in between. `g` is evaluated once, at the
    /// cycle's start `q_k` (the `q` of the state the command answers): the
    /// robot completes the client's command to the `τ_d` a controller that
    /// includes gravity itself would have sent, which is what its torque
    /// limit checks. (Re-evaluating `g(q)` at every 3 kHz tick moves a 40 mm
    /// step response by up to 6.2e-6 m against the in-process simulation,
    /// where the controller's `g(q_k)` is held for the period.) No allocation.
    ///
    /// # Errors
    /// [`PlantError::Step`] if the integration fails; the state is left at
    /// its last finite value.
    pub fn cycle(&mut self, tau_j_d: &JVec) -> Result<(), PlantError> {
        let per_tick = self.steps_per_cycle / TORQUE_TICKS;
        let q = self.plant.state.q;
        let g = *impedance_rbd::gravity(&self.model, &mut self.data, &q);
        for _ in 0..TORQUE_TICKS {
            let tau_d = tau_j_d + g;
            let tau = self.plant.spring_torque();
            let tau_dot = self.plant.spring_torque_rate();
            let mut tau_m = self.torque_loop.update(&tau_d, &tau, &tau_dot);
            for i in 0..DOF {
                tau_m[i] = tau_m[i].clamp(-self.tau_max[i], self.tau_max[i]);
            }
            for _ in 0..per_tick {
                self.plant
                    .advance(&tau_m)
                    .map_err(|e| PlantError::Step(e.to_string()))?;
            }
        }
        Ok(())
    }

    /// The joint sensors now.
    pub fn sensors(&self) -> Sensors {
        let s = &self.plant.state;
        Sensors {
            q: s.q,
            dq: s.qd,
            theta: s.theta,
            dtheta: s.theta_dot,
            tau_j: self.plant.spring_torque(),
            dtau_j: self.plant.spring_torque_rate(),
        }
    }

    /// The robot's model quantities at `(q, q̇)`. No allocation.
    pub fn model_terms(&mut self, q: &JVec, dq: &JVec) -> ModelTerms {
        all_terms_with_coriolis(&self.model, &mut self.data, q, dq);
        ModelTerms {
            m: self.data.m,
            c: self.data.c,
            g: self.data.g,
            o_m_ee: self.data.o_m_ee,
            j: self.data.j,
        }
    }

    /// Gravity torque `g(q)` of the robot's model, N·m.
    pub fn gravity(&mut self, q: &JVec) -> JVec {
        *impedance_rbd::gravity(&self.model, &mut self.data, q)
    }

    /// The gravity vector of the model in the base frame, m/s².
    pub fn gravity_vector(&self) -> [f64; 3] {
        let g = self.model.gravity();
        [g[0], g[1], g[2]]
    }
}

impl FlexiblePlant {
    /// Applies a constant external wrench `[f; m]` (N, N·m, base axes) at
    /// the flange from now on, or removes it (`None`): a push or a contact
    /// for tests of the collision reflexes. Allocates; not for the cycle.
    pub fn set_external_wrench(&mut self, w: Option<nalgebra::Vector6<f64>>) {
        self.plant.env.wrenches.clear();
        if let Some(wrench) = w {
            self.plant.env.wrenches.push(impedance_sim::WrenchProfile {
                shape: impedance_sim::ProfileShape::Constant,
                start: self.plant.time(),
                end: f64::INFINITY,
                wrench,
                frequency: 0.0,
                phase: 0.0,
            });
        }
    }
}
