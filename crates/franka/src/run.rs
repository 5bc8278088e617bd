//! `impedance run franka`: a controller of the project on a Franka arm over
//! FCI, at the robot's 1 kHz.
//!
//! Set-up (may allocate, may fail with a typed error): read the controller
//! file and the scenario, connect, fetch the URDF from the robot
//! (GetRobotModel) unless one is given, build the model, set the collision
//! behaviour and the joint impedance, read the start state, build the
//! controller at it, start torque control.
//!
//! The loop ([`ControlLoop::step`], in a thread of its own under
//! `SCHED_FIFO` where permitted): wait for a state, fill the controller
//! input ([`FrankaRobot::read`]), the setpoint and the scenario's events
//! due, `Controller::update`, the command ([`FrankaRobot::write`]: gravity
//! subtracted, limits, never a non-finite torque), then statistics and a
//! log row into a lock-free ring ([`crate::ring`]) that a writer thread
//! empties into the CSV. Nothing in the loop allocates, locks or writes a
//! file.
//!
//! Watchdog: states are numbered by the robot; a gap is a missed state.
//! After [`FrankaSettings::hold_after`] consecutive missed states the
//! setpoint holds (the trajectory clock stops) until
//! [`FrankaSettings::resume_after`] good states in a row; more than
//! [`FrankaSettings::max_missed`] missed among the last 100, or no state
//! for [`FrankaSettings::stop_after_ms`], stops the run with a
//! communication error. A reflex of the robot (its state leaves the motion)
//! stops it with the robot's error flags.
//!
//! Stop: at the end of the duration or on an interrupt (Ctrl-C), the
//! setpoint becomes the measured pose with zero velocity; when the joints
//! are slower than [`FrankaSettings::stop_velocity`] (or after
//! [`FrankaSettings::stop_time`]) the last command goes out with
//! `torque_command_finished`, and the robot ends the motion.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use impedance_control::{BuildContext, Controller, ControllerFactory, Input, Output, RobotParams};
use impedance_fci::service::{MoveStatus, SetCollisionBehaviorRequest};
use impedance_fci::{ErrorFlag, RobotMode};
use impedance_rbd::{Data, Model, Placement};
use impedance_sim::runner::{
    channel_columns, write_csv_header, write_csv_row, write_summary, FinalState, RatesSummary,
};
use impedance_sim::{pose_error, RunStats, Scenario, Segment, Summary, Trajectory};
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::driver::{flag_names, CommandLimits, DriverError, FrankaRobot, JVec, DOF};
use crate::ring::{ring, Consumer, Producer};
use crate::rt;

/// Controller period of the FCI, s.
pub const PERIOD: f64 = 1e-3;

/// Length of the window of the success rate, states.
pub const WINDOW: usize = 100;

/// libfranka's default joint impedance of its examples, N·m/rad.
pub const DEFAULT_JOINT_IMPEDANCE: [f64; DOF] =
    [3000.0, 3000.0, 3000.0, 2500.0, 2500.0, 2000.0, 2000.0];

/// Failures of a run.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RunError {
    /// A bad controller file, scenario or setting (before anything moved).
    #[error("{file}: `{key}`: {message}")]
    Config {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// The robot's URDF does not give a usable model.
    #[error("{source_name}: {message}")]
    Model {
        /// Where the URDF came from.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// The connection or a service command failed.
    #[error(transparent)]
    Driver(#[from] DriverError),
    /// The states stopped coming, or too many were missed.
    #[error("communication with the robot lost: {message}")]
    Communication {
        /// What happened, with the success rate.
        message: String,
    },
    /// The robot left the motion (a reflex, or another client's stop).
    #[error("the robot ended the motion: mode {mode}, errors {errors}{status}")]
    Robot {
        /// The robot mode it showed.
        mode: String,
        /// The error flags of the last motion.
        errors: String,
        /// The Move answer, if one came.
        status: String,
    },
    /// The log could not be written.
    #[error("{path}: {message}")]
    Log {
        /// The file.
        path: String,
        /// What the system said.
        message: String,
    },
}

impl RunError {
    /// Whether the error is bad input (the files or settings), rather than
    /// a failure at run time.
    pub fn is_input(&self) -> bool {
        matches!(self, RunError::Config { .. } | RunError::Model { .. })
    }
}

fn default_ee() -> String {
    "link8".into()
}
fn default_k_theta() -> [f64; DOF] {
    DEFAULT_JOINT_IMPEDANCE
}
fn default_torque_rate() -> f64 {
    crate::driver::MAX_TORQUE_RATE
}
fn default_hold_after() -> u32 {
    5
}
fn default_resume_after() -> u32 {
    20
}
fn default_stop_after() -> f64 {
    100.0
}
fn default_max_missed() -> usize {
    20
}
fn default_stop_time() -> f64 {
    1.0
}
fn default_stop_velocity() -> f64 {
    0.02
}
fn yes() -> bool {
    true
}

/// SetCollisionBehavior thresholds: contact (lower) and collision (upper),
/// the same during acceleration and nominally.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollisionSettings {
    /// Joint contact thresholds, N·m.
    #[serde(default = "twenty7")]
    pub lower_torque: [f64; DOF],
    /// Joint collision thresholds, N·m.
    #[serde(default = "forty7")]
    pub upper_torque: [f64; DOF],
    /// Cartesian contact thresholds, N and N·m.
    #[serde(default = "twenty6")]
    pub lower_force: [f64; 6],
    /// Cartesian collision thresholds, N and N·m.
    #[serde(default = "forty6")]
    pub upper_force: [f64; 6],
}

fn twenty7() -> [f64; DOF] {
    [20.0; DOF]
}
fn forty7() -> [f64; DOF] {
    [40.0; DOF]
}
fn twenty6() -> [f64; 6] {
    [20.0; 6]
}
fn forty6() -> [f64; 6] {
    [40.0; 6]
}

impl Default for CollisionSettings {
    fn default() -> Self {
        Self {
            lower_torque: twenty7(),
            upper_torque: forty7(),
            lower_force: twenty6(),
            upper_force: forty6(),
        }
    }
}

impl CollisionSettings {
    /// The request.
    pub fn request(&self) -> SetCollisionBehaviorRequest {
        SetCollisionBehaviorRequest {
            lower_torque_thresholds_acceleration: self.lower_torque,
            upper_torque_thresholds_acceleration: self.upper_torque,
            lower_torque_thresholds_nominal: self.lower_torque,
            upper_torque_thresholds_nominal: self.upper_torque,
            lower_force_thresholds_acceleration: self.lower_force,
            upper_force_thresholds_acceleration: self.upper_force,
            lower_force_thresholds_nominal: self.lower_force,
            upper_force_thresholds_nominal: self.upper_force,
        }
    }
}

/// The `[franka]` table of the controller file: the robot side.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrankaSettings {
    /// End-effector frame of the model: a link of the robot's URDF (the
    /// flange `link8` by default).
    #[serde(default = "default_ee")]
    pub ee_frame: String,
    /// A robot file (relative to the controller file) whose `B` and `K_T`
    /// enter `M̄` (4); without one `B = 0` (`M̄ = M`), unless the
    /// controller's `[reduced_inertia]` gives them.
    #[serde(default)]
    pub robot: Option<String>,
    /// Stiffness of the robot's joint impedance controller, N·m/rad
    /// (SetJointImpedance; used by the robot only outside torque control).
    #[serde(default = "default_k_theta")]
    pub joint_impedance: [f64; DOF],
    /// SetCollisionBehavior.
    #[serde(default)]
    pub collision: CollisionSettings,
    /// `|τ_d| ≤` per joint, N·m (default: the FR3's ratings).
    #[serde(default)]
    pub torque_limit: Option<[f64; DOF]>,
    /// `|Δτ_J,d / Δt| ≤`, N·m/s (`inf`: off).
    #[serde(default = "default_torque_rate")]
    pub torque_rate_limit: f64,
    /// Pass the robot's wrench estimate `O_F_ext_hat_K` to the controller
    /// as the measured wrench.
    #[serde(default)]
    pub wrench_estimate: bool,
    /// Consecutive missed states after which the setpoint holds.
    #[serde(default = "default_hold_after")]
    pub hold_after: u32,
    /// Good states in a row after which a held setpoint moves on.
    #[serde(default = "default_resume_after")]
    pub resume_after: u32,
    /// No state for this long stops the run, ms.
    #[serde(default = "default_stop_after")]
    pub stop_after_ms: f64,
    /// Missed states among the last 100 beyond which the run stops.
    #[serde(default = "default_max_missed")]
    pub max_missed: usize,
    /// Longest smooth stop, s.
    #[serde(default = "default_stop_time")]
    pub stop_time: f64,
    /// Joint speed below which the stop finishes the motion, rad/s.
    #[serde(default = "default_stop_velocity")]
    pub stop_velocity: f64,
    /// Run the loop thread under `SCHED_FIFO` where permitted.
    #[serde(default = "yes")]
    pub realtime: bool,
}

