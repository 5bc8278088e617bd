//! The simulator for a robot of 1 to [`MAX_DOF`] joints behind one type
//! ([`DynSimulator`]), for the command line and the bindings: a scenario
//! (from a file, TOML text or a parsed table) with the controller of its
//! `[controller]` table ([`AnyFactory`]), run step by step or to the end,
//! with its log (column names with units, rows) and its summary.

use std::path::Path;

use impedance_control::dof::MAX_DOF;
use impedance_control::{AnyController, AnyFactory};

use crate::error::SimError;
use crate::plant::Integrator;
use crate::runner::{BenchSim, Log, LogMode, Progress, Run, Summary};
use crate::scenario::{Scenario, ScenarioSpec};

type AnyRun<const N: usize> = Run<N, AnyController<N>>;

impedance_control::dof_enum!(enum RunInner of AnyRun);

fn unsupported(scenario: &Scenario, dof: usize) -> SimError {
    let robot = scenario.robot_file.display();
    let reason = if dof == 0 {
        format!("{robot}: the robot has no movable joint")
    } else {
        format!("{robot}: the robot has {dof} joints; this build handles 1 to {MAX_DOF}")
    };
    SimError::invalid(&scenario.file.display().to_string(), "robot", reason)
}

/// A scenario set up in memory for a robot of any supported size: the
/// simulator, the controller of `[controller]`, its events and the log.
pub struct DynSimulator(RunInner);

impl DynSimulator {
    /// Sets up a checked scenario: loads its robot (choosing the size from
    /// the robot file), builds the simulator and the controller, checks the
    /// events; the log is kept in memory ([`DynSimulator::log`]), at most
    /// [`crate::runner::MAX_LOG_VALUES`] values.
    ///
    /// # Errors
    /// Any input error, naming the file and the key;
    /// [`SimError::LogTooLarge`] for a run whose log would not fit.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        Self::with_log(scenario, LogMode::Memory)
    }

    /// As [`DynSimulator::new`], with the log in memory or streamed to the
    /// CSV by [`DynSimulator::run_to_dir`] ([`LogMode::Stream`]: bounded
    /// memory, any duration).
    ///
    /// # Errors
    /// As [`DynSimulator::new`].
    pub fn with_log(scenario: &Scenario, mode: LogMode) -> Result<Self, SimError> {
        let dof = scenario.dof()?;
        impedance_control::dof_build!(dof, RunInner, N => AnyRun::<N>::with_log::<AnyFactory>(scenario, mode),
            otherwise => Err(unsupported(scenario, dof)))
        .map(DynSimulator)
    }

    /// Loads and sets up a scenario file.
    ///
    /// # Errors
    /// As [`Scenario::load`] and [`DynSimulator::new`].
    pub fn load(path: &Path) -> Result<Self, SimError> {
        Self::new(&Scenario::load(path)?)
    }

    /// A scenario from TOML text, as if read from `path` (which resolves
    /// the robot file and names the scenario in messages).
    ///
    /// # Errors
    /// As [`Scenario::parse`] and [`DynSimulator::new`].
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, SimError> {
        Self::new(&Scenario::parse(text, path)?)
    }

    /// A scenario from a parsed TOML table, as if read from `path`.
    ///
    /// # Errors
    /// A schema error, and as [`DynSimulator::new`].
    pub fn from_toml_value(value: &toml::Value, path: &Path) -> Result<Self, SimError> {
        let spec: ScenarioSpec =
            value
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| SimError::Toml {
                    file: path.display().to_string(),
                    message: e.to_string().trim_end().to_string(),
                })?;
        Self::new(&Scenario::from_spec(spec, path)?)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        impedance_control::dof_match!(&self.0, RunInner, r => r.sim.plant.state.q.len())
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        impedance_control::dof_match!(&self.0, RunInner, r => &r.scenario)
    }

    /// Whether the scenario's duration has been simulated.
    pub fn done(&self) -> bool {
        impedance_control::dof_match!(&self.0, RunInner, r => r.sim.done())
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        impedance_control::dof_match!(&self.0, RunInner, r => r.sim.time())
    }

    /// One plant step ([`Run::step`]). No allocation.
    ///
    /// # Errors
    /// As [`Run::step`]; the run must stop.
    pub fn step(&mut self) -> Result<(), SimError> {
        impedance_control::dof_match!(&mut self.0, RunInner, r => r.step())
    }

    /// Runs to the end ([`Run::run`]); returns the wall time of the loop, s.
    ///
    /// # Errors
    /// As [`Run::step`].
    pub fn run(&mut self, progress: &mut dyn FnMut(Progress)) -> Result<f64, SimError> {
        impedance_control::dof_match!(&mut self.0, RunInner, r => r.run(progress))
    }

    /// Runs to the end and writes `out_dir/<name>.csv` and
    /// `out_dir/summary.json` ([`crate::run_scenario`]).
    ///
    /// # Errors
    /// Run-time and I/O errors.
    pub fn run_to_dir(
        &mut self,
        out_dir: &Path,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Summary, SimError> {
        impedance_control::dof_match!(&mut self.0, RunInner, r => r.run_to_dir(out_dir, progress))
    }

    /// The log: column names with units ([`Log::columns`]) and rows (with
    /// [`LogMode::Stream`], only those not yet written to the CSV).
    pub fn log(&self) -> &Log {
        impedance_control::dof_match!(&self.0, RunInner, r => &r.log)
    }

    /// The summary of the run so far (`wall` the wall time, s).
    pub fn summary(&mut self, wall: f64) -> Summary {
        impedance_control::dof_match!(&mut self.0, RunInner, r => r.summary(wall, "", None))
    }

    /// Events the controller refused, in the order they came.
    pub fn event_errors(&self) -> &[String] {
        impedance_control::dof_match!(&self.0, RunInner, r => &r.event_errors)
    }

    /// Controller cycles whose output was the controller's fallback.
    pub fn fallback_cycles(&self) -> u64 {
        impedance_control::dof_match!(&self.0, RunInner, r => r.fallback_cycles())
    }

    /// The first non-finite logged value or statistic as an error, if any.
    pub fn non_finite_log(&self) -> Option<SimError> {
        impedance_control::dof_match!(&self.0, RunInner, r => r.non_finite_log())
    }
}

/// [`crate::bench_sim`] for a scenario of any supported robot size.
///
/// # Errors
/// As [`crate::bench_sim`].
pub fn bench_sim(path: &Path, method: Option<Integrator>) -> Result<BenchSim, SimError> {
    let scenario = Scenario::load(path)?;
    let dof = scenario.dof()?;
    impedance_control::dof_const!(dof, N => crate::runner::bench_sim::<N, AnyFactory>(path, method),
        otherwise => Err(unsupported(&scenario, dof)))
}
