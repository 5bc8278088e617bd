//! `impedance.Model`: the rigid-body dynamics of a URDF chain on NumPy
//! arrays, one state or a batch.

use std::path::PathBuf;

use impedance_control::{DynError, DynModel};
use impedance_urdf::LoadOptions;
use numpy::prelude::*;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{array, batch_of, new_array, values, with_out};
use crate::errors::{dyn_error, guard};

/// One quantity of the model: the inputs (joint vectors) in, the result
/// written row-major.
type Quantity = fn(&mut DynModel, &[&[f64]], &mut [f64]) -> Result<(), DynError>;

/// A rigid-body model of a serial chain (1 to 12 joints) from a URDF: the
/// chain from the URDF root (the world frame, gravity ``[0, 0, -9.81]``
/// m/s²) to the end-effector frame ``ee``, with fixed joints merged and
/// joints off the chain locked.
///
/// Every dynamics method takes joint vectors of shape ``(dof,)`` (rad or
/// m, rad/s, rad/s², N·m) and returns one result, or a batch of shape
/// ``(n, dof)`` and returns the ``n`` results stacked along a new first
/// axis, computed in Rust with the GIL released. Inputs are float64 arrays
/// of any layout or sequences of numbers; ``out=`` takes a float64 array of
/// the result's shape and fills it instead of allocating a new one.
/// Twists and wrenches are ``[linear; angular]``; the Jacobian is
/// LOCAL_WORLD_ALIGNED (end-effector origin, world axes).
#[pyclass(module = "impedance", name = "Model")]
pub struct Model {
    pub(crate) inner: DynModel,
}

impl Model {
    /// Evaluates `f` on one state or a batch of states.
    fn eval<'py>(
        &mut self,
        py: Python<'py>,
        args: &[(&str, &Bound<'py, PyAny>)],
        item_shape: &[usize],
        out: Option<&Bound<'py, PyAny>>,
        f: Quantity,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let n = self.inner.dof();
            let arrays = args
                .iter()
                .map(|(name, a)| array(a, name))
                .collect::<PyResult<Vec<_>>>()?;
            let batch = batch_of(&arrays[0], args[0].0, n)?;
            for (a, (name, _)) in arrays.iter().zip(args).skip(1) {
                if batch_of(a, name, n)? != batch {
                    return Err(PyValueError::new_err(format!(
                        "`{name}`: shape {:?} does not match `{}` of shape {:?}",
                        a.shape(),
                        args[0].0,
                        arrays[0].shape()
                    )));
                }
            }
            let inputs: Vec<_> = arrays.iter().map(values).collect();
            let slices: Vec<&[f64]> = inputs.iter().map(|c| &c[..]).collect();
            let item: usize = item_shape.iter().product();
            let count = batch.unwrap_or(1);
            let mut shape = Vec::with_capacity(item_shape.len() + 1);
            shape.extend(batch);
            shape.extend_from_slice(item_shape);
            let model = &mut self.inner;
            let mut run = |dst: &mut [f64]| -> PyResult<()> {
                let mut body = |dst: &mut [f64]| -> Result<(), (usize, DynError)> {
                    let mut xs: [&[f64]; 3] = [&[], &[], &[]];
                    for i in 0..count {
                        for (x, s) in xs.iter_mut().zip(&slices) {
                            *x = &s[i * n..(i + 1) * n];
                        }
                        f(
                            model,
                            &xs[..slices.len()],
                            &mut dst[i * item..(i + 1) * item],
                        )
                        .map_err(|e| (i, e))?;
                    }
                    Ok(())
                };
                let r = if count > 1 {
                    py.detach(|| body(dst))
                } else {
                    body(dst)
                };
                r.map_err(|(i, e)| match (batch, dyn_error(e)) {
                    (Some(_), err) => {
                        let msg = format!("row {i}: {}", err.value(py));
                        let new = PyErr::from_type(err.get_type(py), msg);
                        if let Ok(v) = err.value(py).getattr("key") {
                            let _ = new.value(py).setattr("key", v);
                        }
                        new
                    }
                    (None, err) => err,
                })
            };
            match out {
                Some(o) => {
                    with_out(o, &shape, run)?;
                    Ok(o.clone())
                }
                None => {
                    let mut data = vec![0.0; count * item];
                    run(&mut data)?;
                    new_array(py, &shape, data)
                }
            }
        })
    }
}