impl Default for FrankaSettings {
    fn default() -> Self {
        Self {
            ee_frame: default_ee(),
            robot: None,
            joint_impedance: DEFAULT_JOINT_IMPEDANCE,
            collision: CollisionSettings::default(),
            torque_limit: None,
            torque_rate_limit: default_torque_rate(),
            wrench_estimate: false,
            hold_after: default_hold_after(),
            resume_after: default_resume_after(),
            stop_after_ms: default_stop_after(),
            max_missed: default_max_missed(),
            stop_time: default_stop_time(),
            stop_velocity: default_stop_velocity(),
            realtime: true,
        }
    }
}

/// The controller file: `[controller]` (as in a scenario) and `[franka]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    description: Option<String>,
    controller: toml::Table,
    #[serde(default)]
    franka: FrankaSettings,
}

/// A parsed controller file.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// The file.
    pub file: PathBuf,
    /// The controller table (with its `type`).
    pub controller: toml::Table,
    /// The robot side.
    pub franka: FrankaSettings,
}

impl RunConfig {
    /// Reads and checks a controller file.
    ///
    /// # Errors
    /// [`RunError::Config`] naming the file and the key.
    pub fn load(path: &Path) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path).map_err(|e| RunError::Config {
            file: path.display().to_string(),
            key: "-".into(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses controller-file text as if read from `path`.
    ///
    /// # Errors
    /// [`RunError::Config`] naming the file and the key.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RunError> {
        let file = path.display().to_string();
        let c: ConfigFile = toml::from_str(text).map_err(|e| RunError::Config {
            file: file.clone(),
            key: "toml".into(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let _ = c.description;
        let err = |key: &str, message: String| RunError::Config {
            file: file.clone(),
            key: key.into(),
            message,
        };
        if !c.controller.contains_key("type") {
            return Err(err(
                "controller.type",
                "missing: name the controller type".into(),
            ));
        }
        let f = &c.franka;
        let nonneg = |key: &str, v: &[f64]| -> Result<(), RunError> {
            match v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                Some(i) => Err(err(
                    &format!("{key}[{i}]"),
                    format!("must be finite and non-negative, found {}", v[i]),
                )),
                None => Ok(()),
            }
        };
        nonneg("franka.joint_impedance", &f.joint_impedance)?;
        nonneg("franka.collision.lower_torque", &f.collision.lower_torque)?;
        nonneg("franka.collision.upper_torque", &f.collision.upper_torque)?;
        nonneg("franka.collision.lower_force", &f.collision.lower_force)?;
        nonneg("franka.collision.upper_force", &f.collision.upper_force)?;
        for (k, (lo, hi)) in [
            (
                "franka.collision.upper_torque",
                (&f.collision.lower_torque[..], &f.collision.upper_torque[..]),
            ),
            (
                "franka.collision.upper_force",
                (&f.collision.lower_force[..], &f.collision.upper_force[..]),
            ),
        ] {
            if let Some(i) = lo.iter().zip(hi).position(|(l, h)| h < l) {
                return Err(err(
                    &format!("{k}[{i}]"),
                    format!("{} is below the contact threshold {}", hi[i], lo[i]),
                ));
            }
        }
        if let Some(t) = &f.torque_limit {
            nonneg("franka.torque_limit", t)?;
        }
        if f.torque_rate_limit.is_nan() || f.torque_rate_limit <= 0.0 {
            return Err(err(
                "franka.torque_rate_limit",
                format!("must be positive (inf: off), found {}", f.torque_rate_limit),
            ));
        }
        for (k, v) in [
            ("franka.stop_after_ms", f.stop_after_ms),
            ("franka.stop_time", f.stop_time),
            ("franka.stop_velocity", f.stop_velocity),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(k, format!("must be a positive number, found {v}")));
            }
        }
        if f.max_missed >= WINDOW {
            return Err(err(
                "franka.max_missed",
                format!(
                    "must be below the window of {WINDOW} states, found {}",
                    f.max_missed
                ),
            ));
        }
        if f.hold_after == 0 || f.resume_after == 0 {
            return Err(err(
                "franka.hold_after",
                "hold_after and resume_after must be at least 1".into(),
            ));
        }
        Ok(Self {
            file: path.to_path_buf(),
            controller: c.controller,
            franka: c.franka,
        })
    }

    /// The robot file of `[franka] robot`, resolved against the controller file.
    pub fn robot_file(&self) -> Option<PathBuf> {
        let dir = self.file.parent().unwrap_or(Path::new("."));
        self.franka.robot.as_ref().map(|r| dir.join(r))
    }
}

/// What to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The robot's address.
    pub host: IpAddr,
    /// Its service port (1337).
    pub port: u16,
    /// The controller file.
    pub config: RunConfig,
    /// Trajectory, events, duration and log channels.
    pub scenario: Option<Scenario>,
    /// Run length, s (default: the scenario's; without a scenario, until interrupted).
    pub duration: Option<f64>,
    /// Where `<name>.csv` and `summary.json` go (none: no log).
    pub log_dir: Option<PathBuf>,
    /// A URDF to use instead of the robot's.
    pub urdf: Option<PathBuf>,
    /// Timeout of the service commands.
    pub timeout: Duration,
}

