//! `impedance reproduce`: the paper's experiments (Figs. 3–7) in
//! simulation, with figures, `metrics.json` and `report.md`.
//!
//! The experiments are the scenario files of `scenarios/paper/`; each is run
//! with the robot file's motor friction compensated by the torque loop's
//! friction observer (the primary runs: DLR's robot compensated its
//! friction), with the friction uncompensated, and without friction; the
//! damping experiments also with the feed-forward compensation. The
//! null-space experiment is also run with each projection alone from the
//! same start.
//!
//! The stages, one file each: `run` (scenarios to logs), `measure` (logs to
//! [`Metrics`], with `eigen` for the linearised closed loop), `figures` (the
//! figures' styling), `output` (writing the files) and `sweep`
//! (`--sweep stiffness`, `--sweep joint-stiffness`).

mod eigen;
mod figures;
mod measure;
mod output;
mod run;
mod sweep;

use std::path::PathBuf;
use std::time::Instant;

pub use sweep::{
    joint_stiffness_factors, sweep_joint_stiffness, sweep_stiffness, SWEEP_JOINT_STIFFNESS,
    SWEEP_STIFFNESS,
};

use crate::metrics::Metrics;
use crate::report::report;
use output::Outputs;

/// A failure of the reproduction, naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// A scenario could not be loaded or run.
    #[error("{name}: {message}")]
    Run {
        /// Experiment name.
        name: String,
        /// What went wrong.
        message: String,
    },
    /// The simulator refused a scenario or a run failed, with the
    /// simulator's error (which says whether the input or the run is at
    /// fault: [`impedance_sim::SimError::is_input`]).
    #[error("{name}: {error}")]
    Sim {
        /// Run (or experiment) name.
        name: String,
        /// The simulator's error (boxed: it is large).
        error: Box<impedance_sim::SimError>,
    },
    /// An output could not be written.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// An unknown experiment name.
    #[error("unknown experiment `{0}` (known: {1})")]
    Unknown(String, String),
}

/// The failure of run (or experiment) `name`.
fn run_error(name: &str, message: impl ToString) -> ReproduceError {
    ReproduceError::Run {
        name: name.to_string(),
        message: message.to_string(),
    }
}

/// The simulator's error `error` for run (or experiment) `name`.
fn sim_error(name: &str, error: impedance_sim::SimError) -> ReproduceError {
    ReproduceError::Sim {
        name: name.to_string(),
        error: Box::new(error),
    }
}

/// What to reproduce.
#[derive(Clone, Debug)]
pub struct Options {
    /// Directory of the paper's scenario files.
    pub scenarios: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// Experiments to run (scenario file stems); empty for all.
    pub names: Vec<String>,
}

/// The Cartesian axes, in log and report order.
const AXES: [&str; 3] = ["x", "y", "z"];

/// The scenario stems of the paper's experiments, in report order.
pub const EXPERIMENTS: [&str; 4] = [
    "nullspace",
    "damping-factorization-0.7",
    "damping-factorization-0.3-1.0-0.3",
    "damping-double-diag-0.3-1.0-0.3",
];

/// Runs the reproduction: simulations (in parallel), figures, metrics and
/// the report. `progress(run, fraction)` is called as runs advance.
///
/// # Errors
/// The first failing run or output.
pub fn reproduce(
    opts: &Options,
    progress: &(dyn Fn(&str, f64) + Sync),
) -> Result<Metrics, ReproduceError> {
    let start = Instant::now();
    let out = Outputs::create(&opts.out)?;
    let specs = run::run_specs(opts)?;
    let (results, experiments_runtime_s) = run::run_all(specs, progress)?;
    out.csvs(&results)?;
    let mut metrics = measure::measure(opts, &results, &out)?;
    metrics.experiments_runtime_s = experiments_runtime_s;
    metrics.runtime_s = start.elapsed().as_secs_f64();
    out.json("metrics.json", &metrics)?;
    out.text("report.md", &report(&metrics))?;
    Ok(metrics)
}
