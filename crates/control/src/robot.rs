//! The robot: its rigid-body model, its flexible-joint and drive parameters
//! in one type ([`RobotParams`]), the reduced inertia of the singular
//! perturbation model (4) ([`reduced_inertia`]), and the robot file that
//! holds them.
//!
//! A robot file is TOML beside its URDF (see `robots/lwr/lwr.toml`):
//!
//! ```toml
//! name = "lwr"
//! urdf = "lwr.urdf"          # relative to this file
//! ee_frame = "lwr_tcp"
//! [initial]
//! q_deg = [0, -30, 0, 90, 0, -60, 0]
//! [joints]                   # one value per joint, base to tip
//! motor_inertia = [...]      # B, link side, kg m^2
//! stiffness = [...]          # K, N m/rad
//! damping = [...]            # D, N m s/rad
//! coulomb = [...]            # motor-side Coulomb friction, N m
//! viscous = [...]            # motor-side viscous friction, N m s/rad
//! friction_smoothing = 0.01  # ε of tanh(θ̇/ε), rad/s
//! tau_max = [...]            # N m
//! velocity_max_deg = [...]   # deg/s
//! [torque_loop]
//! k_t = [...]                # dimensionless
//! k_s = [...]                # s
//! friction_compensation = "none"   # or "feedforward", "observer" (crate::friction)
//! feedforward_smoothing = 0.05     # ε_ff of the feed-forward, rad/s (default: friction_smoothing)
//! observer_gain = 200.0            # L, 1/s (needed for "observer")
//! observer_inertia = [...]         # B_n, kg m^2 (default: motor_inertia)
//! ```
//!
//! The observer must satisfy its passivity condition `L (B − B_n) ≤ F_v`
//! per joint (see [`crate::friction`]); a file that violates it is refused.
//!
//! The plant of the simulator, the controllers' `M̄` and the closed-loop
//! analysis all read these parameters from here; a controller configuration
//! may override `B` and `K_T` explicitly (`[reduced_inertia]`).

use std::path::{Path, PathBuf};

use impedance_rbd::Model;
use impedance_urdf::{load_chain, LoadOptions};
use nalgebra::{SMatrix, SVector};
use serde::Deserialize;
use thiserror::Error;

use crate::friction::{FrictionCompensation, FrictionCompensationParams};
use crate::torque::JointTorqueController;

/// A robot file that cannot be read or is not acceptable; every variant
/// names the file, and where it applies the key.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        message: String,
    },
    /// The TOML does not parse or does not match the schema (unknown key,
    /// wrong type); the message carries the line and the key.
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
        /// Dotted key, e.g. `joints.stiffness[2]`.
        key: String,
        /// Why it is rejected.
        message: String,
    },
    /// The URDF named by the robot file could not be loaded.
    #[error("{0}")]
    Urdf(String),
}

impl RobotError {
    /// The dotted key the error is about (`joints.stiffness[2]`), where it
    /// names one.
    pub fn key(&self) -> Option<String> {
        match self {
            RobotError::Invalid { key, .. } => Some(key.clone()),
            RobotError::Toml { message, .. } => crate::config::toml_error_key(message),
            RobotError::Io { .. } | RobotError::Urdf(_) => None,
        }
    }

    /// The file the error is about, where it names one.
    pub fn file(&self) -> Option<&str> {
        match self {
            RobotError::Io { path: file, .. }
            | RobotError::Toml { file, .. }
            | RobotError::Invalid { file, .. } => Some(file),
            RobotError::Urdf(_) => None,
        }
    }

