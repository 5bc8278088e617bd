//! The virtual FR3's behaviour, one 1 ms cycle at a time, without I/O: the
//! motion state machine, the reflexes, the external-torque observer and the
//! state it reports. The [`server`](crate::server) moves bytes; this module
//! decides.
//!
//! Modes: idle (the arm held at rest, brakes on), a motion started by Move
//! (torque control, or the joint position / velocity generators with the
//! robot's joint impedance controller), reflex (the motion aborted, the arm
//! held, errors set until AutomaticErrorRecovery).
//!
//! Reflexes, checked every cycle of a motion; each aborts the motion with
//! [`MoveStatus::ReflexAborted`], sets the flag in `errors` (current) and
//! `reflex_reason` (last motion), and holds the arm:
//!
//! | cause | flag |
//! |---|---|
//! | a non-finite torque (or joint) command | `controller_torque_discontinuity` (`joint_motion_generator_velocity_discontinuity`) |
//! | a client torque with `|τ_J,d + g(q)| > τ_max` on a joint (the internal joint impedance controller saturates instead) | `tau_J_range_violation` |
//! | `|q̇| >` the velocity limit | `joint_velocity_violation` |
//! | `q` outside the URDF limits | `joint_position_limits_violation` |
//! | `|τ̂_ext| >` the upper torque threshold of SetCollisionBehavior | `joint_reflex` |
//! | `|F̂_ext| >` the upper force threshold | `cartesian_reflex` |
//! | more than [`MAX_MISSES`] of the last [`WINDOW`] commands missing | `communication_constraints_violation` |
//!
//! The thresholds "during acceleration" apply while some joint accelerates
//! faster than [`ACCELERATING`] (an assumption: the robot's own rule is not
//! published); the nominal ones otherwise.

use impedance_fci::service::{
    AutomaticErrorRecoveryStatus, MoveControllerMode, MoveMotionGeneratorMode, MoveRequest,
    MoveStatus, SetCollisionBehaviorRequest, SetLoadRequest, SetterStatus, StopMoveStatus,
};
use impedance_fci::state::IDENTITY;
use impedance_fci::{
    ControllerMode, ErrorFlag, ErrorFlags, MotionGeneratorMode, RobotCommand, RobotMode, RobotState,
};
use nalgebra::{Matrix3, Matrix4, SMatrix, Vector3, Vector6};

use crate::plant::{FlexiblePlant, JVec, ModelTerms, PlantError, Sensors, CYCLE, DOF};

/// Commands counted by `control_command_success_rate`.
pub const WINDOW: usize = 100;

/// Missing commands among the last [`WINDOW`] that trigger
/// `communication_constraints_violation` when exceeded.
pub const MAX_MISSES: usize = 20;

/// States of a motion after which missing commands count even if the
/// client has not sent one yet.
pub const START_GRACE: u32 = 20;

/// Joint acceleration above which the "acceleration" collision thresholds
/// apply, rad/s².
pub const ACCELERATING: f64 = 1.0;

/// Gain of the momentum observer of the external torque, 1/s (its filter
/// time constant is the inverse).
pub const OBSERVER_GAIN: f64 = 50.0;

/// Default joint stiffness of the internal joint impedance controller, N·m/rad
/// (libfranka's documented default).
pub const DEFAULT_K_THETA: [f64; 7] = [3000.0, 3000.0, 3000.0, 2500.0, 2500.0, 2000.0, 2000.0];

/// Damping ratio of the internal joint impedance controller (assumption).
pub const JOINT_IMPEDANCE_ZETA: f64 = 0.7;

/// The kind of motion running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionKind {
    /// The client's torques (`tau_J_d`).
    Torque,
    /// Joint positions `q_c`, tracked by the internal joint impedance controller.
    JointPosition,
    /// Joint velocities `dq_c`, integrated and tracked likewise.
    JointVelocity,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Motion {
    id: u32,
    kind: MotionKind,
    external: bool,
    states_sent: u32,
    started: bool,
    tau: JVec,
    q_c: JVec,
    dq_c: JVec,
    have_q_c: bool,
    /// Cycles since the last command arrived.
    since_command: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Idle,
    /// Move accepted; the state shows the motion after this many more states.
    Starting(u8, Motion),
    Moving(Motion),
    Reflex,
}

