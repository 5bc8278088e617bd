//! The error type of the simulator.

use thiserror::Error;

/// Everything that can go wrong while loading or running a simulation.
///
/// Input errors name the file and the key (`rates.plant`, `faults[2].start`);
/// run-time errors name the simulated time and the plant step. Two kinds of
/// failure: the inputs cannot be used ([`SimError::Io`] reading a file,
/// [`SimError::Toml`], [`SimError::Invalid`], [`SimError::Urdf`],
/// [`SimError::Unstable`], [`SimError::Controller`],
/// [`SimError::LogTooLarge`]), or the run or its outputs failed
/// ([`SimError::Output`], [`SimError::NonFinite`], [`SimError::Dynamics`],
/// [`SimError::NonFiniteLog`]); [`SimError::is_input`] tells them apart.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// An input file (scenario, robot file, URDF) could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        message: String,
    },
    /// An output (the CSV, `summary.json`, the output folder) could not be
    /// written.
    #[error("{path}: {message}")]
    Output {
        /// The file or folder.
        path: String,
        /// What the operating system said.
        message: String,
    },
    /// A TOML file that does not parse or does not match the schema
    /// (unknown key, wrong type); the message carries the line and the key.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value that parses but is not acceptable.
    #[error("{file}: `{key}`: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// Dotted key, e.g. `initial.q_deg` or `faults[1].end`.
        key: String,
        /// Why it is rejected.
        message: String,
    },
    /// The URDF named by a robot file could not be loaded.
    #[error("{0}")]
    Urdf(String),
    /// The integration step is too long for the stiffest mode of the plant
    /// (`key` is `integrator` where the file sets no step and no default
    /// rate up to the limit satisfies the bound).
    #[error("{file}: `{key}` = {dt:.4e} s violates the {integrator} stability bound: {detail}; use dt <= {dt_max:.4e} s ({} Hz or faster)", crate::stability::fmt_number(*rate_min, 0))]
    Unstable {
        /// The scenario file.
        file: String,
        /// The key that set the step.
        key: String,
        /// Integrator name.
        integrator: &'static str,
        /// The step asked for, s.
        dt: f64,
        /// The largest admissible step, s.
        dt_max: f64,
        /// `1 / dt_max`, Hz.
        rate_min: f64,
        /// Which mode limits the step and by which rule.
        detail: String,
    },
    /// The controller factory rejected its configuration or an event.
    #[error("{file}: `{key}`: {source}")]
    Controller {
        /// The scenario file.
        file: String,
        /// `controller` or `events[i]`.
        key: String,
        /// What the factory found, naming the key inside the table.
        source: impedance_control::ConfigError,
    },
    /// The plant state became NaN or infinite; the run was stopped.
    #[error("non-finite {what} at t = {t} s (plant step {step}); the run was stopped")]
    NonFinite {
        /// Simulated time, s.
        t: f64,
        /// Plant step index.
        step: u64,
        /// Which quantity.
        what: &'static str,
    },
    /// The in-memory log of the run would exceed [`crate::runner::MAX_LOG_VALUES`]
    /// values; refused before anything is allocated.
    #[error("{file}: `duration`: the log would hold {rows} rows of {columns} columns, more than the {limit} values (8 bytes each) a log in memory may hold; raise `log.decimation`, log fewer `log.channels` or shorten the run (`impedance simulate` writes the log to disk as it runs and has no such limit)")]
    LogTooLarge {
        /// The scenario file.
        file: String,
        /// Rows the run would log.
        rows: u64,
        /// Columns per row.
        columns: usize,
        /// [`crate::runner::MAX_LOG_VALUES`].
        limit: usize,
    },
    /// Logged values became NaN or infinite (the plant state stayed
    /// finite), where a caller needs every value finite (`bench sim`,
    /// `reproduce`).
    #[error("{values} non-finite values in the log, the first at t = {t} s in `{column}`")]
    NonFiniteLog {
        /// Time of the first, s.
        t: f64,
        /// Column of the first.
        column: String,
        /// How many values.
        values: u64,
    },
    /// The joint-space inertia could not be factorised during the run.
    #[error("the inertia matrix is not positive definite at t = {t} s (plant step {step})")]
    Dynamics {
        /// Simulated time, s.
        t: f64,
        /// Plant step index.
        step: u64,
    },
}

impl SimError {
    /// The dotted key the error is about (`initial.q_deg`,
    /// `controller.damping.xi[0]`, `events[1].xi`), where it names one.
    pub fn key(&self) -> Option<String> {
        match self {
            SimError::Toml { message, .. } => impedance_control::config::toml_error_key(message),
            SimError::Invalid { key, .. } | SimError::Unstable { key, .. } => Some(key.clone()),
            SimError::LogTooLarge { .. } => Some("duration".into()),
            SimError::Controller { key, source, .. } => Some(match source.key() {
                Some(k) => format!("{key}.{k}"),
                None => key.clone(),
            }),
            SimError::Io { .. }
            | SimError::Output { .. }
            | SimError::Urdf(_)
            | SimError::NonFinite { .. }
            | SimError::NonFiniteLog { .. }
            | SimError::Dynamics { .. } => None,
        }
    }

    /// The file the error is about, where it names one.
    pub fn file(&self) -> Option<&str> {
        match self {
            SimError::Io { path: file, .. }
            | SimError::Output { path: file, .. }
            | SimError::LogTooLarge { file, .. }
            | SimError::Toml { file, .. }
            | SimError::Invalid { file, .. }
            | SimError::Unstable { file, .. }
            | SimError::Controller { file, .. } => Some(file),
            SimError::Urdf(_)
            | SimError::NonFinite { .. }
            | SimError::NonFiniteLog { .. }
            | SimError::Dynamics { .. } => None,
        }
    }

    /// An [`SimError::Invalid`] for `file`, `key`.
    pub fn invalid(file: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Invalid {
            file: file.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// An [`SimError::Io`] (reading an input) for `path`.
    pub fn io(path: &std::path::Path, e: &std::io::Error) -> Self {
        SimError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// An [`SimError::Output`] (writing an output) for `path`.
    pub fn output(path: &std::path::Path, e: &std::io::Error) -> Self {
        SimError::Output {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }

    /// Whether the error is about the inputs (they cannot be used as
    /// given) rather than a failure of the run or of writing its outputs.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            SimError::Output { .. }
                | SimError::NonFinite { .. }
                | SimError::Dynamics { .. }
                | SimError::NonFiniteLog { .. }
        )
    }
}
