//! Robot files: the URDF, the end-effector frame, the default initial
//! configuration and the flexible-joint parameters of (1)–(2) and (3).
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
//! ```

use std::path::{Path, PathBuf};

use impedance_control::JointTorqueController;
use impedance_rbd::Model;
use impedance_urdf::{load_chain, LoadOptions};
use nalgebra::SVector;
use serde::Deserialize;

use crate::error::SimError;

/// Flexible-joint parameters of an `N`-joint robot, all diagonal, link-side
/// units (after the gear).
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
}

impl<const N: usize> RobotParams<N> {
    /// The joint torque loop (3) with these gains.
    pub fn torque_loop(&self) -> JointTorqueController<N> {
        JointTorqueController::new(self.k_t, self.k_s)
    }

    /// Motor friction `τ_f = viscous·θ̇ + coulomb·tanh(θ̇/ε)` and its slope
    /// `∂τ_f/∂θ̇` for one joint.
    #[inline]
    pub fn friction(&self, i: usize, theta_dot: f64) -> (f64, f64) {
        let th = (theta_dot / self.friction_eps).tanh();
        (
            self.viscous[i] * theta_dot + self.coulomb[i] * th,
            self.viscous[i] + self.coulomb[i] * (1.0 - th * th) / self.friction_eps,
        )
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
    /// Flexible-joint parameters.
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
    #[serde(default)]
    description: Option<String>,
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
}

/// Reads and parses a TOML file into `T`, naming the file in errors.
pub(crate) fn read_toml<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, &e))?;
    toml::from_str(&text).map_err(|e| SimError::Toml {
        file: path.display().to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// A vector of `N` values from a list, or an error naming `key`.
pub(crate) fn to_vector<const N: usize>(
    file: &str,
    key: &str,
    v: &[f64],
) -> Result<SVector<f64, N>, SimError> {
    if v.len() != N {
        return Err(SimError::invalid(
            file,
            key,
            format!("expected {N} values (one per joint), found {}", v.len()),
        ));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(SimError::invalid(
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
) -> Result<SVector<f64, N>, SimError> {
    let x = to_vector::<N>(file, key, v)?;
    for i in 0..N {
        if x[i] < 0.0 || (strictly && x[i] == 0.0) {
            let what = if strictly { "positive" } else { "non-negative" };
            return Err(SimError::invalid(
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
pub fn robot_dof(path: &Path) -> Result<usize, SimError> {
    let f: RobotFile = read_toml(path)?;
    Ok(f.joints.motor_inertia.len())
}

/// Loads a robot file and the URDF it names.
///
/// # Errors
/// A missing file, a schema error, a list of the wrong length, a negative
/// parameter, an unknown end-effector frame or a chain with other than `N`
/// joints; each error names the file and the key.
pub fn load_robot<const N: usize>(path: &Path) -> Result<Robot<N>, SimError> {
    let f: RobotFile = read_toml(path)?;
    let file = path.display().to_string();
    let _ = &f.description;
    let j = &f.joints;
    if !(j.friction_smoothing.is_finite() && j.friction_smoothing > 0.0) {
        return Err(SimError::invalid(
            &file,
            "joints.friction_smoothing",
            format!("must be positive, found {}", j.friction_smoothing),
        ));
    }
    let deg = std::f64::consts::PI / 180.0;
    let params = RobotParams {
        b: nonneg(&file, "joints.motor_inertia", &j.motor_inertia, true)?,
        k: nonneg(&file, "joints.stiffness", &j.stiffness, true)?,
        d: nonneg(&file, "joints.damping", &j.damping, false)?,
        coulomb: nonneg(&file, "joints.coulomb", &j.coulomb, false)?,
        viscous: nonneg(&file, "joints.viscous", &j.viscous, false)?,
        friction_eps: j.friction_smoothing,
        k_t: nonneg(&file, "torque_loop.k_t", &f.torque_loop.k_t, false)?,
        k_s: nonneg(&file, "torque_loop.k_s", &f.torque_loop.k_s, false)?,
        tau_max: nonneg(&file, "joints.tau_max", &j.tau_max, true)?,
        qd_max: nonneg::<N>(&file, "joints.velocity_max_deg", &j.velocity_max_deg, true)? * deg,
    };
    let q0 = match (&f.initial.q_deg, &f.initial.q) {
        (Some(v), None) => to_vector::<N>(&file, "initial.q_deg", v)? * deg,
        (None, Some(v)) => to_vector::<N>(&file, "initial.q", v)?,
        _ => {
            return Err(SimError::invalid(
                &file,
                "initial",
                "give exactly one of `q_deg` (degrees) and `q` (rad)",
            ))
        }
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let urdf = dir.join(&f.urdf);
    if !urdf.is_file() {
        return Err(SimError::invalid(
            &file,
            "urdf",
            format!("no such file: {}", urdf.display()),
        ));
    }
    let chain = load_chain(&urdf, &LoadOptions::new(f.ee_frame.clone()))
        .map_err(|e| SimError::Urdf(format!("{file}: `urdf`: {e}")))?;
    if chain.dof() != N {
        return Err(SimError::invalid(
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
        .map_err(|e| SimError::Urdf(format!("{file}: `urdf`: {e}")))?;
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