/// Counters of a run, for reports and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Robot cycles run.
    pub cycles: u64,
    /// Cycles of a motion that counted a command.
    pub commands_expected: u64,
    /// Of those, the commands that arrived.
    pub commands_received: u64,
    /// Reflexes triggered.
    pub reflexes: u64,
}

/// The momentum observer `r = K_O (M q̇ − ∫(τ_J + Cᵀ q̇ − g + r) dt − p₀)`
/// of the external joint torque (the torque the environment exerts on the
/// links, N·m), a first-order filter of time constant `1/K_O`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Observer {
    integral: JVec,
    p0: JVec,
    r: JVec,
}

impl Observer {
    fn reset(&mut self, terms: &ModelTerms, dq: &JVec) {
        self.integral = JVec::zeros();
        self.p0 = terms.m * dq;
        self.r = JVec::zeros();
    }

    fn update(&mut self, terms: &ModelTerms, s: &Sensors) {
        let beta = terms.c.transpose() * s.dq - terms.g;
        self.integral += (s.tau_j + beta + self.r) * CYCLE;
        self.r = (terms.m * s.dq - self.integral - self.p0) * OBSERVER_GAIN;
    }
}

/// The virtual robot.
#[derive(Clone, Debug)]
pub struct VirtualRobot {
    plant: FlexiblePlant,
    mode: Mode,
    collision: SetCollisionBehaviorRequest,
    k_theta: [f64; 7],
    k_x: [f64; 6],
    ee_t_k: [f64; 16],
    ne_t_ee: [f64; 16],
    load: SetLoadRequest,
    errors: ErrorFlags,
    reflex_reason: ErrorFlags,
    message_id: u64,
    window: [bool; WINDOW],
    window_pos: usize,
    window_len: usize,
    window_misses: usize,
    observer: Observer,
    sensors: Sensors,
    terms: ModelTerms,
    dq_prev: JVec,
    tau_ext: JVec,
    f_ext: Vector6<f64>,
    joint_contact: [bool; 7],
    joint_collision: [bool; 7],
    cartesian_contact: [bool; 6],
    cartesian_collision: [bool; 6],
    move_response: Option<(u32, MoveStatus)>,
    counters: Counters,
    failure: Option<PlantError>,
}

impl VirtualRobot {
    /// A robot at rest at the plant's initial pose, idle, message id 0.
    pub fn new(mut plant: FlexiblePlant) -> Self {
        let q0 = *plant.q0();
        plant.hold(&q0);
        let sensors = plant.sensors();
        let terms = plant.model_terms(&sensors.q, &sensors.dq);
        let mut observer = Observer {
            integral: JVec::zeros(),
            p0: JVec::zeros(),
            r: JVec::zeros(),
        };
        observer.reset(&terms, &sensors.dq);
        Self {
            plant,
            mode: Mode::Idle,
            collision: SetCollisionBehaviorRequest {
                lower_torque_thresholds_acceleration: [20.0; 7],
                upper_torque_thresholds_acceleration: [40.0; 7],
                lower_torque_thresholds_nominal: [20.0; 7],
                upper_torque_thresholds_nominal: [40.0; 7],
                lower_force_thresholds_acceleration: [20.0; 6],
                upper_force_thresholds_acceleration: [40.0; 6],
                lower_force_thresholds_nominal: [20.0; 6],
                upper_force_thresholds_nominal: [40.0; 6],
            },
            k_theta: DEFAULT_K_THETA,
            k_x: [3000.0, 3000.0, 3000.0, 300.0, 300.0, 300.0],
            ee_t_k: IDENTITY.map(f64::from),
            ne_t_ee: IDENTITY.map(f64::from),
            load: SetLoadRequest {
                m_load: 0.0,
                f_x_cload: [0.0; 3],
                i_load: [0.0; 9],
            },
            errors: ErrorFlags::NONE,
            reflex_reason: ErrorFlags::NONE,
            message_id: 0,
            window: [false; WINDOW],
            window_pos: 0,
            window_len: 0,
            window_misses: 0,
            observer,
            sensors,
            terms,
            dq_prev: JVec::zeros(),
            tau_ext: JVec::zeros(),
            f_ext: Vector6::zeros(),
            joint_contact: [false; 7],
            joint_collision: [false; 7],
            cartesian_contact: [false; 6],
            cartesian_collision: [false; 6],
            move_response: None,
            counters: Counters::default(),
            failure: None,
        }
    }

