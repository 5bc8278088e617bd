//! `impedance.Robot` and `impedance.Controller`.

use std::path::PathBuf;

use impedance_control::{DampingDesign, DynController, DynRobot, Projection, MAX_DOF};
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{new_array, read_matrix, read_vector, write_out};
use crate::convert::{parse_table, read_text, source, Source};
use crate::errors::{dyn_error, error, guard, Kind};
use crate::model::Model;

/// A robot file: the URDF it names (the chain to its ``ee_frame``) and
/// the flexible-joint and drive parameters of the plant (1)-(2) and the
/// joint torque loop (3), per joint, base to tip, link-side units.
#[pyclass(module = "impedance", name = "Robot")]
pub struct Robot {
    pub(crate) inner: DynRobot,
}

#[pymethods]
impl Robot {
    /// Loads the robot file ``path`` (TOML; see ``robots/*/*.toml``).
    /// Raises ``RobotError`` naming the file and key.
    #[new]
    fn new(path: PathBuf) -> PyResult<Robot> {
        guard(|| {
            Ok(Robot {
                inner: DynRobot::load(&path).map_err(dyn_error)?,
            })
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The robot file.
    #[getter]
    fn file(&self) -> PathBuf {
        self.inner.file().to_path_buf()
    }

    /// The URDF the robot file names.
    #[getter]
    fn urdf(&self) -> PathBuf {
        self.inner.urdf().to_path_buf()
    }

    /// The start pose of the robot file, rad, shape ``(dof,)``.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.q0())
    }

    /// A new rigid-body ``Model`` of the links (end effector: the robot
    /// file's ``ee_frame``).
    #[getter]
    fn model(&self) -> Model {
        Model {
            inner: self.inner.model(),
        }
    }

    /// The per-joint parameters as a dict of arrays of shape ``(dof,)``:
    /// ``motor_inertia`` (reflected ``B``, kg·m²), ``stiffness`` (``K``,
    /// N·m/rad), ``damping`` (``D`` on ``θ̇ − q̇``, N·m·s/rad), ``coulomb``
    /// (motor-side Coulomb friction, N·m), ``viscous`` (N·m·s/rad),
    /// ``tau_max`` (N·m), ``velocity_max`` (rad/s), ``k_t`` (``K_T`` of (3))
    /// and ``k_s`` (``K_S`` of (3), s); and ``friction_smoothing`` (``ε`` of
    /// ``tanh(θ̇/ε)``, rad/s, a number).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in DynRobot::JOINT_PARAMETERS {
            if let Some(v) = self.inner.joint_parameter(name) {
                d.set_item(name, PyArray1::from_slice(py, v))?;
            }
        }
        d.set_item("friction_smoothing", self.inner.friction_smoothing())?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, file={:?})",
            self.inner.name(),
            self.inner.dof(),
            self.inner.file().display().to_string()
        )
    }
}

/// The configuration table of `config` (a path, TOML text or a dict).
fn config_table(config: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let table = match source(config, "config")? {
        Source::Table(t) => t,
        Source::Text(s) => parse_table(&s, "<config>", Kind::Config)?,
        Source::File(p) => {
            let text = read_text(&p, Kind::Config)?;
            parse_table(&text, &p.display().to_string(), Kind::Config)?
        }
    };
    Ok(toml::Value::Table(table))
}

/// A value of a configuration enum (`"n3"`, `"factorization"`) by its
/// TOML name.
fn named<T: serde::de::DeserializeOwned>(value: &str, key: &str) -> PyResult<T> {
    toml::Value::String(value.to_string())
        .try_into()
        .map_err(|e: toml::de::Error| {
            error(
                Kind::Config,
                format!("`{key}` = {value:?}: {}", e.to_string().trim_end()),
                Some(key.to_string()),
                None,
            )
        })
}

/// The Cartesian impedance controller (or the gravity PD) of a
/// configuration, for a ``Robot`` (its ``M``, ``B`` and ``K_T``, with the
/// joint torque loop (3) in place, so the controller shapes ``M̄ = M +
/// (I + K_T)⁻¹ B`` of (4)) or a ``Model`` alone (``M̄ = M``, unless the
/// configuration's ``[reduced_inertia]`` gives ``B`` and ``K_T``).
///
/// ``config`` is a TOML file path, TOML text or a dict with the same keys
/// (``law``, ``projection``, ``[stiffness]``, ``[damping]``,
/// ``[nullspace]``, ...; see ``crates/control/src/config.rs``); ``type =
/// "gravity_pd"`` selects the gravity PD. A key the controller does not
/// know or a value it refuses raises ``ConfigError`` with the key.
///
/// The setpoint starts at the end-effector pose of the robot's start pose
/// (a ``Model``: ``q = 0``); ``hold(q)`` and ``set_setpoint`` move it.
#[pyclass(module = "impedance", name = "Controller")]
pub struct Controller {
    inner: DynController,
    names: Vec<String>,
    values: Vec<f64>,
}

