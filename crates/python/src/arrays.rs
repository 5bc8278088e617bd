//! NumPy arrays in and out: float64 arrays of any layout (a non-contiguous
//! view is copied), Python sequences of numbers (converted), shapes and
//! dtypes checked with a `ValueError` naming the argument and the expected
//! shape; results as new arrays or written into the caller's `out`.

use std::borrow::Cow;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::prelude::*;
use numpy::{PyArray1, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyAny;

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// `(7,)`, `(n, 7)`, `(6, 7)` as text.
pub fn shape_text(dims: &[Option<usize>]) -> String {
    let parts: Vec<String> = dims
        .iter()
        .map(|d| d.map_or("n".to_string(), |v| v.to_string()))
        .collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

fn shape_of(shape: &[usize]) -> String {
    shape_text(&shape.iter().map(|d| Some(*d)).collect::<Vec<_>>())
}

/// A float64 array from `obj`: a float64 NumPy array as it is, a sequence
/// of numbers converted; a NumPy array of another dtype is refused.
pub fn array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("`{name}`: {e}")));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        return Err(PyValueError::new_err(format!(
            "`{name}`: dtype {}, float64 expected (numpy.asarray({name}, dtype=float))",
            a.dtype()
        )));
    }
    let py = obj.py();
    let converted = ASARRAY
        .get_or_try_init(py, || {
            py.import("numpy")
                .and_then(|m| m.getattr("asarray"))
                .map(Bound::unbind)
        })?
        .bind(py)
        .call1((obj, "float64"))
        .map_err(|e| {
            PyValueError::new_err(format!(
                "`{name}`: not an array of numbers ({})",
                e.value(py)
            ))
        })?;
    let a = converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| PyValueError::new_err(format!("`{name}`: not an array of numbers")))?;
    a.try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}`: {e}")))
}

/// The values of `a` in row-major order, without a copy where it is
/// C-contiguous (a Fortran-order array is copied in row-major order).
pub fn values<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> Cow<'a, [f64]> {
    let view = a.as_array();
    match view.to_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(view.iter().copied().collect()),
    }
}

/// Reads a vector of exactly `buf.len()` values into `buf`.
pub fn read_vector(obj: &Bound<'_, PyAny>, name: &str, buf: &mut [f64]) -> PyResult<()> {
    let a = array(obj, name)?;
    if a.shape() != [buf.len()] {
        return Err(PyValueError::new_err(format!(
            "`{name}`: expected shape {}, got {}",
            shape_text(&[Some(buf.len())]),
            shape_of(a.shape())
        )));
    }
    match a.as_slice() {
        Ok(s) => buf.copy_from_slice(s),
        Err(_) => {
            for (b, x) in buf.iter_mut().zip(a.as_array().iter()) {
                *b = *x;
            }
        }
    }
    Ok(())
}

/// Reads a matrix of `rows × cols` values, row-major, into `buf`.
pub fn read_matrix(
    obj: &Bound<'_, PyAny>,
    name: &str,
    rows: usize,
    cols: usize,
    buf: &mut [f64],
) -> PyResult<()> {
    let a = array(obj, name)?;
    if a.shape() != [rows, cols] {
        return Err(PyValueError::new_err(format!(
            "`{name}`: expected shape {}, got {}",
            shape_text(&[Some(rows), Some(cols)]),
            shape_of(a.shape())
        )));
    }
    for (b, x) in buf.iter_mut().zip(a.as_array().iter()) {
        *b = *x;
    }
    Ok(())
}

/// The leading batch size of a joint-space input: `None` for shape `(n,)`,
/// `Some(b)` for `(b, n)`.
pub fn batch_of(a: &PyReadonlyArrayDyn<'_, f64>, name: &str, n: usize) -> PyResult<Option<usize>> {
    match a.shape() {
        [k] if *k == n => Ok(None),
        [b, k] if *k == n => Ok(Some(*b)),
        s => Err(PyValueError::new_err(format!(
            "`{name}`: expected shape {} or {}, got {}",
            shape_text(&[Some(n)]),
            shape_text(&[None, Some(n)]),
            shape_of(s)
        ))),
    }
}

/// A new float64 array of `shape` holding `data` (row-major).
pub fn new_array<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    if shape.len() == 1 {
        return Ok(PyArray1::from_vec(py, data).into_any());
    }
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(PyArrayDyn::from_owned_array(py, a).into_any())
}

/// Writes `data` (row-major) into the caller's array `out`, which must be
/// a writeable float64 array of `shape` (any layout).
pub fn write_out(out: &Bound<'_, PyAny>, shape: &[usize], data: &[f64]) -> PyResult<()> {
    with_out(out, shape, |dst| {
        dst.copy_from_slice(data);
        Ok(())
    })
}

/// Runs `f` on the caller's array `out` as one row-major slice (a copy,
/// written back, where `out` is not C-contiguous).
pub fn with_out(
    out: &Bound<'_, PyAny>,
    shape: &[usize],
    f: impl FnOnce(&mut [f64]) -> PyResult<()>,
) -> PyResult<()> {
    let a = out.cast::<PyArrayDyn<f64>>().map_err(|_| {
        let what = match out.cast::<PyUntypedArray>() {
            Ok(u) => format!("a {} array", u.dtype()),
            Err(_) => format!(
                "a {}",
                out.get_type().name().map_or("?".into(), |n| n.to_string())
            ),
        };
        PyValueError::new_err(format!(
            "`out`: expected a float64 array of shape {}, got {what}",
            shape_of(shape)
        ))
    })?;
    if a.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "`out`: expected shape {}, got {}",
            shape_of(shape),
            shape_of(a.shape())
        )));
    }
    let mut w = a.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!(
            "`out`: {e} (a read-only array, or one of the inputs)"
        ))
    })?;
    let mut view = w.as_array_mut();
    match view.as_slice_mut() {
        Some(s) => f(s),
        None => {
            let mut tmp = vec![0.0; shape.iter().product()];
            f(&mut tmp)?;
            for (d, x) in view.iter_mut().zip(tmp) {
                *d = x;
            }
            Ok(())
        }
    }
}