    /// The plant (for tests and reports).
    pub fn plant(&self) -> &FlexiblePlant {
        &self.plant
    }

    /// The plant, mutable (test set-ups: external wrenches).
    pub fn plant_mut(&mut self) -> &mut FlexiblePlant {
        &mut self.plant
    }

    /// The id of the last state produced.
    pub fn message_id(&self) -> u64 {
        self.message_id
    }

    /// Counters of the run.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The failure of the simulation, if it failed (the robot then holds and
    /// refuses motions).
    pub fn failure(&self) -> Option<&PlantError> {
        self.failure.as_ref()
    }

    /// The errors active now (`current_errors`).
    pub fn state_errors(&self) -> &ErrorFlags {
        &self.errors
    }

    /// Whether a motion is running (shown in the state).
    pub fn moving(&self) -> bool {
        matches!(self.mode, Mode::Moving(_))
    }

    /// Whether a running motion has received its first command (lockstep
    /// waits for commands only then).
    pub fn commanded(&self) -> bool {
        matches!(self.mode, Mode::Moving(m) if m.started)
    }

    /// The final Move response to send (motion id and status), once.
    pub fn take_move_response(&mut self) -> Option<(u32, MoveStatus)> {
        self.move_response.take()
    }

    // ----- service commands -----

    /// Move: starts a motion (respond [`MoveStatus::MotionStarted`]) or refuses it.
    pub fn start_move(&mut self, id: u32, req: &MoveRequest) -> MoveStatus {
        if self.failure.is_some() || !matches!(self.mode, Mode::Idle) {
            return MoveStatus::CommandNotPossibleRejected;
        }
        if req.use_async_motion_generator {
            return MoveStatus::CommandNotPossibleRejected;
        }
        let kind = match req.motion_generator_mode {
            MoveMotionGeneratorMode::None => MotionKind::Torque,
            MoveMotionGeneratorMode::JointPosition => MotionKind::JointPosition,
            MoveMotionGeneratorMode::JointVelocity => MotionKind::JointVelocity,
            MoveMotionGeneratorMode::CartesianPosition
            | MoveMotionGeneratorMode::CartesianVelocity => {
                return MoveStatus::CommandNotPossibleRejected
            }
        };
        let external = req.controller_mode == MoveControllerMode::ExternalController;
        if kind == MotionKind::Torque && !external {
            return MoveStatus::InvalidArgumentRejected;
        }
        let q = self.sensors.q;
        self.reflex_reason = ErrorFlags::NONE;
        self.window_len = 0;
        self.window_pos = 0;
        self.window_misses = 0;
        self.mode = Mode::Starting(
            1,
            Motion {
                id,
                kind,
                external,
                states_sent: 0,
                started: false,
                tau: JVec::zeros(),
                q_c: q,
                dq_c: JVec::zeros(),
                have_q_c: false,
                since_command: 1,
            },
        );
        MoveStatus::MotionStarted
    }