/// Counters of the robot side, in `summary.json` under `franka`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FrankaReport {
    /// The robot's address.
    pub host: String,
    /// Where the model came from (`robot` or a file).
    pub urdf_source: String,
    /// The version the robot reported in Connect.
    pub robot_version: u16,
    /// Bytes of the Connect response body (3 in the protocol).
    pub connect_response_bytes: usize,
    /// States received during the motion.
    pub states: u64,
    /// States missed (message ids skipped).
    pub missed_states: u64,
    /// `states / (states + missed)` over the run.
    pub success_rate: f64,
    /// The lowest success rate over a window of the last 100 states.
    pub min_window_success_rate: f64,
    /// The robot's last `control_command_success_rate`.
    pub robot_success_rate: f64,
    /// Cycles during which the setpoint was held by the watchdog.
    pub held_cycles: u64,
    /// Commands sent.
    pub commands: u64,
    /// Commands whose torque was not finite, replaced by the previous one.
    pub nonfinite_commands: u64,
    /// Non-finite torques sent (0).
    pub nonfinite_sent: u64,
    /// Commands with a joint at the torque limit.
    pub torque_limited: u64,
    /// Commands with a joint at the rate limit.
    pub rate_limited: u64,
    /// Bad datagrams ignored.
    pub bad_datagrams: u64,
    /// Controller events refused.
    pub event_errors: u64,
    /// Log rows dropped because the writer fell behind.
    pub log_rows_dropped: u64,
    /// Median time from a state's arrival to its command's departure, ns.
    pub cycle_ns_p50: u64,
    /// Longest such time, ns.
    pub cycle_ns_max: u64,
    /// Whether the loop ran under `SCHED_FIFO`.
    pub realtime_priority: bool,
    /// Why the run ended: `duration`, `interrupt`, or the error.
    pub stop_reason: String,
    /// The answer of the robot to the Move (`Success`, `ReflexAborted`, …).
    pub motion_result: String,
}

/// `summary.json` of a run on the robot: the keys of `simulate`'s summary
/// and the robot side under `franka`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RunSummary {
    /// As in `simulate`.
    #[serde(flatten)]
    pub summary: Summary,
    /// The robot side.
    pub franka: FrankaReport,
}

/// The end of a run: the summary (if the run got as far as the robot) and
/// the error, if it failed.
#[derive(Debug)]
pub struct RunOutcome {
    /// The summary (also written to the log directory).
    pub summary: Option<RunSummary>,
    /// The failure.
    pub error: Option<RunError>,
}

/// Log channel groups (the scenario's `[log] channels`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Group {
    Q,
    Qd,
    Theta,
    ThetaDot,
    Tau,
    TauD,
    TauCmd,
    X,
    Xd,
    Ex,
    Fext,
    Diagnostics,
}

fn columns(channels: &[String], diagnostics: &[String]) -> (Vec<String>, Vec<Group>) {
    let mut cols = vec!["t[s]".to_string()];
    let mut groups = Vec::new();
    for c in channels {
        let (g, named) = match c.as_str() {
            "q" => (Group::Q, "q"),
            "qd" => (Group::Qd, "qd"),
            "theta" => (Group::Theta, "theta"),
            "theta_dot" => (Group::ThetaDot, "theta_dot"),
            "tau" => (Group::Tau, "tau"),
            "tau_d" => (Group::TauD, "tau_d"),
            // The robot's motor torques are not reported; the command
            // sent (without gravity) takes their place.
            "tau_m" => (Group::TauCmd, ""),
            "x" => (Group::X, "x"),
            "x_d" => (Group::Xd, "x_d"),
            "e_x" => (Group::Ex, "e_x"),
            // The robot's estimate O_F_ext_hat_K for both.
            "f_ext" | "f_meas" => (Group::Fext, "f_ext"),
            _ => (Group::Diagnostics, ""),
        };
        match g {
            Group::TauCmd => cols.extend((1..=DOF).map(|i| format!("tau_cmd{i}[N*m]"))),
            Group::Diagnostics => cols.extend(diagnostics.iter().cloned()),
            _ => {
                channel_columns(named, DOF, &mut cols);
            }
        }
        if !groups.contains(&g) {
            groups.push(g);
        } else {
            // A second f_ext/f_meas adds nothing.
            let n = match g {
                Group::Fext => 6,
                _ => 0,
            };
            cols.truncate(cols.len() - n);
        }
    }
    cols.push("missed_states[-]".into());
    cols.push("robot_success_rate[-]".into());
    (cols, groups)
}

