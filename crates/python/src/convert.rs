//! Python values as TOML (configurations and scenarios given as dicts) and
//! JSON results as Python values; where a configuration or scenario comes
//! from (a path, TOML text or a dict).

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{error, Kind};

static JSON_LOADS: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// A Python value as TOML: bool, int, float, str, dict (string keys),
/// list or tuple, and NumPy arrays and scalars (through `tolist()`);
/// `path` names the value in errors.
pub fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if obj.cast::<PyInt>().is_ok() {
        let i: i64 = obj.extract().map_err(|_| {
            PyValueError::new_err(format!("`{path}`: integer out of the range of TOML"))
        })?;
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_table(d, path)?));
    }
    if obj.cast::<PyList>().is_ok() || obj.cast::<PyTuple>().is_ok() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            items.push(to_toml(&item?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(items));
    }
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml(&plain, path);
        }
    }
    let type_name = obj
        .get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    Err(PyTypeError::new_err(format!(
        "`{path}`: a {type_name} has no TOML form (use bool, int, float, str, list or dict)"
    )))
}

/// A dict with string keys as a TOML table.
pub fn to_table(d: &Bound<'_, PyDict>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("`{path}`: keys must be strings")))?;
        let sub = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        t.insert(key, to_toml(&v, &sub)?);
    }
    Ok(t)
}

/// A JSON text as Python values (`json.loads`).
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    JSON_LOADS
        .get_or_try_init(py, || {
            py.import("json")
                .and_then(|m| m.getattr("loads"))
                .map(Bound::unbind)
        })?
        .bind(py)
        .call1((text,))
}

/// Any serialisable result as Python values.
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyValueError::new_err(format!("internal: result not serialisable: {e}")))?;
    from_json(py, &text)
}

/// Where a configuration or scenario comes from.
pub enum Source {
    /// A file.
    File(PathBuf),
    /// TOML text.
    Text(String),
    /// A dict, as a table.
    Table(toml::Table),
}

/// A path (`str` or `os.PathLike`), TOML text (a `str` with a `=` or a
/// line break) or a dict.
pub fn source(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Source> {
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(Source::Table(to_table(d, "")?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?;
        if s.contains('=') || s.contains('\n') {
            return Ok(Source::Text(s.to_string()));
        }
        return Ok(Source::File(PathBuf::from(s.into_owned())));
    }
    if let Ok(p) = obj.extract::<PathBuf>() {
        return Ok(Source::File(p));
    }
    Err(PyTypeError::new_err(format!(
        "`{what}`: expected a path, TOML text or a dict"
    )))
}

/// Reads a file as text; a missing or unreadable file as an exception of
/// `kind` naming it.
pub fn read_text(path: &Path, kind: Kind) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| {
        error(
            kind,
            format!("{}: {e}", path.display()),
            None,
            Some(path.display().to_string()),
        )
    })
}

/// TOML text as a table; a syntax error as an exception of `kind` naming
/// `name` (and the line).
pub fn parse_table(text: &str, name: &str, kind: Kind) -> PyResult<toml::Table> {
    text.parse::<toml::Table>().map_err(|e| {
        error(
            kind,
            format!("{name}: {}", e.to_string().trim_end()),
            None,
            Some(name.to_string()),
        )
    })
}