    /// StopMove: ends the running motion (its Move is answered `Preempted`).
    pub fn stop_move(&mut self) -> StopMoveStatus {
        match self.mode {
            Mode::Moving(m) | Mode::Starting(_, m) => {
                self.end_motion(m.id, MoveStatus::Preempted);
                StopMoveStatus::Success
            }
            Mode::Reflex => StopMoveStatus::ReflexAborted,
            Mode::Idle => StopMoveStatus::Success,
        }
    }

    fn setter_allowed(&self) -> SetterStatus {
        match self.mode {
            Mode::Idle | Mode::Reflex => SetterStatus::Success,
            _ => SetterStatus::CommandNotPossibleRejected,
        }
    }

    /// SetCollisionBehavior: thresholds must be finite and non-negative,
    /// lower ≤ upper.
    pub fn set_collision_behavior(&mut self, r: &SetCollisionBehaviorRequest) -> SetterStatus {
        let ok_pair = |lo: &[f64], hi: &[f64]| {
            lo.iter()
                .zip(hi)
                .all(|(l, h)| l.is_finite() && h.is_finite() && *l >= 0.0 && l <= h)
        };
        if !(ok_pair(
            &r.lower_torque_thresholds_acceleration,
            &r.upper_torque_thresholds_acceleration,
        ) && ok_pair(
            &r.lower_torque_thresholds_nominal,
            &r.upper_torque_thresholds_nominal,
        ) && ok_pair(
            &r.lower_force_thresholds_acceleration,
            &r.upper_force_thresholds_acceleration,
        ) && ok_pair(
            &r.lower_force_thresholds_nominal,
            &r.upper_force_thresholds_nominal,
        )) {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.collision = *r;
        }
        s
    }