#[pymethods]
impl Model {
    /// Loads the chain from the URDF root to the frame ``ee`` (a link
    /// name) of the URDF file ``path``. ``lock`` maps the names of joints to
    /// hold fixed to their values (rad or m); joints off the chain are held
    /// at 0 unless locked.
    ///
    /// Raises ``RobotError`` naming the file, element and value.
    #[staticmethod]
    #[pyo3(signature = (path, ee, lock=None))]
    fn from_urdf(path: PathBuf, ee: &str, lock: Option<&Bound<'_, PyDict>>) -> PyResult<Model> {
        guard(|| {
            let mut options = LoadOptions::new(ee);
            if let Some(l) = lock {
                for (k, v) in l.iter() {
                    let name: String = k.extract()?;
                    let value: f64 = v.extract().map_err(|_| {
                        PyValueError::new_err(format!("`lock[{name:?}]`: expected a number"))
                    })?;
                    options = options.lock(name, value);
                }
            }
            let inner = DynModel::load(&path, &options).map_err(dyn_error)?;
            Ok(Model { inner })
        })
    }

    /// Number of joints of the chain.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The robot's name (the URDF's ``<robot name>``).
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The joint names, base to tip (the order of every joint vector).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    /// The end-effector frame.
    #[getter]
    fn ee_frame(&self) -> String {
        self.inner.ee_frame_name().to_string()
    }