/// The watchdog of the states.
#[derive(Clone, Debug)]
struct Watchdog {
    window: [bool; WINDOW],
    pos: usize,
    len: usize,
    misses: usize,
    holding: bool,
    good_streak: u32,
    states: u64,
    missed: u64,
    min_rate: f64,
    /// The robot's `control_command_success_rate` in the last state of the motion.
    robot_rate: f64,
}

impl Watchdog {
    fn new() -> Self {
        Self {
            window: [true; WINDOW],
            pos: 0,
            len: 0,
            misses: 0,
            holding: false,
            good_streak: 0,
            states: 0,
            missed: 0,
            min_rate: 1.0,
            robot_rate: 0.0,
        }
    }

    fn push(&mut self, ok: bool) {
        if self.len == WINDOW && !self.window[self.pos] {
            self.misses -= 1;
        }
        self.window[self.pos] = ok;
        self.misses += usize::from(!ok);
        self.pos = (self.pos + 1) % WINDOW;
        self.len = (self.len + 1).min(WINDOW);
    }

    fn rate(&self) -> f64 {
        if self.len == 0 {
            1.0
        } else {
            (self.len - self.misses) as f64 / self.len as f64
        }
    }

    /// A state after `missed` missed ones.
    fn record(&mut self, missed: u64, s: &FrankaSettings) {
        for _ in 0..missed.min(WINDOW as u64) {
            self.push(false);
        }
        self.push(true);
        self.states += 1;
        self.missed += missed;
        if missed >= u64::from(s.hold_after) {
            self.holding = true;
            self.good_streak = 0;
        } else if missed == 0 {
            self.good_streak = self.good_streak.saturating_add(1);
            if self.holding && self.good_streak >= s.resume_after {
                self.holding = false;
            }
        } else {
            self.good_streak = 0;
        }
        if self.len == WINDOW {
            self.min_rate = self.min_rate.min(self.rate());
        }
    }
}

/// Why the loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The duration ran out.
    Duration,
    /// Ctrl-C (or SIGTERM), or the caller's stop flag.
    Interrupt,
}

/// One step of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// The motion was finished (the last command sent).
    Finished(StopReason),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Running,
    Stopping {
        since: f64,
        reason: StopReason,
        pose: Placement,
    },
}

/// Statistics of the loop.
#[derive(Clone, Debug, Default)]
struct Stats {
    run: RunStats,
    cycle_ns: Vec<u32>,
    cycle_ns_max: u64,
    held_cycles: u64,
    last_x: Vector3<f64>,
}

/// The 1 kHz loop: robot, controller, setpoint, watchdog and log producer,
/// all allocated before the first step.
pub struct ControlLoop<C: Controller<DOF>> {
    /// The robot.
    pub robot: FrankaRobot,
    /// The controller.
    pub controller: C,
    input: Input<DOF>,
    output: Output<DOF>,
    trajectory: Trajectory,
    events: Vec<(f64, bool, C::Command)>,
    next_event: usize,
    events_applied: usize,
    event_errors: u64,
    settings: FrankaSettings,
    model: Model<DOF>,
    data: Data<DOF>,
    watchdog: Watchdog,
    log: Option<Producer>,
    groups: Vec<Group>,
    n_diag: usize,
    row: Vec<f64>,
    decimation: u64,
    cycles: u64,
    duration: Option<f64>,
    traj_ms: u64,
    phase: Phase,
    last_state: Instant,
    stats: Stats,
    stop: Arc<AtomicBool>,
    qd_max: JVec,
    torque_limit: JVec,
}

impl<C: Controller<DOF>> ControlLoop<C> {
    /// Time along the setpoint trajectory, s.
    pub fn trajectory_time(&self) -> f64 {
        self.traj_ms as f64 * 1e-3
    }

    /// Cycles run.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// The times from a state's arrival to its command's departure, ns, of
    /// the cycles so far (up to the capacity given at set-up).
    pub fn cycle_times(&self) -> &[u32] {
        &self.stats.cycle_ns
    }

    /// What the controller wrote last.
    pub fn output(&self) -> &Output<DOF> {
        &self.output
    }

    fn motion_ended(&mut self) -> RunError {
        let st = *self.robot.state();
        let mode = format!("{:?}", st.robot_mode);
        let errors = flag_names(&st.reflex_reason);
        let status = self
            .robot
            .motion_result(Duration::from_millis(200))
            .map(|s| format!(" (Move answered {s:?})"))
            .unwrap_or_default();
        if st
            .reflex_reason
            .has(ErrorFlag::CommunicationConstraintsViolation)
        {
            return RunError::Communication {
                message: format!(
                    "the robot stopped the motion with communication_constraints_violation \
                     (its success rate {:.3} in the last state of the motion; states seen by this \
                     client over the last 100: {:.3}){status}",
                    self.watchdog.robot_rate,
                    self.watchdog.rate()
                ),
            };
        }
        RunError::Robot {
            mode,
            errors,
            status,
        }
    }