    /// SetJointImpedance: finite, non-negative stiffness.
    pub fn set_joint_impedance(&mut self, k: &[f64; 7]) -> SetterStatus {
        if !k.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.k_theta = *k;
        }
        s
    }

    /// SetCartesianImpedance: finite, non-negative stiffness (stored; the
    /// Cartesian generators are not simulated).
    pub fn set_cartesian_impedance(&mut self, k: &[f64; 6]) -> SetterStatus {
        if !k.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.k_x = *k;
        }
        s
    }

    /// SetGuidingMode: accepted (hand guiding is not simulated).
    pub fn set_guiding_mode(&mut self) -> SetterStatus {
        self.setter_allowed()
    }

    /// SetEEToK: a finite homogeneous transform.
    pub fn set_ee_to_k(&mut self, t: &[f64; 16]) -> SetterStatus {
        if !valid_transform(t) {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.ee_t_k = *t;
        }
        s
    }

    /// SetNEToEE: a finite homogeneous transform.
    pub fn set_ne_to_ee(&mut self, t: &[f64; 16]) -> SetterStatus {
        if !valid_transform(t) {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.ne_t_ee = *t;
        }
        s
    }

    /// SetLoad: finite, mass ≥ 0. Reported in the state; the plant does not
    /// carry the load, and the gravity compensation does not include it.
    pub fn set_load(&mut self, r: &SetLoadRequest) -> SetterStatus {
        let finite = r.m_load.is_finite()
            && r.f_x_cload.iter().all(|x| x.is_finite())
            && r.i_load.iter().all(|x| x.is_finite());
        if !finite || r.m_load < 0.0 {
            return SetterStatus::InvalidArgumentRejected;
        }
        let s = self.setter_allowed();
        if s == SetterStatus::Success {
            self.load = *r;
        }
        s
    }

    /// AutomaticErrorRecovery: clears the errors of a reflex and returns to idle.
    pub fn recover(&mut self) -> AutomaticErrorRecoveryStatus {
        match self.mode {
            Mode::Moving(_) | Mode::Starting(..) => {
                AutomaticErrorRecoveryStatus::CommandNotPossibleRejected
            }
            Mode::Idle | Mode::Reflex => {
                if self.failure.is_some() {
                    return AutomaticErrorRecoveryStatus::ManualErrorRecoveryRequiredRejected;
                }
                self.errors = ErrorFlags::NONE;
                self.mode = Mode::Idle;
                AutomaticErrorRecoveryStatus::Success
            }
        }
    }

    /// The client went away: any motion ends, the arm is held.
    pub fn disconnect(&mut self) {
        if let Mode::Moving(m) | Mode::Starting(_, m) = self.mode {
            self.end_motion(m.id, MoveStatus::Aborted);
        }
        self.move_response = None;
    }

    // ----- the cycle -----

    fn end_motion(&mut self, id: u32, status: MoveStatus) {
        self.move_response = Some((id, status));
        self.plant.hold_here();
        self.sensors = self.plant.sensors();
        self.mode = Mode::Idle;
    }

    fn reflex(&mut self, id: u32, flag: ErrorFlag) {
        self.errors.set(flag);
        self.reflex_reason.set(flag);
        self.counters.reflexes += 1;
        self.move_response = Some((id, MoveStatus::ReflexAborted));
        // The brakes hold the arm where it is, within the joint range (the
        // real arm stops at the limit).
        let lim = self.plant.limits();
        let q = self.plant.sensors().q;
        let q = JVec::from_fn(|i, _| q[i].clamp(lim[i].lower, lim[i].upper));
        self.plant.hold(&q);
        self.sensors = self.plant.sensors();
        self.mode = Mode::Reflex;
    }

    fn count_command(&mut self, received: bool) {
        if self.window_len == WINDOW && !self.window[self.window_pos] {
            self.window_misses -= 1;
        }
        self.window[self.window_pos] = received;
        if !received {
            self.window_misses += 1;
        }
        self.window_pos = (self.window_pos + 1) % WINDOW;
        self.window_len = (self.window_len + 1).min(WINDOW);
        self.counters.commands_expected += 1;
        self.counters.commands_received += u64::from(received);
    }

    fn success_rate(&self) -> f32 {
        if !self.moving() || self.window_len == 0 {
            return 0.0;
        }
        (self.window_len - self.window_misses) as f32 / self.window_len as f32
    }

    /// One robot cycle: `cmd` is the command that answers the last state
    /// (`None` if it did not arrive in time). Applies it, runs the checks
    /// and the plant for 1 ms (the arm is held when no motion runs), and
    /// advances the message id; then [`Self::fill_state`] gives the next
    /// state. No allocation, no I/O.
    pub fn cycle(&mut self, cmd: Option<&RobotCommand>) {
        self.counters.cycles += 1;
        self.message_id += 1;
        if let Mode::Starting(k, m) = self.mode {
            self.mode = if k == 0 {
                Mode::Moving(m)
            } else {
                Mode::Starting(k - 1, m)
            };
        }
        if let Mode::Moving(mut m) = self.mode {
            self.motion_cycle(&mut m, cmd);
            if let Mode::Moving(_) = self.mode {
                m.states_sent += 1;
                self.mode = Mode::Moving(m);
            }
        }
        self.sensors = self.plant.sensors();
        self.terms = self.plant.model_terms(&self.sensors.q, &self.sensors.dq);
        if !self.moving() {
            self.observer.reset(&self.terms, &self.sensors.dq);
            self.dq_prev = self.sensors.dq;
        }
        self.observer.update(&self.terms, &self.sensors);
        self.tau_ext = self.observer.r;
        self.f_ext = self.external_wrench();
        if let Mode::Moving(m) = self.mode {
            self.collision_check(m.id);
        }
        self.dq_prev = self.sensors.dq;
    }

    fn motion_cycle(&mut self, m: &mut Motion, cmd: Option<&RobotCommand>) {
        let counting = m.started || m.states_sent >= START_GRACE;
        if cmd.is_some() {
            m.started = true;
        }
        if counting || cmd.is_some() {
            self.count_command(cmd.is_some());
        }
        let mut finished = false;
        if let Some(c) = cmd {
            match m.kind {
                MotionKind::Torque => {
                    let tau = JVec::from_column_slice(&c.control.tau_j_d);
                    if !tau.iter().all(|x| x.is_finite()) {
                        return self.reflex(m.id, ErrorFlag::ControllerTorqueDiscontinuity);
                    }
                    m.tau = tau;
                    finished = c.control.torque_command_finished;
                }
                MotionKind::JointPosition | MotionKind::JointVelocity => {
                    let q_c = JVec::from_column_slice(&c.motion.q_c);
                    let dq_c = JVec::from_column_slice(&c.motion.dq_c);
                    let tau = JVec::from_column_slice(&c.control.tau_j_d);
                    let bad = if m.kind == MotionKind::JointPosition {
                        !q_c.iter().all(|x| x.is_finite())
                    } else {
                        !dq_c.iter().all(|x| x.is_finite())
                    };
                    if bad {
                        return self
                            .reflex(m.id, ErrorFlag::JointMotionGeneratorVelocityDiscontinuity);
                    }
                    if m.external && !tau.iter().all(|x| x.is_finite()) {
                        return self.reflex(m.id, ErrorFlag::ControllerTorqueDiscontinuity);
                    }
                    if m.kind == MotionKind::JointPosition {
                        m.dq_c = if m.have_q_c {
                            (q_c - m.q_c) / (f64::from(m.since_command) * CYCLE)
                        } else {
                            JVec::zeros()
                        };
                        m.q_c = q_c;
                    } else {
                        m.dq_c = dq_c;
                        m.q_c += dq_c * CYCLE;
                    }
                    m.have_q_c = true;
                    if m.external {
                        m.tau = tau;
                    }
                    finished = c.motion.motion_generation_finished
                        || (m.external && c.control.torque_command_finished);
                }
            }
        } else if m.kind == MotionKind::JointVelocity && m.have_q_c {
            m.q_c += m.dq_c * CYCLE;
        }
        m.since_command = if cmd.is_some() {
            1
        } else {
            m.since_command.saturating_add(1)
        };
        if self.window_misses > MAX_MISSES {
            return self.reflex(m.id, ErrorFlag::CommunicationConstraintsViolation);
        }
        let s = self.sensors;
        let g = self.terms.g;
        let tau_max = *self.plant.tau_max();
        let tau_j_d = if m.kind != MotionKind::Torque && !m.external {
            // The robot's joint impedance controller (gravity is added by the
            // plant adapter), saturated at the torque limits.
            let mdiag = self.terms.m.diagonal();
            JVec::from_fn(|i, _| {
                let k = self.k_theta[i];
                let d = 2.0 * JOINT_IMPEDANCE_ZETA * (k * mdiag[i]).sqrt();
                let t = k * (m.q_c[i] - s.q[i]) + d * (m.dq_c[i] - s.dq[i]);
                (t + g[i]).clamp(-tau_max[i], tau_max[i]) - g[i]
            })
        } else {
            m.tau
        };
        m.tau = tau_j_d;
        if (0..DOF).any(|i| (tau_j_d[i] + g[i]).abs() > tau_max[i]) {
            return self.reflex(m.id, ErrorFlag::TauJRangeViolation);
        }
        if let Err(e) = self.plant.cycle(&tau_j_d) {
            self.failure = Some(e);
            return self.reflex(m.id, ErrorFlag::InstabilityDetected);
        }
        let s = self.plant.sensors();
        let qd_max = *self.plant.qd_max();
        if (0..DOF).any(|i| s.dq[i].abs() > qd_max[i]) {
            return self.reflex(m.id, ErrorFlag::JointVelocityViolation);
        }
        let lim = self.plant.limits();
        if (0..DOF).any(|i| s.q[i] < lim[i].lower || s.q[i] > lim[i].upper) {
            return self.reflex(m.id, ErrorFlag::JointPositionLimitsViolation);
        }
        if finished {
            self.end_motion(m.id, MoveStatus::Success);
        }
    }

    /// The external wrench at the stiffness frame, base axes, from the
    /// joint torques: `F = (J_K J_Kᵀ)⁻¹ J_K τ̂_ext` (zero where `J_K` loses rank).
    fn external_wrench(&self) -> Vector6<f64> {
        let (p_k, _) = self.stiffness_frame();
        let j = &self.terms.j;
        let r = p_k - self.terms.o_m_ee.trans;
        let mut jk: SMatrix<f64, 6, DOF> = *j;
        for c in 0..DOF {
            let w = Vector3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
            let v = w.cross(&r);
            for a in 0..3 {
                jk[(a, c)] += v[a];
            }
        }
        let a = jk * jk.transpose();
        match a.cholesky() {
            Some(ch) => ch.solve(&(jk * self.tau_ext)),
            None => Vector6::zeros(),
        }
    }

    /// Origin and rotation of the stiffness frame K in the base frame.
    fn stiffness_frame(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let t = self.o_t_k();
        (
            Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]),
            t.fixed_view::<3, 3>(0, 0).into_owned(),
        )
    }

    fn o_t_ee(&self) -> Matrix4<f64> {
        let p = &self.terms.o_m_ee;
        let mut o_t_f = Matrix4::identity();
        o_t_f.fixed_view_mut::<3, 3>(0, 0).copy_from(&p.rot);
        o_t_f.fixed_view_mut::<3, 1>(0, 3).copy_from(&p.trans);
        // F_T_EE = F_T_NE · NE_T_EE with F_T_NE = I (no hand).
        o_t_f * Matrix4::from_column_slice(&self.ne_t_ee)
    }

    fn o_t_k(&self) -> Matrix4<f64> {
        self.o_t_ee() * Matrix4::from_column_slice(&self.ee_t_k)
    }

    fn collision_check(&mut self, id: u32) {
        let ddq = (self.sensors.dq - self.dq_prev) / CYCLE;
        let acc = ddq.iter().any(|a| a.abs() > ACCELERATING);
        let c = &self.collision;
        let (lo_t, hi_t, lo_f, hi_f) = if acc {
            (
                c.lower_torque_thresholds_acceleration,
                c.upper_torque_thresholds_acceleration,
                c.lower_force_thresholds_acceleration,
                c.upper_force_thresholds_acceleration,
            )
        } else {
            (
                c.lower_torque_thresholds_nominal,
                c.upper_torque_thresholds_nominal,
                c.lower_force_thresholds_nominal,
                c.upper_force_thresholds_nominal,
            )
        };
        for i in 0..DOF {
            let t = self.tau_ext[i].abs();
            self.joint_contact[i] = t > lo_t[i];
            self.joint_collision[i] = t > hi_t[i];
        }
        for i in 0..6 {
            let f = self.f_ext[i].abs();
            self.cartesian_contact[i] = f > lo_f[i];
            self.cartesian_collision[i] = f > hi_f[i];
        }
        if self.joint_collision.iter().any(|&b| b) {
            self.reflex(id, ErrorFlag::JointReflex);
        } else if self.cartesian_collision.iter().any(|&b| b) {
            self.reflex(id, ErrorFlag::CartesianReflex);
        }
    }

    /// Writes the state the robot sends now, as the real robot fills it.
    /// No allocation.
    pub fn fill_state(&self, st: &mut RobotState) {
        let s = &self.sensors;
        let f = |v: &JVec| -> [f32; 7] { std::array::from_fn(|i| v[i] as f32) };
        st.message_id = self.message_id;
        let o_t_ee = self.o_t_ee();
        let ee: [f32; 16] = std::array::from_fn(|i| o_t_ee[i] as f32);
        st.o_t_ee = ee;
        st.o_t_ee_d = ee;
        st.o_t_ee_c = ee;
        st.f_t_ne = IDENTITY;
        st.ne_t_ee = self.ne_t_ee.map(|x| x as f32);
        st.f_t_ee = st.ne_t_ee;
        st.ee_t_k = self.ee_t_k.map(|x| x as f32);
        st.m_ee = 0.0;
        st.i_ee = [0.0; 9];
        st.f_x_cee = [0.0; 3];
        st.m_load = self.load.m_load as f32;
        st.i_load = self.load.i_load.map(|x| x as f32);
        st.f_x_cload = self.load.f_x_cload.map(|x| x as f32);
        let elbow = [s.q[2] as f32, if s.q[3] < 0.0 { -1.0 } else { 1.0 }];
        st.elbow = elbow;
        st.elbow_d = elbow;
        st.elbow_c = elbow;
        st.delbow_c = [0.0; 2];
        st.ddelbow_c = [0.0; 2];
        st.tau_j = f(&s.tau_j);
        st.dtau_j = f(&s.dtau_j);
        st.q = f(&s.q);
        st.dq = f(&s.dq);
        st.theta = f(&s.theta);
        st.dtheta = f(&s.dtheta);
        match self.mode {
            Mode::Moving(m) => {
                st.tau_j_d = f(&m.tau);
                if m.kind == MotionKind::Torque {
                    st.q_d = st.q;
                    st.dq_d = st.dq;
                } else {
                    st.q_d = f(&m.q_c);
                    st.dq_d = f(&m.dq_c);
                }
                st.motion_generator_mode = match m.kind {
                    MotionKind::Torque => MotionGeneratorMode::None,
                    MotionKind::JointPosition => MotionGeneratorMode::JointPosition,
                    MotionKind::JointVelocity => MotionGeneratorMode::JointVelocity,
                };
                st.controller_mode = if m.external {
                    ControllerMode::ExternalController
                } else {
                    ControllerMode::JointImpedance
                };
                st.robot_mode = RobotMode::Move;
            }
            _ => {
                st.tau_j_d = [0.0; 7];
                st.q_d = st.q;
                st.dq_d = [0.0; 7];
                st.motion_generator_mode = MotionGeneratorMode::Idle;
                st.controller_mode = ControllerMode::Other;
                st.robot_mode = if matches!(self.mode, Mode::Reflex) {
                    RobotMode::Reflex
                } else {
                    RobotMode::Idle
                };
            }
        }
        st.ddq_d = [0.0; 7];
        let b = |x: bool| if x { 1.0f32 } else { 0.0 };
        st.joint_contact = self.joint_contact.map(b);
        st.joint_collision = self.joint_collision.map(b);
        st.cartesian_contact = self.cartesian_contact.map(b);
        st.cartesian_collision = self.cartesian_collision.map(b);
        st.tau_ext_hat_filtered = f(&self.tau_ext);
        st.o_f_ext_hat_k = std::array::from_fn(|i| self.f_ext[i] as f32);
        let (_, r_ok) = self.stiffness_frame();
        let fk = r_ok.transpose() * self.f_ext.fixed_rows::<3>(0);
        let mk = r_ok.transpose() * self.f_ext.fixed_rows::<3>(3);
        st.k_f_ext_hat_k = [fk[0], fk[1], fk[2], mk[0], mk[1], mk[2]].map(|x| x as f32);
        let twist = self.terms.j * s.dq;
        let tw: [f32; 6] = std::array::from_fn(|i| twist[i] as f32);
        st.o_dp_ee_d = tw;
        st.o_dp_ee_c = tw;
        st.o_ddp_ee_c = [0.0; 6];
        st.o_ddp_o = self.plant.gravity_vector().map(|x| x as f32);
        st.accelerometer_top = [[0.0; 3]; 6];
        st.accelerometer_bottom = [[0.0; 3]; 6];
        st.errors = self.errors;
        st.reflex_reason = self.reflex_reason;
        st.control_command_success_rate = self.success_rate();
    }
}

/// Finite entries and a last row `[0 0 0 1]` (column-major).
fn valid_transform(t: &[f64; 16]) -> bool {
    t.iter().all(|x| x.is_finite())
        && t[3] == 0.0
        && t[7] == 0.0
        && t[11] == 0.0
        && (t[15] - 1.0).abs() < 1e-9
}