    /// A [`RobotError::Invalid`] for `file`, `key`.
    pub fn invalid(file: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        RobotError::Invalid {
            file: file.to_string(),
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Flexible-joint and drive parameters of an `N`-joint robot, all diagonal,
/// link-side units (after the gear): the plant (1)–(2) with joint damping
/// and motor friction, the joint torque loop (3) and the drive limits.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotParams<const N: usize> {
    /// Reflected motor inertia `B`, kg·m².
    pub b: SVector<f64, N>,
    /// Joint stiffness `K`, N·m/rad.
    pub k: SVector<f64, N>,
    /// Joint damping `D`, N·m·s/rad (acts on `θ̇ − q̇`).
    pub d: SVector<f64, N>,
    /// Motor-side Coulomb friction level, N·m.
    pub coulomb: SVector<f64, N>,
    /// Motor-side viscous friction, N·m·s/rad.
    pub viscous: SVector<f64, N>,
    /// Velocity scale `ε` of the smoothed sign `tanh(θ̇/ε)`, rad/s.
    pub friction_eps: f64,
    /// Torque-loop gain `K_T` of (3), dimensionless.
    pub k_t: SVector<f64, N>,
    /// Torque-derivative gain `K_S` of (3), s.
    pub k_s: SVector<f64, N>,
    /// Torque rating, used as the saturation of `τ_m`, N·m.
    pub tau_max: SVector<f64, N>,
    /// Joint velocity limit, rad/s (reported, not enforced).
    pub qd_max: SVector<f64, N>,
    /// Friction compensation of the torque loop (`[torque_loop]`).
    pub compensation: FrictionCompensationParams<N>,
}

impl<const N: usize> RobotParams<N> {
    /// The joint torque loop (3) with these gains and the robot file's
    /// friction compensation.
    pub fn torque_loop(&self) -> JointTorqueController<N> {
        JointTorqueController::with_compensation(self.k_t, self.k_s, self.compensation.clone())
    }

    /// Motor friction `τ_f = viscous·θ̇ + coulomb·tanh(θ̇/ε)` (N·m) and its
    /// slope `∂τ_f/∂θ̇` (N·m·s/rad) for joint `i` at the motor velocity
    /// `theta_dot` (rad/s).
    #[inline]
    pub fn friction(&self, i: usize, theta_dot: f64) -> (f64, f64) {
        let th = (theta_dot / self.friction_eps).tanh();
        (
            self.viscous[i] * theta_dot + self.coulomb[i] * th,
            self.viscous[i] + self.coulomb[i] * (1.0 - th * th) / self.friction_eps,
        )
    }

    /// The motor inertia the links feel under the torque loop (3),
    /// `(I + K_T)⁻¹ B` (diagonal, kg·m²): the term that (4) adds to `M`.
    #[inline]
    pub fn reduced_motor_inertia(&self) -> SVector<f64, N> {
        reduced_motor_inertia(&self.b, &self.k_t)
    }
}

/// The motor inertia the links feel under the torque loop (3) of (4),
/// `(I + K_T)⁻¹ B`, from the reflected motor inertias `b` (kg·m²) and the
/// torque gains `k_t` (dimensionless); diagonal, kg·m².
#[inline]
pub fn reduced_motor_inertia<const N: usize>(
    b: &SVector<f64, N>,
    k_t: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| b[i] / (1.0 + k_t[i]))
}

/// The reduced inertia of the singular perturbation model (4),
/// `M̄ = M + (I + K_T)⁻¹ B`, in place: `m` holds the joint-space inertia `M`
/// (N×N, kg·m², from `crba`) and `b_reduced` the diagonal `(I + K_T)⁻¹ B`
/// ([`RobotParams::reduced_motor_inertia`]; `B` itself for motors rigidly
/// coupled to the links, `K_T = 0`), kg·m². The controllers, the plant's
/// rigid and reduced modes and the closed-loop analysis all form `M̄` here.
#[inline]
pub fn reduced_inertia<const N: usize>(m: &mut SMatrix<f64, N, N>, b_reduced: &SVector<f64, N>) {
    for i in 0..N {
        m[(i, i)] += b_reduced[i];
    }
}

/// A robot loaded from its robot file.
#[derive(Clone, Debug)]
pub struct Robot<const N: usize> {
    /// Robot name.
    pub name: String,
    /// The robot file.
    pub file: PathBuf,
    /// The URDF it names.
    pub urdf: PathBuf,
    /// Rigid-body model of the links, end effector = [`Robot::ee_frame`].
    pub model: Model<N>,
    /// Name of the end-effector frame.
    pub ee_frame: String,
    /// Flexible-joint and drive parameters.
    pub params: RobotParams<N>,
    /// Default initial configuration, rad.
    pub q0: SVector<f64, N>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    urdf: String,
    ee_frame: String,
    // Free text for the reader of the file.
    #[serde(default, rename = "description")]
    _description: Option<String>,
    initial: InitialSection,
    joints: JointsSection,
    torque_loop: TorqueLoopSection,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InitialSection {
    q_deg: Option<Vec<f64>>,
    q: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointsSection {
    motor_inertia: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    coulomb: Vec<f64>,
    viscous: Vec<f64>,
    friction_smoothing: f64,
    tau_max: Vec<f64>,
    velocity_max_deg: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TorqueLoopSection {
    k_t: Vec<f64>,
    k_s: Vec<f64>,
    #[serde(default)]
    friction_compensation: FrictionCompensation,
    feedforward_smoothing: Option<f64>,
    observer_gain: Option<f64>,
    observer_inertia: Option<Vec<f64>>,
}

fn read_robot_file(path: &Path) -> Result<RobotFile, RobotError> {
    let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    toml::from_str(&text).map_err(|e| RobotError::Toml {
        file: path.display().to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// A vector of `N` finite values from a list, or an error naming `file`
/// and `key` (and the index of a non-finite entry).
///
/// # Errors
/// [`RobotError::Invalid`] for a wrong length or a non-finite value.
pub fn joint_vector<const N: usize>(
    file: &str,
    key: &str,
    v: &[f64],
) -> Result<SVector<f64, N>, RobotError> {
    if v.len() != N {
        return Err(RobotError::invalid(
            file,
            key,
            format!("expected {N} values (one per joint), found {}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(RobotError::invalid(
            file,
            format!("{key}[{i}]"),
            "not a finite number",
        ));
    }
    Ok(SVector::from_column_slice(v))
}

fn nonneg<const N: usize>(
    file: &str,
    key: &str,
    v: &[f64],
    strictly: bool,
) -> Result<SVector<f64, N>, RobotError> {
    let x = joint_vector::<N>(file, key, v)?;
    for i in 0..N {
        if x[i] < 0.0 || (strictly && x[i] == 0.0) {
            let what = if strictly { "positive" } else { "non-negative" };
            return Err(RobotError::invalid(
                file,
                format!("{key}[{i}]"),
                format!("must be {what}, found {}", x[i]),
            ));
        }
    }
    Ok(x)
}

/// Number of joints a robot file describes (the length of
/// `joints.motor_inertia`), to pick the model size before loading.
///
/// # Errors
/// The file cannot be read or parsed.
pub fn robot_dof(path: &Path) -> Result<usize, RobotError> {
    Ok(read_robot_file(path)?.joints.motor_inertia.len())
}

impl<const N: usize> RobotParams<N> {
    fn from_sections(
        file: &str,
        j: &JointsSection,
        t: &TorqueLoopSection,
    ) -> Result<Self, RobotError> {
        if !(j.friction_smoothing.is_finite() && j.friction_smoothing > 0.0) {
            return Err(RobotError::invalid(
                file,
                "joints.friction_smoothing",
                format!("must be positive, found {}", j.friction_smoothing),
            ));
        }
        let deg = std::f64::consts::PI / 180.0;
        let b = nonneg(file, "joints.motor_inertia", &j.motor_inertia, true)?;
        let coulomb = nonneg(file, "joints.coulomb", &j.coulomb, false)?;
        let viscous = nonneg(file, "joints.viscous", &j.viscous, false)?;
        let compensation = compensation_params(file, j, t, &b, &coulomb, &viscous)?;
        Ok(Self {
            b,
            k: nonneg(file, "joints.stiffness", &j.stiffness, true)?,
            d: nonneg(file, "joints.damping", &j.damping, false)?,
            coulomb,
            viscous,
            friction_eps: j.friction_smoothing,
            k_t: nonneg(file, "torque_loop.k_t", &t.k_t, false)?,
            k_s: nonneg(file, "torque_loop.k_s", &t.k_s, false)?,
            tau_max: nonneg(file, "joints.tau_max", &j.tau_max, true)?,
            qd_max: nonneg::<N>(file, "joints.velocity_max_deg", &j.velocity_max_deg, true)? * deg,
            compensation,
        })
    }
}

/// The friction compensation of `[torque_loop]`: the feed-forward model is
/// the file's `coulomb` and `viscous`, smoothed by `feedforward_smoothing`
/// (default `joints.friction_smoothing`); the observer has the gain
/// `observer_gain` and the nominal inertia `observer_inertia` (default
/// `motor_inertia`), checked against the passivity condition
/// `L (B − B_n) ≤ F_v`.
fn compensation_params<const N: usize>(
    file: &str,
    j: &JointsSection,
    t: &TorqueLoopSection,
    b: &SVector<f64, N>,
    coulomb: &SVector<f64, N>,
    viscous: &SVector<f64, N>,
) -> Result<FrictionCompensationParams<N>, RobotError> {
    let smoothing = t.feedforward_smoothing.unwrap_or(j.friction_smoothing);
    if !(smoothing.is_finite() && smoothing > 0.0) {
        return Err(RobotError::invalid(
            file,
            "torque_loop.feedforward_smoothing",
            format!("must be positive, found {smoothing}"),
        ));
    }
    let gain = t.observer_gain.unwrap_or(0.0);
    if !(gain.is_finite() && gain >= 0.0) {
        return Err(RobotError::invalid(
            file,
            "torque_loop.observer_gain",
            format!("must be non-negative (1/s), found {gain}"),
        ));
    }
    if t.friction_compensation == FrictionCompensation::Observer && gain == 0.0 {
        return Err(RobotError::invalid(
            file,
            "torque_loop.observer_gain",
            "friction_compensation = \"observer\" needs a positive observer_gain (1/s)",
        ));
    }
    let nominal_inertia = match &t.observer_inertia {
        Some(v) => nonneg(file, "torque_loop.observer_inertia", v, true)?,
        None => *b,
    };
    let params = FrictionCompensationParams {
        mode: t.friction_compensation,
        coulomb: *coulomb,
        viscous: *viscous,
        smoothing,
        observer_gain: gain,
        nominal_inertia,
    };
    let margin = params.observer_passivity_margin(b, viscous);
    if let Some(i) = (0..N).find(|&i| margin[i] < 0.0) {
        return Err(RobotError::invalid(
            file,
            format!("torque_loop.observer_inertia[{i}]"),
            format!(
                "the observer is not passive: L (B − B_n) = {} × ({} − {}) = {:.3} N m s/rad exceeds the viscous friction F_v = {} (raise B_n to at least B − F_v / L = {:.4} kg m^2 or lower the gain)",
                gain,
                b[i],
                nominal_inertia[i],
                gain * (b[i] - nominal_inertia[i]),
                viscous[i],
                b[i] - viscous[i] / gain
            ),
        ));
    }
    Ok(params)
}

/// Loads a robot file and the URDF it names.
///
/// # Errors
/// A missing file, a schema error, a list of the wrong length, a negative
/// parameter, an unknown end-effector frame or a chain with other than `N`
/// joints; each error names the file and the key.
pub fn load_robot<const N: usize>(path: &Path) -> Result<Robot<N>, RobotError> {
    let f = read_robot_file(path)?;
    let file = path.display().to_string();
    let params = RobotParams::from_sections(&file, &f.joints, &f.torque_loop)?;
    let deg = std::f64::consts::PI / 180.0;
    let q0 = match (&f.initial.q_deg, &f.initial.q) {
        (Some(v), None) => joint_vector::<N>(&file, "initial.q_deg", v)? * deg,
        (None, Some(v)) => joint_vector::<N>(&file, "initial.q", v)?,
        _ => {
            return Err(RobotError::invalid(
                &file,
                "initial",
                "give exactly one of `q_deg` (degrees) and `q` (rad)",
            ))
        }
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let urdf = dir.join(&f.urdf);
    if !urdf.is_file() {
        return Err(RobotError::invalid(
            &file,
            "urdf",
            format!("no such file: {}", urdf.display()),
        ));
    }
    let chain = load_chain(&urdf, &LoadOptions::new(f.ee_frame.clone()))
        .map_err(|e| RobotError::Urdf(format!("{file}: `urdf`: {e}")))?;
    if chain.dof() != N {
        return Err(RobotError::invalid(
            &file,
            "joints",
            format!(
                "the parameter lists have {N} entries but the chain to `{}` in {} has {} joints",
                f.ee_frame,
                urdf.display(),
                chain.dof()
            ),
        ));
    }
    let model = chain
        .into_model::<N>()
        .map_err(|e| RobotError::Urdf(format!("{file}: `urdf`: {e}")))?;
    Ok(Robot {
        name: f.name,
        file: path.to_path_buf(),
        urdf,
        model,
        ee_frame: f.ee_frame,
        params,
        q0,
    })
}