#[pymethods]
impl Controller {
    #[new]
    fn new(model: &Bound<'_, PyAny>, config: &Bound<'_, PyAny>) -> PyResult<Controller> {
        guard(|| {
            let table = config_table(config)?;
            let inner = if let Ok(r) = model.cast::<Robot>() {
                DynController::for_robot(&r.borrow().inner, &table)
            } else if let Ok(m) = model.cast::<Model>() {
                DynController::for_model(&m.borrow().inner, &table)
            } else {
                return Err(PyTypeError::new_err(
                    "`model`: expected an impedance.Robot or an impedance.Model",
                ));
            }
            .map_err(dyn_error)?;
            let names = inner.diagnostic_names();
            let values = vec![0.0; names.len()];
            Ok(Controller {
                inner,
                names,
                values,
            })
        })
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// ``"impedance"`` or ``"gravity_pd"``.
    #[getter]
    fn r#type(&self) -> &'static str {
        self.inner.type_name()
    }

    /// The controller period (the configuration's ``period``, default
    /// 0.001), s: the time step of ``update`` calls without ``t``.
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    /// One control cycle: the desired joint torque ``τ_d`` (N·m), shape
    /// ``(dof,)``, for the joint torque loop (3).
    ///
    /// The passive impedance law (19)-(20): ``τ_d = Jᵀ F + C q̇ + g +
    /// N τ_N`` with ``F = Λ a_d − K_d e − D_d ṽ + C̄ ṽ`` (``e``: the pose
    /// error of the end effector against the setpoint, ``[m; rad]``;
    /// ``ṽ``: the twist error, ``[m/s; rad/s]``; ``Λ`` of (12) with ``M̄`` of
    /// (4); ``D_d`` by the configured design, (27) or (28)), the null-space
    /// torque ``τ_N`` of (14) projected by N1 (15), N2 (17) or N3 (18), and
    /// the configured limits. Twists and wrenches are ``[linear; angular]``
    /// in world axes at the end-effector origin (LOCAL_WORLD_ALIGNED).
    ///
    /// Args:
    ///     q: joint positions, rad, shape ``(dof,)``.
    ///     qd: joint velocities, rad/s, shape ``(dof,)``.
    ///     tau: measured joint torques, N·m (default zeros; the impedance
    ///         controller and the gravity PD do not use them).
    ///     wrench: measured external end-effector wrench ``[N; N·m]``,
    ///         world axes, shape ``(6,)``, or None.
    ///     t: time stamp, s; the period is the time since the last cycle.
    ///         Default: the last time stamp plus ``period``.
    ///     out: a float64 array of shape ``(dof,)`` to write ``τ_d`` into
    ///         (and return) instead of a new array.
    ///
    /// A non-finite input gives gravity compensation, flagged in
    /// ``diagnostics["fallback"]``; never a NaN torque.
    #[pyo3(signature = (q, qd, tau=None, wrench=None, t=None, out=None))]
    #[allow(clippy::too_many_arguments)] // the measured signals of one cycle
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
        wrench: Option<&Bound<'py, PyAny>>,
        t: Option<f64>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let n = self.inner.dof();
            let (mut qb, mut qdb, mut taub) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
            let mut wb = [0.0; 6];
            read_vector(q, "q", &mut qb[..n])?;
            read_vector(qd, "qd", &mut qdb[..n])?;
            if let Some(x) = tau {
                read_vector(x, "tau", &mut taub[..n])?;
            }
            if let Some(x) = wrench {
                read_vector(x, "wrench", &mut wb)?;
            }
            let mut tau_d = [0.0; MAX_DOF];
            self.inner
                .update_stamped(
                    t,
                    &qb[..n],
                    &qdb[..n],
                    tau.map(|_| &taub[..n]),
                    wrench.map(|_| &wb[..]),
                    &mut tau_d[..n],
                )
                .map_err(dyn_error)?;
            match out {
                Some(o) => {
                    write_out(o, &[n], &tau_d[..n])?;
                    Ok(o.clone())
                }
                None => Ok(PyArray1::from_slice(py, &tau_d[..n]).into_any()),
            }
        })
    }

    /// Forgets the run-time state (filters, blends, the last time stamp) and
    /// prepares the first cycle at ``q`` (rad) and ``qd`` (rad/s, default
    /// zeros). The setpoint is kept: ``hold(q)`` moves it to the pose at
    /// ``q``.
    #[pyo3(signature = (q, qd=None))]
    fn reset(&mut self, q: &Bound<'_, PyAny>, qd: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        guard(|| {
            let n = self.inner.dof();
            let (mut qb, mut qdb) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
            read_vector(q, "q", &mut qb[..n])?;
            if let Some(x) = qd {
                read_vector(x, "qd", &mut qdb[..n])?;
            }
            self.inner.reset(&qb[..n], &qdb[..n]).map_err(dyn_error)
        })
    }

    /// Sets the setpoint to the end-effector pose (world frame) at ``q``
    /// (rad), at rest.
    fn hold(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let n = self.inner.dof();
            let mut qb = [0.0; MAX_DOF];
            read_vector(q, "q", &mut qb[..n])?;
            self.inner.hold(&qb[..n]).map_err(dyn_error)
        })
    }

    /// The setpoint: ``position`` (3, m) and ``rotation`` (3×3, the
    /// desired end-effector axes in world coordinates), and optionally its
    /// ``twist`` and ``acceleration`` (6 each, ``[linear; angular]``, world
    /// axes; default zero). The ``[smoothing] setpoint`` time constant
    /// filters the change.
    #[pyo3(signature = (position, rotation, twist=None, acceleration=None))]
    fn set_setpoint(
        &mut self,
        position: &Bound<'_, PyAny>,
        rotation: &Bound<'_, PyAny>,
        twist: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        guard(|| {
            let (mut p, mut r, mut v, mut a) = ([0.0; 3], [0.0; 9], [0.0; 6], [0.0; 6]);
            read_vector(position, "position", &mut p)?;
            read_matrix(rotation, "rotation", 3, 3, &mut r)?;
            if let Some(x) = twist {
                read_vector(x, "twist", &mut v)?;
            }
            if let Some(x) = acceleration {
                read_vector(x, "acceleration", &mut a)?;
            }
            self.inner
                .set_setpoint(&p, &r, twist.map(|_| &v[..]), acceleration.map(|_| &a[..]))
                .map_err(dyn_error)
        })
    }

    /// The setpoint pose ``(position, rotation)``: shapes ``(3,)`` (m) and
    /// ``(3, 3)``, world frame.
    #[getter]
    fn setpoint<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (p, r) = self.inner.setpoint();
        Ok((
            new_array(py, &[3], p.to_vec())?,
            new_array(py, &[3, 3], r.to_vec())?,
        ))
    }

    /// New Cartesian stiffness ``K_d``: a symmetric positive definite
    /// ``(6, 6)`` matrix (N/m, N·m/rad; N/rad and N·m/m off the diagonal
    /// blocks) or its diagonal ``(6,)`` ``[x, y, z, rx, ry, rz]``. Approached
    /// with the ``[smoothing] stiffness`` time constant; the damping follows
    /// from the design.
    fn set_stiffness(&mut self, k: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let mut m = [0.0; 36];
            let mut d = [0.0; 6];
            if read_vector(k, "k", &mut d).is_ok() {
                for i in 0..6 {
                    m[7 * i] = d[i];
                }
            } else {
                read_matrix(k, "k", 6, 6, &mut m).map_err(|_| {
                    PyValueError::new_err("`k`: expected shape (6, 6) or (6,)".to_string())
                })?;
            }
            self.inner.set_stiffness(&m).map_err(dyn_error)
        })
    }

    /// A new damping design (``"constant"``, ``"factorization"`` (27) or
    /// ``"double_diagonalization"`` (28)) and/or damping ratios ``xi``
    /// (6: x, y, z, roll, pitch, yaw), the ratios approached like the
    /// stiffness. A ratio outside the design's range raises ``ConfigError``
    /// with key ``damping.xi[i]``.
    #[pyo3(signature = (design=None, xi=None))]
    fn set_damping(&mut self, design: Option<&str>, xi: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        guard(|| {
            let design: Option<DampingDesign> = match design {
                Some(d) => Some(named(d, "damping.design")?),
                None => None,
            };
            let mut x = [0.0; 6];
            if let Some(v) = xi {
                read_vector(v, "xi", &mut x)?;
            }
            self.inner
                .set_damping(design, xi.map(|_| &x[..]))
                .map_err(dyn_error)
        })
    }

    /// Switches the null-space projection (``"none"``, ``"n1"`` (15),
    /// ``"n2"`` (17) or ``"n3"`` (18)), blended over ``[nullspace]
    /// switch_time``.
    fn set_projection(&mut self, projection: &str) -> PyResult<()> {
        guard(|| {
            let p: Projection = named(projection, "projection")?;
            self.inner.set_projection(p).map_err(dyn_error)
        })
    }

    /// The diagnostics of the last cycle as a dict, name (with unit) to
    /// value: the pose error, ``σ_min(J)``, the storage function of (21),
    /// the flags of the fallback and the limits, ...
    #[getter]
    fn diagnostics<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            self.inner
                .diagnostics(&mut self.values)
                .map_err(dyn_error)?;
            let d = PyDict::new(py);
            for (k, v) in self.names.iter().zip(&self.values) {
                d.set_item(k, *v)?;
            }
            let flags = self.inner.last_diagnostics();
            d.set_item("fallback", flags.fallback)?;
            Ok(d)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(type={:?}, dof={}, period={})",
            self.inner.type_name(),
            self.inner.dof(),
            self.inner.period()
        )
    }
}
