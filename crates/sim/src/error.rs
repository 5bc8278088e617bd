//! The error type of the simulator.

use thiserror::Error;

/// Everything that can go wrong while loading or running a simulation.
///
/// Input errors name the file and the key (`rates.plant`, `faults[2].start`);
/// run-time errors name the simulated time and the plant step.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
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
    /// The integration step is too long for the stiffest mode of the plant.
    #[error("{file}: `{key}` = {dt:e} s violates the {integrator} stability bound: {detail}; use dt <= {dt_max:e} s ({rate_min:.0} Hz or faster)")]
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
            SimError::Controller { key, source, .. } => Some(match source.key() {
                Some(k) => format!("{key}.{k}"),
                None => key.clone(),
            }),
            SimError::Io { .. }
            | SimError::Urdf(_)
            | SimError::NonFinite { .. }
            | SimError::Dynamics { .. } => None,
        }
    }

    /// The file the error is about, where it names one.
    pub fn file(&self) -> Option<&str> {
        match self {
            SimError::Io { path: file, .. }
            | SimError::Toml { file, .. }
            | SimError::Invalid { file, .. }
            | SimError::Unstable { file, .. }
            | SimError::Controller { file, .. } => Some(file),
            SimError::Urdf(_) | SimError::NonFinite { .. } | SimError::Dynamics { .. } => None,
        }
    }

    /// Whether the error is in the input (a file, key or value) rather than
    /// in the run (a non-finite state, a singular inertia).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, SimError::NonFinite { .. } | SimError::Dynamics { .. })
    }

    /// An [`SimError::Invalid`] for `file`, `key`.
    pub fn invalid(file: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Invalid {
            file: file.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// An [`SimError::Io`] for `path`.
    pub fn io(path: &std::path::Path, e: &std::io::Error) -> Self {
        SimError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