    /// One cycle: waits up to 2 ms for a state; if one came, runs the
    /// controller and sends the command. No allocation, lock or file I/O.
    ///
    /// # Errors
    /// Communication lost, the robot left the motion, a socket failure.
    pub fn step(&mut self) -> Result<Flow, RunError> {
        if !self.robot.receive_state(Duration::from_millis(2))? {
            let silent = self.last_state.elapsed().as_secs_f64() * 1e3;
            if silent > self.settings.stop_after_ms {
                return Err(RunError::Communication {
                    message: format!(
                        "no state from the robot for {silent:.0} ms (limit {} ms); {} states received, {} missed",
                        self.settings.stop_after_ms, self.watchdog.states, self.watchdog.missed
                    ),
                });
            }
            return Ok(Flow::Continue);
        }
        let arrived = Instant::now();
        self.last_state = arrived;
        if self.robot.state().robot_mode != RobotMode::Move {
            return Err(self.motion_ended());
        }
        let missed = self
            .robot
            .read(&mut self.input, self.settings.wrench_estimate);
        self.watchdog.record(missed, &self.settings);
        self.watchdog.robot_rate = f64::from(self.robot.state().control_command_success_rate);
        if self.watchdog.misses > self.settings.max_missed {
            return Err(RunError::Communication {
                message: format!(
                    "{} of the last {} states missed (limit {}): success rate {:.3}",
                    self.watchdog.misses,
                    self.watchdog.len,
                    self.settings.max_missed,
                    self.watchdog.rate()
                ),
            });
        }
        let first = self.cycles == 0;
        if !first && !self.watchdog.holding {
            self.traj_ms += missed + 1;
        }
        if self.watchdog.holding {
            self.stats.held_cycles += 1;
        }
        let t = self.trajectory_time();
        let finishing = match self.phase {
            Phase::Running => {
                while self.next_event < self.events.len()
                    && self.events[self.next_event].0 <= t + 0.5 * PERIOD
                {
                    let (_, first_of_entry, command) = &self.events[self.next_event];
                    if self.controller.apply(command).is_err() {
                        self.event_errors += 1;
                    }
                    self.events_applied += usize::from(*first_of_entry);
                    self.next_event += 1;
                }
                let sp = self.trajectory.eval(t);
                self.input.x_d = sp.pose;
                if self.watchdog.holding {
                    self.input.v_d = Vector6::zeros();
                    self.input.a_d = Vector6::zeros();
                } else {
                    self.input.v_d = sp.twist;
                    self.input.a_d = sp.accel;
                }
                false
            }
            Phase::Stopping { since, pose, .. } => {
                self.input.x_d = pose;
                self.input.v_d = Vector6::zeros();
                self.input.a_d = Vector6::zeros();
                let slow = self
                    .input
                    .qd
                    .iter()
                    .all(|v| v.abs() < self.settings.stop_velocity);
                slow || self.input.t - since >= self.settings.stop_time
            }
        };
        self.controller.update(&self.input, &mut self.output);
        self.robot.write(&self.output, finishing)?;
        let ns = arrived.elapsed().as_nanos().min(u128::from(u32::MAX)) as u32;
        if self.stats.cycle_ns.len() < self.stats.cycle_ns.capacity() {
            self.stats.cycle_ns.push(ns);
        }
        self.stats.cycle_ns_max = self.stats.cycle_ns_max.max(u64::from(ns));
        self.record(missed);
        self.cycles += 1;
        if finishing {
            if let Phase::Stopping { reason, .. } = self.phase {
                return Ok(Flow::Finished(reason));
            }
        }
        if self.phase == Phase::Running {
            let over = self.duration.is_some_and(|d| t >= d - 0.25 * PERIOD);
            let interrupted = self.stop.load(Ordering::Relaxed) || rt::interrupted();
            if over || interrupted {
                impedance_rbd::forward_kinematics(&self.model, &mut self.data, &self.input.q);
                self.phase = Phase::Stopping {
                    since: self.input.t,
                    reason: if over {
                        StopReason::Duration
                    } else {
                        StopReason::Interrupt
                    },
                    pose: self.data.o_m_ee,
                };
            }
        }
        Ok(Flow::Continue)
    }

    /// Statistics and the log row of this cycle.
    fn record(&mut self, missed: u64) {
        impedance_rbd::forward_kinematics(&self.model, &mut self.data, &self.input.q);
        let x = self.data.o_m_ee;
        self.stats.last_x = x.trans;
        let e = pose_error(&x, &self.input.x_d);
        let st = &mut self.stats.run;
        let ep = e.fixed_rows::<3>(0).norm();
        let er = e.fixed_rows::<3>(3).norm();
        st.max_pos_error_m = st.max_pos_error_m.max(ep);
        st.max_rot_error_rad = st.max_rot_error_rad.max(er);
        st.final_pos_error_m = ep;
        st.final_rot_error_rad = er;
        let s = self.robot.state();
        let f = Vector3::new(
            f64::from(s.o_f_ext_hat_k[0]),
            f64::from(s.o_f_ext_hat_k[1]),
            f64::from(s.o_f_ext_hat_k[2]),
        );
        st.max_force_n = st.max_force_n.max(f.norm());
        for i in 0..DOF.min(st.max_velocity_ratio.len()) {
            let v = self.input.qd[i].abs() / self.qd_max[i];
            if v > st.max_velocity_ratio[i] {
                st.max_velocity_ratio[i] = v;
            }
            let r = self.input.tau[i].abs() / self.torque_limit[i];
            if r > st.max_torque_ratio[i] {
                st.max_torque_ratio[i] = r;
            }
        }
        let Some(log) = &self.log else {
            return;
        };
        if !self.cycles.is_multiple_of(self.decimation) {
            return;
        }
        let row = &mut self.row;
        let mut k = 0;
        fn put(row: &mut [f64], k: &mut usize, v: &[f64]) {
            let n = v.len().min(row.len().saturating_sub(*k));
            row[*k..*k + n].copy_from_slice(&v[..n]);
            *k += n;
        }
        fn put32(row: &mut [f64], k: &mut usize, v: &[f32]) {
            for x in v {
                if *k < row.len() {
                    row[*k] = f64::from(*x);
                    *k += 1;
                }
            }
        }
        put(row, &mut k, &[self.input.t]);
        for g in &self.groups {
            match g {
                Group::Q => put(row, &mut k, self.input.q.as_slice()),
                Group::Qd => put(row, &mut k, self.input.qd.as_slice()),
                Group::Theta => put32(row, &mut k, &s.theta),
                Group::ThetaDot => put32(row, &mut k, &s.dtheta),
                Group::Tau => put(row, &mut k, self.input.tau.as_slice()),
                Group::TauD => put(row, &mut k, self.output.tau_d.as_slice()),
                Group::TauCmd => put(row, &mut k, &self.robot.last_command().control.tau_j_d),
                Group::X => put(row, &mut k, x.trans.as_slice()),
                Group::Xd => put(row, &mut k, self.input.x_d.trans.as_slice()),
                Group::Ex => put(row, &mut k, e.as_slice()),
                Group::Fext => put32(row, &mut k, &s.o_f_ext_hat_k),
                Group::Diagnostics => {
                    let n = self.n_diag.min(row.len().saturating_sub(k));
                    self.controller.diagnostics(&mut row[k..k + n]);
                    k += n;
                }
            }
        }
        put(
            row,
            &mut k,
            &[missed as f64, f64::from(s.control_command_success_rate)],
        );
        log.push(row);
    }
}

