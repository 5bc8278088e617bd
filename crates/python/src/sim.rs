//! `impedance.simulate`, `impedance.reproduce` and the native part of
//! `impedance.sweep` (one sweep point).

use std::path::{Path, PathBuf};
use std::time::Instant;

use impedance_experiments::reproduce::{reproduce, sweep_stiffness, Options};
use impedance_experiments::runs::{run_metrics, scenario_with_overrides};
use impedance_sim::{DynSimulator, Scenario, SimError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::new_array;
use crate::convert::{parse_table, read_text, source, to_python, to_table, Source};
use crate::errors::{error, guard, sim_error, Kind};

/// Plant steps between checks for Ctrl-C while a simulation runs.
const CHUNK: usize = 20_000;

/// Where a scenario given as text or a dict is taken to be: its `robot`
/// resolves against the current directory.
fn here() -> PathBuf {
    std::env::current_dir()
        .unwrap_or_else(|_| PathBuf::from("."))
        .join("scenario.toml")
}

/// The scenario of a path, TOML text or a dict, with the file it is
/// resolved against.
fn scenario_of(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    match source(obj, "scenario")? {
        Source::File(p) => Scenario::load(&p),
        Source::Text(s) => Scenario::parse(&s, &here()),
        Source::Table(t) => {
            let path = here();
            scenario_with_overrides(&t, &toml::Table::new(), &path)
        }
    }
    .map_err(sim_error)
}

/// Runs a scenario: ``scenario`` is a scenario file path, TOML text or a
/// dict with the keys of a scenario file (text and dicts resolve their
/// ``robot`` against the current directory). Returns the log and summary
/// as a dict (wrapped by ``impedance.simulate``): ``data`` (rows × columns),
/// ``columns`` (names with units), ``channels`` (name, first and last
/// column + 1), ``summary`` (``summary.json``), ``event_errors``.
#[pyfunction]
pub fn simulate_raw<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let sc = scenario_of(scenario)?;
        let mut sim = DynSimulator::new(&sc).map_err(sim_error)?;
        let start = Instant::now();
        let mut failure: Option<SimError> = None;
        while !sim.done() {
            let r = py.detach(|| {
                for _ in 0..CHUNK {
                    if sim.done() {
                        break;
                    }
                    sim.step()?;
                }
                Ok::<(), SimError>(())
            });
            if let Err(e) = r {
                failure = Some(e);
                break;
            }
            py.check_signals()?;
        }
        let wall = start.elapsed().as_secs_f64();
        let mut summary = sim.summary(wall);
        if let Some(e) = &failure {
            summary.status = "failed".into();
            summary.error = Some(e.to_string());
        }
        let log = sim.log();
        let d = PyDict::new(py);
        d.set_item(
            "data",
            new_array(py, &[log.rows(), log.columns.len()], log.data().to_vec())?,
        )?;
        d.set_item("columns", log.columns.clone())?;
        let channels = PyList::empty(py);
        for (name, range) in log.channels() {
            channels.append((name, range.start, range.end))?;
        }
        d.set_item("channels", channels)?;
        d.set_item("summary", to_python(py, &summary)?)?;
        d.set_item("event_errors", sim.event_errors().to_vec())?;
        d.set_item("error", failure.map(|e| e.to_string()))?;
        Ok(d)
    })
}

/// Runs the paper's experiments (``impedance reproduce``) from the scenario
/// files in ``scenarios`` into ``out``, all of them or those ``names``;
/// with ``sweep="stiffness"`` the stiffness sweep instead. Returns
/// ``metrics.json`` (or the sweep's points) as Python values.
#[pyfunction]
#[pyo3(signature = (out, scenarios, names=None, sweep=None))]
pub fn reproduce_raw<'py>(
    py: Python<'py>,
    out: PathBuf,
    scenarios: PathBuf,
    names: Option<Vec<String>>,
    sweep: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let opts = Options {
            scenarios,
            out,
            names: names.unwrap_or_default(),
        };
        let fail = |e: impedance_experiments::reproduce::ReproduceError| {
            error(Kind::Simulation, e.to_string(), None, None)
        };
        match sweep.as_deref() {
            None => {
                let m = py.detach(|| reproduce(&opts, &|_, _| {})).map_err(fail)?;
                to_python(py, &m)
            }
            Some("stiffness") => {
                let p = py
                    .detach(|| sweep_stiffness(&opts, &|_, _| {}))
                    .map_err(fail)?;
                to_python(py, &p)
            }
            Some(other) => Err(PyValueError::new_err(format!(
                "`sweep` = {other:?}: the sweeps are: \"stiffness\""
            ))),
        }
    })
}

/// A scenario as `(TOML text, the path it resolves against)`, for the
/// workers of a sweep.
#[pyfunction]
pub fn scenario_source(obj: &Bound<'_, PyAny>) -> PyResult<(String, PathBuf)> {
    guard(|| match source(obj, "base")? {
        Source::File(p) => Ok((read_text(&p, Kind::Scenario)?, p)),
        Source::Text(s) => Ok((s, here())),
        Source::Table(t) => {
            let text = toml::to_string(&t).map_err(|e| {
                error(
                    Kind::Scenario,
                    format!("the scenario dict has no TOML form: {e}"),
                    None,
                    None,
                )
            })?;
            Ok((text, here()))
        }
    })
}

/// The scenario of a sweep point: the base text with `overrides` (a dict,
/// dotted keys allowed) merged in.
fn point(text: &str, path: &Path, overrides: &Bound<'_, PyDict>) -> PyResult<Scenario> {
    let base = parse_table(text, &path.display().to_string(), Kind::Scenario)?;
    let overrides = to_table(overrides, "")?;
    scenario_with_overrides(&base, &overrides, path).map_err(sim_error)
}

/// Checks a sweep point without running it: the scenario, its robot and
/// its controller are set up.
#[pyfunction]
pub fn check_point(text: &str, path: PathBuf, overrides: &Bound<'_, PyDict>) -> PyResult<()> {
    guard(|| {
        let sc = point(text, &path, overrides)?;
        DynSimulator::new(&sc).map_err(sim_error)?;
        Ok(())
    })
}

/// Runs one sweep point (GIL released) and returns its metrics
/// (``impedance.sweep`` documents them).
#[pyfunction]
pub fn run_point<'py>(
    py: Python<'py>,
    text: &str,
    path: PathBuf,
    overrides: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let sc = point(text, &path, overrides)?;
        let m = py.detach(|| run_metrics(&sc)).map_err(sim_error)?;
        to_python(py, &m)
    })
}
