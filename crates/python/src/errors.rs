//! Rust errors as the package's Python exceptions (`impedance._errors`),
//! and the guard that turns a Rust panic into `impedance.InternalError`
//! instead of letting it cross into Python.

use std::panic::{catch_unwind, AssertUnwindSafe};

use impedance_control::DynError;
use impedance_sim::SimError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The exception classes of `impedance._errors`.
#[derive(Clone, Copy, Debug)]
pub enum Kind {
    /// `ConfigError`.
    Config,
    /// `RobotError`.
    Robot,
    /// `ScenarioError`.
    Scenario,
    /// `SingularError`.
    Singular,
    /// `SimulationError`.
    Simulation,
    /// `InternalError`.
    Internal,
}

static CONFIG: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static ROBOT: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SCENARIO: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SINGULAR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SIMULATION: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static INTERNAL: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// An exception of class `kind` with `message` and its `key` and `file`
/// attributes.
pub fn error(kind: Kind, message: String, key: Option<String>, file: Option<String>) -> PyErr {
    Python::attach(|py| {
        let (cell, name) = match kind {
            Kind::Config => (&CONFIG, "ConfigError"),
            Kind::Robot => (&ROBOT, "RobotError"),
            Kind::Scenario => (&SCENARIO, "ScenarioError"),
            Kind::Singular => (&SINGULAR, "SingularError"),
            Kind::Simulation => (&SIMULATION, "SimulationError"),
            Kind::Internal => (&INTERNAL, "InternalError"),
        };
        match cell
            .import(py, "impedance._errors", name)
            .and_then(|class| class.call1((message.clone(), key, file)))
        {
            Ok(e) => PyErr::from_value(e),
            // The package's own module is missing: still an exception.
            Err(_) => PyValueError::new_err(message),
        }
    })
}

/// A facade error as an exception: a length as `ValueError` naming the
/// argument, a singular quantity as `SingularError`, the robot's and the
/// configuration's errors with their key and file.
pub fn dyn_error(e: DynError) -> PyErr {
    let key = e.key();
    match &e {
        DynError::Length { .. } => PyValueError::new_err(e.to_string()),
        DynError::Singular { .. } => error(Kind::Singular, e.to_string(), None, None),
        DynError::Robot(r) => error(
            Kind::Robot,
            e.to_string(),
            key,
            r.file().map(str::to_string),
        ),
        DynError::Dof { .. } => error(Kind::Robot, e.to_string(), None, None),
        _ => error(Kind::Config, e.to_string(), key, None),
    }
}

/// A simulator error: input errors as `ScenarioError` (key and file), run
/// failures as `SimulationError`.
pub fn sim_error(e: SimError) -> PyErr {
    let kind = if e.is_input() {
        Kind::Scenario
    } else {
        Kind::Simulation
    };
    error(kind, e.to_string(), e.key(), e.file().map(str::to_string))
}

/// Runs `f`, turning a panic into `InternalError`.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".to_string());
            Err(error(
                Kind::Internal,
                format!("internal error in the impedance package: {what}"),
                None,
                None,
            ))
        }
    }
}