/// The model of the arm from URDF text.
///
/// # Errors
/// [`RunError::Model`] naming the source.
pub fn model_from_urdf(text: &str, source: &str, ee_frame: &str) -> Result<Model<DOF>, RunError> {
    let chain =
        impedance_urdf::chain_from_str(text, source, &impedance_urdf::LoadOptions::new(ee_frame))
            .map_err(|e| RunError::Model {
            source_name: source.into(),
            message: e.to_string(),
        })?;
    if chain.dof() != DOF {
        return Err(RunError::Model {
            source_name: source.into(),
            message: format!(
                "the chain to `{ee_frame}` has {} joints; the FCI drives {DOF}",
                chain.dof()
            ),
        });
    }
    chain.into_model::<DOF>().map_err(|e| RunError::Model {
        source_name: source.into(),
        message: e.to_string(),
    })
}

/// Drive parameters for a robot without a robot file: `B = 0` (the links
/// alone, `M̄ = M`), no elasticity model (`K`, `D`, friction unused by the
/// controllers), the torque limits.
fn bare_params(torque: &JVec, qd_max: &JVec) -> RobotParams<DOF> {
    RobotParams {
        b: JVec::zeros(),
        k: JVec::repeat(1e9),
        d: JVec::zeros(),
        coulomb: JVec::zeros(),
        viscous: JVec::zeros(),
        friction_eps: 0.01,
        k_t: JVec::zeros(),
        k_s: JVec::zeros(),
        tau_max: *torque,
        qd_max: *qd_max,
        compensation: impedance_control::friction::FrictionCompensationParams::none(),
    }
}

fn segments(sc: &Scenario) -> Vec<Segment> {
    sc.spec
        .trajectory
        .iter()
        .map(|s| Segment {
            kind: s.kind,
            duration: s.duration,
            offset: Vector3::from(s.offset.unwrap_or([0.0; 3])),
            rotation: Vector3::from(s.rotation.unwrap_or([0.0; 3])),
        })
        .collect()
}

/// A loop ready to start: everything set up, torque control not yet started.
pub struct Prepared<C: Controller<DOF>> {
    /// The loop.
    pub control: ControlLoop<C>,
    /// The log reader (if logging).
    pub log: Option<(Consumer, Vec<String>, PathBuf)>,
    /// The summary so far (filled at the end).
    pub summary: RunSummary,
}

/// Set-up: connect, model, settings, controller at the start state, log.
///
/// # Errors
/// Input errors ([`RunError::is_input`]) and connection failures.
pub fn prepare<F: ControllerFactory<DOF>>(
    opts: &RunOptions,
    stop: Arc<AtomicBool>,
) -> Result<Prepared<F::Controller>, RunError> {
    let cfg = &opts.config;
    let fs = cfg.franka.clone();
    let file = cfg.file.display().to_string();
    let config_err = |key: &str, message: String| RunError::Config {
        file: file.clone(),
        key: key.into(),
        message,
    };
    let duration = opts
        .duration
        .or(opts.scenario.as_ref().map(|s| s.spec.duration));
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(config_err(
                "--duration",
                format!("must be positive, found {d}"),
            ));
        }
    }
    // The model from a given URDF can be checked before connecting.
    let given = match &opts.urdf {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| RunError::Model {
                source_name: p.display().to_string(),
                message: e.to_string(),
            })?;
            Some((
                model_from_urdf(&text, &p.display().to_string(), &fs.ee_frame)?,
                p.display().to_string(),
            ))
        }
        None => None,
    };
    let robot_params = match cfg.robot_file() {
        Some(p) => Some(
            impedance_control::robot::load_robot::<DOF>(&p)
                .map_err(|e| config_err("franka.robot", e.to_string()))?
                .params,
        ),
        None => None,
    };
    let mut robot = FrankaRobot::connect(opts.host, opts.port, opts.timeout)?;
    let (model, urdf_source) = match given {
        Some(m) => m,
        None => {
            let text = robot.robot_model()?;
            let src = format!("the URDF served by {}", robot.peer());
            (
                model_from_urdf(&text, &src, &fs.ee_frame)?,
                "robot".to_string(),
            )
        }
    };
    let torque_limit = JVec::from(
        fs.torque_limit
            .unwrap_or([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]),
    );
    let qd_max = JVec::from_fn(|i, _| {
        let v = model.limits()[i].velocity;
        if v.is_finite() && v > 0.0 {
            v
        } else {
            f64::INFINITY
        }
    });
    robot.set_limits(CommandLimits {
        torque: torque_limit,
        torque_rate: JVec::repeat(fs.torque_rate_limit),
    });
    robot.set_model(model.clone());
    robot.set_collision_behavior(&fs.collision.request())?;
    robot.set_joint_impedance(&fs.joint_impedance)?;
    let start = *robot.read_once()?;
    let q0 = JVec::from_fn(|i, _| f64::from(start.q[i]));
    let dq0 = JVec::from_fn(|i, _| f64::from(start.dq[i]));
    if !q0.iter().all(|x| x.is_finite()) {
        return Err(RunError::Communication {
            message: "the robot's start state is not finite".into(),
        });
    }
    // The null-space rest posture defaults to where the arm starts.
    let mut table = cfg.controller.clone();
    if table.get("type").and_then(|t| t.as_str()) == Some("impedance") {
        let ns = table
            .entry("nullspace")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = ns.as_table_mut() {
            if !t.contains_key("q_n") {
                t.insert(
                    "q_n".into(),
                    toml::Value::Array(q0.iter().map(|x| toml::Value::Float(*x)).collect()),
                );
            }
        }
    }
    let params = robot_params.unwrap_or_else(|| bare_params(&torque_limit, &qd_max));
    let mut controller = F::build(
        &BuildContext {
            model: &model,
            robot: &params,
            torque_loop: true,
            period: PERIOD,
        },
        &toml::Value::Table(table.clone()),
    )
    .map_err(|e| config_err("controller", e.to_string()))?;
    controller.reset(&q0, &dq0);
    let mut data = model.make_data();
    impedance_rbd::forward_kinematics(&model, &mut data, &q0);
    let x0 = data.o_m_ee;
    let trajectory = Trajectory::new(
        &x0,
        &opts.scenario.as_ref().map(segments).unwrap_or_default(),
    );
    let mut events = Vec::new();
    if let Some(sc) = &opts.scenario {
        let sfile = sc.file.display().to_string();
        for (i, e) in sc.spec.events.iter().enumerate() {
            let mut t = e.clone();
            let time = t
                .remove("t")
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|k| k as f64)))
                .unwrap_or(0.0);
            let commands =
                F::parse_event(&toml::Value::Table(t)).map_err(|e| RunError::Config {
                    file: sfile.clone(),
                    key: format!("events[{i}]"),
                    message: e.to_string(),
                })?;
            events.extend(
                commands
                    .into_iter()
                    .enumerate()
                    .map(|(k, c)| (time, k == 0, c)),
            );
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let diag_names = controller.diagnostic_names();
    let (channels, decimation) = match &opts.scenario {
        Some(sc) => (sc.spec.log.channels.clone(), sc.spec.log.decimation.max(1)),
        None => (impedance_sim::scenario::LogSpec::default().channels, 1),
    };
    let (cols, groups) = columns(&channels, &diag_names);
    let name = opts
        .scenario
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_else(|| "franka".into());
    let (producer, log) = match &opts.log_dir {
        Some(dir) => {
            let (p, c) = ring(cols.len(), 16384);
            (
                Some(p),
                Some((c, cols.clone(), dir.join(format!("{name}.csv")))),
            )
        }
        None => (None, None),
    };
    let cycles_hint = duration
        .map_or(600_000, |d| ((d + 5.0) * 1000.0) as usize)
        .min(4_000_000);
    let controller_type = table
        .get("type")
        .and_then(|v| v.as_str())
        .unwrap_or("")
        .to_string();
    let ci = robot.connect_info();
    let summary = RunSummary {
        summary: Summary {
            status: "running".into(),
            scenario: name,
            scenario_file: opts
                .scenario
                .as_ref()
                .map(|s| s.file.display().to_string())
                .unwrap_or_default(),
            robot: model.name().to_string(),
            robot_file: cfg
                .robot_file()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            dof: DOF,
            controller: controller_type,
            plant_mode: "franka".into(),
            integrator: "robot".into(),
            dt: PERIOD,
            rates: RatesSummary {
                plant_hz: 0.0,
                torque_hz: 0.0,
                controller_hz: 1.0 / PERIOD,
                ft_period_s: 0.0,
            },
            duration: duration.unwrap_or(0.0),
            columns: cols.len(),
            ..Default::default()
        },
        franka: FrankaReport {
            host: robot.peer().to_string(),
            urdf_source,
            robot_version: ci.version,
            connect_response_bytes: ci.body_len,
            ..Default::default()
        },
    };
    let width = cols.len();
    let control = ControlLoop {
        robot,
        controller,
        input: Input::hold(q0, dq0, x0),
        output: Output::default(),
        trajectory,
        events,
        next_event: 0,
        events_applied: 0,
        event_errors: 0,
        settings: fs,
        model,
        data,
        watchdog: Watchdog::new(),
        log: producer,
        groups,
        n_diag: diag_names.len(),
        row: vec![0.0; width],
        decimation,
        cycles: 0,
        duration,
        traj_ms: 0,
        phase: Phase::Running,
        last_state: Instant::now(),
        stats: Stats {
            run: RunStats {
                max_velocity_ratio: vec![0.0; DOF],
                max_torque_ratio: vec![0.0; DOF],
                ..Default::default()
            },
            cycle_ns: Vec::with_capacity(cycles_hint),
            ..Default::default()
        },
        stop,
        qd_max,
        torque_limit,
    };
    Ok(Prepared {
        control,
        log,
        summary,
    })
}