    /// The URDF's joint limits as a dict of arrays of shape ``(dof,)``:
    /// ``lower`` and ``upper`` (rad or m; ``-inf``/``inf`` for a continuous
    /// joint), ``velocity`` (rad/s or m/s) and ``effort`` (N·m or N;
    /// ``inf`` where not given).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.inner.limits();
        let d = PyDict::new(py);
        d.set_item("lower", PyArray1::from_iter(py, l.iter().map(|x| x.lower)))?;
        d.set_item("upper", PyArray1::from_iter(py, l.iter().map(|x| x.upper)))?;
        d.set_item(
            "velocity",
            PyArray1::from_iter(py, l.iter().map(|x| x.velocity)),
        )?;
        d.set_item(
            "effort",
            PyArray1::from_iter(py, l.iter().map(|x| x.effort)),
        )?;
        Ok(d)
    }

    /// Joint-space inertia ``M(q)`` (CRBA), shape ``(dof, dof)``, kg·m²
    /// (kg for prismatic joints).
    #[pyo3(signature = (q, out=None))]
    fn mass_matrix<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q)], &[n, n], out, |m, x, o| {
            m.mass_matrix(x[0], o)
        })
    }

    /// Gravity torque ``g(q)``, shape ``(dof,)``, N·m.
    #[pyo3(signature = (q, out=None))]
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q)], &[n], out, |m, x, o| m.gravity(x[0], o))
    }

    /// Nonlinear effects ``C(q, q̇) q̇ + g(q)``, shape ``(dof,)``, N·m.
    #[pyo3(signature = (q, qd, out=None))]
    fn nle<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q), ("qd", qd)], &[n], out, |m, x, o| {
            m.nle(x[0], x[1], o)
        })
    }

    /// The Christoffel-symbol Coriolis matrix ``C(q, q̇)`` (``Ṁ − 2C``
    /// skew-symmetric), shape ``(dof, dof)``, N·m·s.
    #[pyo3(signature = (q, qd, out=None))]
    fn coriolis<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q), ("qd", qd)], &[n, n], out, |m, x, o| {
            m.coriolis(x[0], x[1], o)
        })
    }

    /// Inverse dynamics ``τ = M q̈ + C q̇ + g`` (RNEA), shape ``(dof,)``,
    /// N·m.
    #[pyo3(signature = (q, qd, qdd, out=None))]
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(
            py,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            &[n],
            out,
            |m, x, o| m.rnea(x[0], x[1], x[2], o),
        )
    }

    /// Forward dynamics ``q̈ = M⁻¹ (τ − C q̇ − g)``, shape ``(dof,)``,
    /// rad/s². Raises ``SingularError`` where ``M`` is not positive definite.
    #[pyo3(signature = (q, qd, tau, out=None))]
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(
            py,
            &[("q", q), ("qd", qd), ("tau", tau)],
            &[n],
            out,
            |m, x, o| m.aba(x[0], x[1], x[2], o),
        )
    }

    /// End-effector placement in the world frame: ``(position, rotation)``
    /// with ``position`` of shape ``(3,)`` (m) and ``rotation`` of shape
    /// ``(3, 3)`` (columns: the end-effector axes in world coordinates); for
    /// a batch, shapes ``(n, 3)`` and ``(n, 3, 3)``.
    fn ee_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let both = self.eval(py, &[("q", q)], &[12], None, |m, x, o| {
            let (p, r) = o.split_at_mut(3);
            m.ee_pose(x[0], p, r)
        })?;
        guard(|| {
            let a = array(&both, "pose")?;
            let v = values(&a);
            let rows = v.len() / 12;
            let mut p = Vec::with_capacity(3 * rows);
            let mut r = Vec::with_capacity(9 * rows);
            for k in 0..rows {
                p.extend_from_slice(&v[12 * k..12 * k + 3]);
                r.extend_from_slice(&v[12 * k + 3..12 * k + 12]);
            }
            if a.shape().len() == 1 {
                Ok((new_array(py, &[3], p)?, new_array(py, &[3, 3], r)?))
            } else {
                Ok((
                    new_array(py, &[rows, 3], p)?,
                    new_array(py, &[rows, 3, 3], r)?,
                ))
            }
        })
    }

    /// End-effector Jacobian ``J(q)`` of (5), ``ẋ = J q̇``: LOCAL_WORLD_ALIGNED
    /// (the velocity of the end-effector origin in world axes), rows
    /// ``[linear; angular]`` (m/s, rad/s per joint velocity), shape
    /// ``(6, dof)``.
    #[pyo3(signature = (q, out=None))]
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q)], &[6, n], out, |m, x, o| m.jacobian(x[0], o))
    }

    /// ``J̇ q̇`` of (6), the end-effector acceleration at ``q̈ = 0``
    /// (LOCAL_WORLD_ALIGNED, ``[m/s²; rad/s²]``), shape ``(6,)``.
    #[pyo3(signature = (q, qd, out=None))]
    fn jdot_qd<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.eval(py, &[("q", q), ("qd", qd)], &[6], out, |m, x, o| {
            m.jdot_qd(x[0], x[1], o)
        })
    }

    /// Operational-space inertia ``Λ = (J M⁻¹ Jᵀ)⁻¹`` of (12) with the
    /// rigid-body ``M``, shape ``(6, 6)`` (kg, kg·m, kg·m²). Raises
    /// ``SingularError`` where ``J`` has lost rank.
    #[pyo3(signature = (q, out=None))]
    fn op_space_inertia<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.eval(py, &[("q", q)], &[6, 6], out, |m, x, o| {
            m.op_space_inertia(x[0], o)
        })
    }

    /// The static null-space projector ``N1 = I − J⁺ J`` of (15), shape
    /// ``(dof, dof)``.
    #[pyo3(signature = (q, out=None))]
    fn n1<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q)], &[n, n], out, |m, x, o| m.n1(x[0], o))
    }

    /// The dynamically consistent projector ``N3 = I − Jᵀ Λ J M⁻¹`` of (18)
    /// with the rigid-body ``M``, shape ``(dof, dof)``. Raises
    /// ``SingularError`` where ``J`` has lost rank.
    #[pyo3(signature = (q, out=None))]
    fn n3<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.dof();
        self.eval(py, &[("q", q)], &[n, n], out, |m, x, o| m.n3(x[0], o))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name={:?}, dof={}, ee={:?})",
            self.inner.name(),
            self.inner.dof(),
            self.inner.ee_frame_name()
        )
    }
}