/// The writer thread: rows from the ring into the CSV, flushed every
/// 100 ms, until `done` and the ring is empty.
fn writer(
    consumer: Consumer,
    columns: Vec<String>,
    path: PathBuf,
    done: Arc<AtomicBool>,
) -> Result<usize, RunError> {
    let err = |e: std::io::Error| RunError::Log {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let mut w = BufWriter::new(File::create(&path).map_err(err)?);
    write_csv_header(&mut w, &columns).map_err(err)?;
    let mut row = vec![0.0; consumer.width()];
    let mut buf = String::with_capacity(32);
    let mut rows = 0usize;
    let mut flushed = Instant::now();
    loop {
        let finishing = done.load(Ordering::Acquire);
        let mut any = false;
        while consumer.pop(&mut row) {
            write_csv_row(&mut w, &row, &mut buf).map_err(err)?;
            rows += 1;
            any = true;
        }
        if flushed.elapsed() > Duration::from_millis(100) {
            w.flush().map_err(err)?;
            flushed = Instant::now();
        }
        if finishing && !any {
            break;
        }
        if !any {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    w.flush().map_err(err)?;
    Ok(rows)
}

fn percentile(sorted: &[u32], p: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    u64::from(sorted[i.min(sorted.len() - 1)])
}

impl<C: Controller<DOF>> ControlLoop<C> {
    /// Fills the summary from the loop's state after the run.
    fn finish_summary(&mut self, s: &mut RunSummary, wall: f64) {
        let w = &self.watchdog;
        let c = self.robot.counters();
        let st = *self.robot.state();
        let f = &mut s.franka;
        f.states = w.states;
        f.missed_states = w.missed;
        f.success_rate = if w.states + w.missed > 0 {
            w.states as f64 / (w.states + w.missed) as f64
        } else {
            0.0
        };
        f.min_window_success_rate = w.min_rate;
        f.robot_success_rate = w.robot_rate;
        f.held_cycles = self.stats.held_cycles;
        f.commands = c.sent;
        f.nonfinite_commands = c.nonfinite;
        f.nonfinite_sent = c.nonfinite_sent;
        f.torque_limited = c.torque_limited;
        f.rate_limited = c.rate_limited;
        f.bad_datagrams = self.robot.bad_datagrams;
        f.event_errors = self.event_errors;
        f.log_rows_dropped = self.log.as_ref().map_or(0, |p| p.dropped());
        let mut sorted = self.stats.cycle_ns.clone();
        sorted.sort_unstable();
        f.cycle_ns_p50 = percentile(&sorted, 0.5);
        f.cycle_ns_max = self.stats.cycle_ns_max;
        let m = &mut s.summary;
        m.simulated = self.input.t;
        m.wall_time_s = wall;
        m.realtime_factor = if wall > 0.0 { self.input.t / wall } else { 0.0 };
        m.controller_cycles = self.cycles;
        m.lost_cycles = w.missed;
        m.events_applied = self.events_applied;
        m.nonfinite_commands = c.nonfinite;
        m.stats = self.stats.run.clone();
        m.final_state = FinalState {
            t: self.input.t,
            q: self.input.q.iter().copied().collect(),
            qd: self.input.qd.iter().copied().collect(),
            theta: st.theta.iter().map(|x| f64::from(*x)).collect(),
            theta_dot: st.dtheta.iter().map(|x| f64::from(*x)).collect(),
            tau: self.input.tau.iter().copied().collect(),
            x: [
                self.stats.last_x.x,
                self.stats.last_x.y,
                self.stats.last_x.z,
            ],
            f_ext: std::array::from_fn(|i| f64::from(st.o_f_ext_hat_k[i])),
        };
    }
}

/// Runs a prepared loop: starts torque control, runs the loop in its own
/// thread (real-time priority where permitted) and the log writer in
/// another, and writes `summary.json` with the outcome.
pub fn execute<C>(p: Prepared<C>, log_dir: Option<&Path>) -> RunOutcome
where
    C: Controller<DOF> + Send + 'static,
    C::Command: Send,
{
    let Prepared {
        mut control,
        log,
        mut summary,
    } = p;
    let done = Arc::new(AtomicBool::new(false));
    let mut csv = String::new();
    let writer_thread = log.map(|(consumer, cols, path)| {
        csv = path.display().to_string();
        let d = done.clone();
        std::thread::Builder::new()
            .name("franka-log".into())
            .spawn(move || writer(consumer, cols, path, d))
    });
    let writer_thread = match writer_thread.transpose() {
        Ok(w) => w,
        Err(e) => {
            return RunOutcome {
                summary: None,
                error: Some(RunError::Log {
                    path: csv,
                    message: e.to_string(),
                }),
            }
        }
    };
    let start = Instant::now();
    let realtime = control.settings.realtime;
    let (mut control, result, fifo) = {
        {
            // The motion starts in the loop's own thread, once it has its
            // priority: the first command follows the first state of the
            // motion at once (the robot counts missing commands from its
            // 20th state on).
            let handle = std::thread::Builder::new()
                .name("franka-1khz".into())
                .spawn(move || {
                    let fifo = realtime && rt::fifo_priority(rt::FIFO_PRIORITY).is_ok();
                    if let Err(e) = control.robot.start_torque_control() {
                        return (control, Err(RunError::from(e)), fifo);
                    }
                    control.last_state = Instant::now();
                    let r = loop {
                        match control.step() {
                            Ok(Flow::Continue) => {}
                            Ok(Flow::Finished(reason)) => break Ok(reason),
                            Err(e) => break Err(e),
                        }
                    };
                    (control, r, fifo)
                });
            match handle {
                Ok(h) => match h.join() {
                    Ok(x) => x,
                    Err(_) => {
                        done.store(true, Ordering::Release);
                        return RunOutcome {
                            summary: None,
                            error: Some(RunError::Communication {
                                message: "the control thread panicked".into(),
                            }),
                        };
                    }
                },
                Err(e) => {
                    done.store(true, Ordering::Release);
                    return RunOutcome {
                        summary: None,
                        error: Some(RunError::Log {
                            path: "control thread".into(),
                            message: e.to_string(),
                        }),
                    };
                }
            }
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let mut error = None;
    match result {
        Ok(reason) => {
            summary.franka.stop_reason = match reason {
                StopReason::Duration => "duration",
                StopReason::Interrupt => "interrupt",
            }
            .into();
            summary.franka.motion_result = control
                .robot
                .motion_result(Duration::from_millis(500))
                .map(|s| format!("{s:?}"))
                .unwrap_or_else(|| "no answer".into());
            if summary.franka.motion_result != format!("{:?}", MoveStatus::Success) {
                error = Some(RunError::Robot {
                    mode: format!("{:?}", control.robot.state().robot_mode),
                    errors: flag_names(&control.robot.state().reflex_reason),
                    status: format!(" (Move answered {})", summary.franka.motion_result),
                });
            }
        }
        Err(e) => {
            // Leave the robot idle if it still runs the motion.
            if !matches!(e, RunError::Robot { .. }) {
                let _ = control.robot.stop_move(Duration::from_millis(100));
            }
            summary.franka.stop_reason = e.to_string();
            summary.franka.motion_result = control
                .robot
                .motion_result(Duration::from_millis(50))
                .map(|s| format!("{s:?}"))
                .unwrap_or_else(|| "no answer".into());
            error = Some(e);
        }
    }
    summary.franka.realtime_priority = fifo;
    control.finish_summary(&mut summary, wall);
    done.store(true, Ordering::Release);
    if let Some(w) = writer_thread {
        match w.join() {
            Ok(Ok(rows)) => {
                summary.summary.rows = rows;
                summary.summary.csv = csv.clone();
            }
            Ok(Err(e)) => {
                error.get_or_insert(e);
            }
            Err(_) => {
                error.get_or_insert(RunError::Log {
                    path: csv.clone(),
                    message: "the log writer panicked".into(),
                });
            }
        }
    }
    summary.summary.status = if error.is_some() {
        "failed"
    } else {
        "completed"
    }
    .into();
    summary.summary.error = error.as_ref().map(|e| e.to_string());
    if let Some(dir) = log_dir {
        if let Err(e) = std::fs::create_dir_all(dir)
            .map_err(|e| e.to_string())
            .and_then(|()| {
                write_summary(&dir.join("summary.json"), &summary).map_err(|e| e.to_string())
            })
        {
            error.get_or_insert(RunError::Log {
                path: dir.join("summary.json").display().to_string(),
                message: e,
            });
        }
    }
    RunOutcome {
        summary: Some(summary),
        error,
    }
}

/// Set-up and run (see the module documentation); `stop` ends the run
/// smoothly when set, as an interrupt does.
pub fn run<F>(opts: &RunOptions, stop: Arc<AtomicBool>) -> RunOutcome
where
    F: ControllerFactory<DOF>,
    F::Controller: Send + 'static,
    <F::Controller as Controller<DOF>>::Command: Send,
{
    match prepare::<F>(opts, stop) {
        Ok(p) => execute(p, opts.log_dir.as_deref()),
        Err(e) => RunOutcome {
            summary: None,
            error: Some(e),
        },
    }
}
