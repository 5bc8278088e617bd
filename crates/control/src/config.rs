//! Controller configuration, read from TOML (`deny_unknown_fields`), checked
//! against the robot into [`Settings`].
//!
//! ```toml
//! law = "passive"              # passive | inertia_shaping | basic
//! projection = "n3"            # n1 | n2 | n3 | none
//! orientation = "quaternion"   # quaternion | roll_pitch_yaw
//! period = 0.001               # s, the Cartesian cycle
//!
//! [stiffness]
//! translational = [4000, 4000, 4000]   # N/m, world axes
//! rotational = [300, 300, 300]         # N·m/rad
//! # matrix = [[...6...], ...]          # or a full 6×6 SPD K_d instead
//!
//! [damping]
//! design = "double_diagonalization"    # constant | factorization | double_diagonalization
//! xi = [0.3, 1.0, 0.3, 0.7, 0.7, 0.7]  # or one number for all axes
//! # masses = [...]                     # constant design: kg, kg·m² (default: diag Λ at start)
//!
//! [nullspace]
//! stiffness = 50.0                     # K_N, N·m/rad (number or one per joint)
//! damping = -3.5                       # D_N, N·m·s/rad (may be negative)
//! q_n = [0, 0, 0, 0, 0, 0, 0]          # rad (default 0)
//! switch_time = 0.0                    # s, blend when the projection is switched
//! # amplitude = 1.0                    # rad: with damping < 0, cap the excitation
//!
//! [reduced_inertia]                    # M̄ = M + (I + K_T)⁻¹ B
//! motor_inertia = [3.1, 3.2, 2.01, 1.92, 0.776, 0.391, 0.399]   # B, kg·m²
//! torque_gain = [4, 4, 4, 4, 4, 4, 4]                          # K_T
//!
//! [inertia_shaping]                    # law = "inertia_shaping" only
//! lambda_d = [5, 5, 5, 0.1, 0.1, 0.1]  # desired Λ_d (diagonal), kg, kg·m²
//!
//! [limits]
//! torque = [176, 176, 100, 100, 100, 38, 38]   # |τ_d| ≤, N·m
//! torque_rate = 5000.0                         # |dτ_d/dt| ≤, N·m/s
//!
//! [smoothing]                          # first-order time constants, s (0 = off)
//! setpoint = 0.0
//! stiffness = 0.0                      # also ξ and the null-space gains
//!
//! [singularity]
//! sigma = 0.02       # σ₀: Λ is softened where σ_min(J) < σ₀
//! damping = 0.05     # δ²: relative ridge on Λ⁻¹ at σ_min(J) = 0
//! ```

use nalgebra::{Matrix6, SVector, SymmetricEigen, Vector6};
use serde::Deserialize;
use thiserror::Error;

use crate::damping::{DampingDesign, DesignError};
use crate::orientation::OrientationCoordinates;

/// A bad controller configuration: the key and what is wrong with it.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// The TOML does not parse or has an unknown or mistyped key.
    #[error("{source_name}: {message}")]
    Toml {
        /// File (or other source) name.
        source_name: String,
        /// The parser's message, which names the key and line.
        message: String,
    },
    /// A vector of the wrong length.
    #[error("`{key}`: {found} values, {expected} expected")]
    Length {
        /// The key.
        key: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// A NaN or infinite value.
    #[error("`{key}`: non-finite value")]
    NonFinite {
        /// The key.
        key: &'static str,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("`{key}` is not symmetric positive definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveDefinite {
        /// The key.
        key: &'static str,
        /// Smallest eigenvalue of its symmetric part.
        min_eigenvalue: f64,
    },
    /// A damping ratio the design cannot take.
    #[error("`damping.xi[{axis}]` = {value}: the {design} design needs {range}")]
    XiOutOfRange {
        /// Axis 0..6.
        axis: usize,
        /// The value.
        value: f64,
        /// The design.
        design: &'static str,
        /// The allowed range.
        range: &'static str,
    },
    /// Any other invalid value.
    #[error("`{key}`: {reason}")]
    Invalid {
        /// The key.
        key: &'static str,
        /// Why.
        reason: String,
    },
}

impl ConfigError {
    /// The dotted key the error is about (`damping.xi[1]`, `stiffness.zeta`),
    /// where the error names one; a TOML syntax error names none.
    pub fn key(&self) -> Option<String> {
        match self {
            ConfigError::Toml { message, .. } => toml_error_key(message),
            ConfigError::Length { key, .. }
            | ConfigError::NonFinite { key }
            | ConfigError::NotPositiveDefinite { key, .. }
            | ConfigError::Invalid { key, .. } => Some((*key).to_string()),
            ConfigError::XiOutOfRange { axis, .. } => Some(format!("damping.xi[{axis}]")),
        }
    }
}

/// The key a TOML deserialisation message names: the table path of its
/// ``in `a.b` `` line, followed by the field of an ``unknown field `x` `` or
/// ``missing field `x` `` (`a.b.x`); the field alone where the message has
/// no path (text parsed with its line numbers). `None` for a message that
/// names no key (a syntax error).
pub fn toml_error_key(message: &str) -> Option<String> {
    fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
        let rest = &message[message.find(prefix)? + prefix.len()..];
        Some(&rest[..rest.find('`')?])
    }
    let path = message
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("in `").and_then(|r| r.strip_suffix('`')));
    let field = quoted_after(message, "unknown field `")
        .or_else(|| quoted_after(message, "missing field `"));
    match (path, field) {
        (Some(p), Some(f)) if !p.is_empty() => Some(format!("{p}.{f}")),
        (_, Some(f)) => Some(f.to_string()),
        (Some(p), None) if !p.is_empty() => Some(p.to_string()),
        _ => None,
    }
}

impl From<DesignError> for ConfigError {
    /// A design's refusal as a configuration error: a ξ out of the design's
    /// range names `damping.xi[axis]`; anything else names `damping`.
    fn from(e: DesignError) -> Self {
        match e {
            DesignError::XiOutOfRange {
                axis,
                value,
                design,
                range,
            } => ConfigError::XiOutOfRange {
                axis,
                value,
                design,
                range,
            },
            other => ConfigError::Invalid {
                key: "damping",
                reason: other.to_string(),
            },
        }
    }
}

/// The Cartesian control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CartesianLaw {
    /// (19)–(20): `F = Λẍ_d − D ė − K e − C̄ ė − Λ J̇ q̇`, `C̄ = ½ Λ̇`; passive.
    #[default]
    Passive,
    /// (13)/(10): realises `Λ_d ë + D ė + K e = F_ext` with a measured `F_ext`.
    InertiaShaping,
    /// `τ = Jᵀ(−K e − D ė) + C q̇ + g`, the common baseline.
    Basic,
}

impl CartesianLaw {
    /// Every law, in the order of their diagnostic codes.
    pub const ALL: [CartesianLaw; 3] = [
        CartesianLaw::Passive,
        CartesianLaw::InertiaShaping,
        CartesianLaw::Basic,
    ];

    /// The code of the law in logs: its position in [`CartesianLaw::ALL`].
    pub fn code(&self) -> f64 {
        Self::ALL
            .iter()
            .position(|l| l == self)
            .unwrap_or(usize::MAX) as f64
    }

    /// Name as in configs and diagnostics.
    pub fn name(&self) -> &'static str {
        match self {
            CartesianLaw::Passive => "passive",
            CartesianLaw::InertiaShaping => "inertia_shaping",
            CartesianLaw::Basic => "basic",
        }
    }
}

/// The null-space projection of the joint-space stiffness torque (14).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    /// No null-space torque.
    None,
    /// (15) `N1 = VᵀV = I − J⁺J`, static.
    N1,
    /// (17) `N2 = M̄ VᵀV`, dynamically consistent, scaled by `M̄`.
    N2,
    /// (18) `N3 = I − Jᵀ Λ J M̄⁻¹`, Khatib's dynamically consistent projector.
    #[default]
    N3,
}

impl Projection {
    /// Every projection, in the order of their diagnostic codes.
    pub const ALL: [Projection; 4] = [
        Projection::None,
        Projection::N1,
        Projection::N2,
        Projection::N3,
    ];

    /// The code of the projection in logs: its position in
    /// [`Projection::ALL`] (0 = none, 1 = N1, 2 = N2, 3 = N3).
    pub fn code(&self) -> f64 {
        Self::ALL
            .iter()
            .position(|p| p == self)
            .unwrap_or(usize::MAX) as f64
    }

    /// Name as in configs and diagnostics.
    pub fn name(&self) -> &'static str {
        match self {
            Projection::None => "none",
            Projection::N1 => "N1",
            Projection::N2 => "N2",
            Projection::N3 => "N3",
        }
    }
}

/// A number for every element, or one value each.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ScalarOrVector {
    /// The same value everywhere.
    Scalar(f64),
    /// One value per element.
    Vector(Vec<f64>),
}

impl ScalarOrVector {
    pub(crate) fn resolve<const M: usize>(
        &self,
        key: &'static str,
    ) -> Result<SVector<f64, M>, ConfigError> {
        let v = match self {
            ScalarOrVector::Scalar(s) => SVector::<f64, M>::repeat(*s),
            ScalarOrVector::Vector(v) => {
                if v.len() != M {
                    return Err(ConfigError::Length {
                        key,
                        expected: M,
                        found: v.len(),
                    });
                }
                SVector::<f64, M>::from_column_slice(v)
            }
        };
        if v.iter().any(|x| !x.is_finite()) {
            return Err(ConfigError::NonFinite { key });
        }
        Ok(v)
    }
}

/// `[stiffness]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StiffnessConfig {
    /// Translational stiffness per world axis, N/m.
    pub translational: Option<ScalarOrVector>,
    /// Rotational stiffness per world axis, N·m/rad.
    pub rotational: Option<ScalarOrVector>,
    /// A full 6×6 `K_d` instead (row-major).
    pub matrix: Option<Vec<Vec<f64>>>,
}

/// `[damping]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingConfig {
    /// The design.
    #[serde(default)]
    pub design: DampingDesign,
    /// Damping ratios per axis (x, y, z, roll, pitch, yaw).
    #[serde(default = "default_xi")]
    pub xi: ScalarOrVector,
    /// Fixed masses of the constant design.
    pub masses: Option<Vec<f64>>,
}

fn default_xi() -> ScalarOrVector {
    ScalarOrVector::Scalar(0.7)
}

impl Default for DampingConfig {
    fn default() -> Self {
        Self {
            design: DampingDesign::default(),
            xi: default_xi(),
            masses: None,
        }
    }
}

/// `[nullspace]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct NullspaceConfig {
    /// `K_N`, N·m/rad.
    pub stiffness: Option<ScalarOrVector>,
    /// `D_N`, N·m·s/rad; may be negative.
    pub damping: Option<ScalarOrVector>,
    /// `q_N`, rad.
    pub q_n: Option<Vec<f64>>,
    /// Blend time when the projection is switched, s.
    pub switch_time: Option<f64>,
    /// Excitation limiter: with a negative `damping`, the amplitude (rad)
    /// of `‖V (q − q_N)‖` at which the injected energy is capped.
    pub amplitude: Option<f64>,
}

/// `[reduced_inertia]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ReducedInertiaConfig {
    /// Reflected motor inertia `B`, kg·m².
    pub motor_inertia: Option<ScalarOrVector>,
    /// Torque-loop gain `K_T`.
    pub torque_gain: Option<ScalarOrVector>,
}

/// `[inertia_shaping]`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaShapingConfig {
    /// Desired Cartesian inertia, diagonal.
    pub lambda_d: ScalarOrVector,
}

/// `[limits]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    /// `|τ_d| ≤`, N·m.
    pub torque: Option<ScalarOrVector>,
    /// `|dτ_d/dt| ≤`, N·m/s.
    pub torque_rate: Option<ScalarOrVector>,
}

/// `[smoothing]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SmoothingConfig {
    /// Time constant of each of the three poles of the setpoint filter, s
    /// (the smoothed setpoint's own twist and acceleration are then fed
    /// forward; those of the input are ignored).
    pub setpoint: Option<f64>,
    /// Time constant of stiffness, ξ and null-space gain changes, s.
    pub stiffness: Option<f64>,
}

/// `[singularity]`.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SingularityConfig {
    /// `σ₀`: below this smallest singular value of `J`, `Λ` is softened.
    pub sigma: Option<f64>,
    /// `δ²`: the relative ridge added to `Λ⁻¹` at `σ_min = 0`.
    pub damping: Option<f64>,
}

/// The whole controller configuration, as written.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Cartesian law.
    #[serde(default)]
    pub law: CartesianLaw,
    /// Null-space projection.
    #[serde(default)]
    pub projection: Projection,
    /// Orientation error representation.
    #[serde(default)]
    pub orientation: OrientationCoordinates,
    /// Cartesian cycle, s.
    pub period: Option<f64>,
    /// Stiffness.
    pub stiffness: StiffnessConfig,
    /// Damping.
    #[serde(default)]
    pub damping: DampingConfig,
    /// Null space.
    #[serde(default)]
    pub nullspace: NullspaceConfig,
    /// Reduced inertia.
    #[serde(default)]
    pub reduced_inertia: ReducedInertiaConfig,
    /// Inertia shaping.
    pub inertia_shaping: Option<InertiaShapingConfig>,
    /// Limits.
    #[serde(default)]
    pub limits: LimitsConfig,
    /// Smoothing.
    #[serde(default)]
    pub smoothing: SmoothingConfig,
    /// Singularity handling.
    #[serde(default)]
    pub singularity: SingularityConfig,
}

impl ControllerConfig {
    /// Parses TOML text; `source_name` names it in errors.
    ///
    /// # Errors
    /// [`ConfigError::Toml`] with the parser's message (key and line).
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })
    }

    /// From an already parsed TOML value (e.g. a `[controller]` table).
    ///
    /// # Errors
    /// As [`ControllerConfig::from_toml_str`].
    pub fn from_toml_value(value: &toml::Value, source_name: &str) -> Result<Self, ConfigError> {
        value
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Toml {
                source_name: source_name.to_string(),
                message: e.to_string(),
            })
    }
}

/// The checked configuration for an `N`-joint robot. Cartesian quantities
/// are in world axes, `[translational; rotational]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings<const N: usize> {
    /// Cartesian law.
    pub law: CartesianLaw,
    /// Null-space projection.
    pub projection: Projection,
    /// Coordinates of the orientation error.
    pub orientation: OrientationCoordinates,
    /// Nominal Cartesian cycle, s (used where the input has no measured period).
    pub period: f64,
    /// `K_d`, 6×6 SPD: N/m (translational block), N·m/rad (rotational),
    /// N/rad and N·m/m (coupling).
    pub stiffness: Matrix6<f64>,
    /// Damping design.
    pub design: DampingDesign,
    /// ξ per axis (x, y, z, roll, pitch, yaw), dimensionless.
    pub xi: Vector6<f64>,
    /// Fixed masses of the constant design, kg (x, y, z) and kg·m² (roll,
    /// pitch, yaw); `None`: `diag Λ` at the first cycle.
    pub masses: Option<Vector6<f64>>,
    /// Null-space stiffness `K_N` per joint, N·m/rad.
    pub k_n: SVector<f64, N>,
    /// Null-space damping `D_N` per joint, N·m·s/rad (may be negative).
    pub d_n: SVector<f64, N>,
    /// Null-space rest posture `q_N`, rad.
    pub q_n: SVector<f64, N>,
    /// Projection blend time, s.
    pub switch_time: f64,
    /// Excitation limit amplitude, rad (with negative `d_n`).
    pub nullspace_amplitude: Option<f64>,
    /// Reflected motor inertia `B` of `M̄`, kg·m².
    pub motor_inertia: SVector<f64, N>,
    /// Torque-loop gain `K_T` of `M̄`, dimensionless.
    pub torque_gain: SVector<f64, N>,
    /// `Λ_d⁻¹` (inertia shaping), diagonal, 1/kg and 1/(kg·m²).
    pub lambda_d_inv: Option<Matrix6<f64>>,
    /// Torque limit per joint, N·m (∞ if none).
    pub torque_limit: SVector<f64, N>,
    /// Torque-rate limit per joint, N·m/s (∞ if none).
    pub torque_rate_limit: SVector<f64, N>,
    /// Setpoint filter time constant, s (0: off).
    pub setpoint_time: f64,
    /// Gain filter time constant, s (0: off).
    pub gain_time: f64,
    /// `σ₀` of the singularity softening (smallest singular value of `J`,
    /// m/rad for the translational rows).
    pub singularity_sigma: f64,
    /// `δ²` of the singularity softening, dimensionless (relative ridge).
    pub singularity_damping: f64,
}

fn spd_min_eigenvalue(m: &Matrix6<f64>) -> f64 {
    let sym = (m + m.transpose()) * 0.5;
    SymmetricEigen::new(sym)
        .eigenvalues
        .iter()
        .fold(f64::INFINITY, |a, v| a.min(*v))
}

/// Checks a stiffness matrix: symmetric, finite, positive definite.
///
/// # Errors
/// [`ConfigError::NotPositiveDefinite`] or [`ConfigError::NonFinite`].
pub fn check_stiffness(k: &Matrix6<f64>, key: &'static str) -> Result<(), ConfigError> {
    if k.iter().any(|x| !x.is_finite()) {
        return Err(ConfigError::NonFinite { key });
    }
    if (k - k.transpose()).abs().max() > crate::tolerances::SYMMETRY * k.abs().max().max(1.0) {
        return Err(ConfigError::Invalid {
            key,
            reason: "not symmetric".into(),
        });
    }
    let min = spd_min_eigenvalue(k);
    if min.is_nan() || min <= 0.0 {
        return Err(ConfigError::NotPositiveDefinite {
            key,
            min_eigenvalue: min,
        });
    }
    Ok(())
}

fn positive_time(v: Option<f64>, key: &'static str, default: f64) -> Result<f64, ConfigError> {
    let t = v.unwrap_or(default);
    if !t.is_finite() || t < 0.0 {
        return Err(ConfigError::Invalid {
            key,
            reason: format!("{t} must be a finite non-negative time"),
        });
    }
    Ok(t)
}

impl StiffnessConfig {
    /// `K_d` (6×6 SPD; N/m, N·m/rad, world axes): the full `matrix`, or
    /// the diagonal of `translational` and `rotational`.
    fn resolve(&self) -> Result<Matrix6<f64>, ConfigError> {
        let k = match (&self.matrix, &self.translational, &self.rotational) {
            (Some(m), None, None) => {
                if m.len() != 6 || m.iter().any(|r| r.len() != 6) {
                    return Err(ConfigError::Length {
                        key: "stiffness.matrix",
                        expected: 6,
                        found: m.iter().map(Vec::len).find(|&l| l != 6).unwrap_or(m.len()),
                    });
                }
                Matrix6::from_fn(|i, j| m[i][j])
            }
            (None, Some(t), Some(r)) => {
                let t = t.resolve::<3>("stiffness.translational")?;
                let r = r.resolve::<3>("stiffness.rotational")?;
                Matrix6::from_diagonal(&Vector6::new(t.x, t.y, t.z, r.x, r.y, r.z))
            }
            (Some(_), _, _) => {
                return Err(ConfigError::Invalid {
                    key: "stiffness",
                    reason: "give either `matrix` or `translational` and `rotational`, not both"
                        .into(),
                })
            }
            _ => {
                return Err(ConfigError::Invalid {
                    key: "stiffness",
                    reason: "needs `translational` and `rotational` (or `matrix`)".into(),
                })
            }
        };
        check_stiffness(&k, "stiffness")?;
        Ok(k)
    }
}

impl DampingConfig {
    /// ξ per axis, checked against the design, and the constant design's
    /// masses (kg, kg·m²; positive).
    fn resolve(&self) -> Result<(Vector6<f64>, Option<Vector6<f64>>), ConfigError> {
        let xi = self.xi.resolve::<6>("damping.xi")?;
        self.design.check_xi(&xi)?;
        let masses = match &self.masses {
            None => None,
            Some(m) => {
                let v = ScalarOrVector::Vector(m.clone()).resolve::<6>("damping.masses")?;
                if v.iter().any(|x| *x <= 0.0) {
                    return Err(ConfigError::Invalid {
                        key: "damping.masses",
                        reason: "masses must be positive".into(),
                    });
                }
                Some(v)
            }
        };
        Ok((xi, masses))
    }
}

/// A per-joint vector from an optional number or list, `default` everywhere
/// where it is absent.
fn joint_values<const N: usize>(
    v: &Option<ScalarOrVector>,
    key: &'static str,
    default: f64,
) -> Result<SVector<f64, N>, ConfigError> {
    v.as_ref()
        .map_or(Ok(SVector::<f64, N>::repeat(default)), |v| {
            v.resolve::<N>(key)
        })
}

/// The null-space gains `(K_N, D_N, q_N)` (N·m/rad, N·m·s/rad, rad).
type NullspaceGains<const N: usize> = (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>);

impl NullspaceConfig {
    /// `(K_N, D_N, q_N)`.
    fn gains<const N: usize>(&self) -> Result<NullspaceGains<N>, ConfigError> {
        let k_n = joint_values(&self.stiffness, "nullspace.stiffness", 0.0)?;
        let d_n = joint_values(&self.damping, "nullspace.damping", 0.0)?;
        let q_n = match &self.q_n {
            None => SVector::zeros(),
            Some(v) => ScalarOrVector::Vector(v.clone()).resolve::<N>("nullspace.q_n")?,
        };
        Ok((k_n, d_n, q_n))
    }

    /// The blend time of a projection switch (s) and the excitation limit
    /// amplitude (rad).
    fn timing(&self) -> Result<(f64, Option<f64>), ConfigError> {
        let switch_time = positive_time(self.switch_time, "nullspace.switch_time", 0.0)?;
        let amplitude = match self.amplitude {
            None => None,
            Some(a) if a.is_finite() && a > 0.0 => Some(a),
            Some(a) => {
                return Err(ConfigError::Invalid {
                    key: "nullspace.amplitude",
                    reason: format!("{a} must be a positive angle"),
                })
            }
        };
        Ok((switch_time, amplitude))
    }
}

impl ReducedInertiaConfig {
    /// `(B, K_T)` (kg·m², dimensionless), non-negative; zero where absent.
    fn resolve<const N: usize>(&self) -> Result<(SVector<f64, N>, SVector<f64, N>), ConfigError> {
        let b: SVector<f64, N> =
            joint_values(&self.motor_inertia, "reduced_inertia.motor_inertia", 0.0)?;
        let k_t: SVector<f64, N> =
            joint_values(&self.torque_gain, "reduced_inertia.torque_gain", 0.0)?;
        for (v, key) in [
            (&b, "reduced_inertia.motor_inertia"),
            (&k_t, "reduced_inertia.torque_gain"),
        ] {
            if v.iter().any(|x| *x < 0.0) {
                return Err(ConfigError::Invalid {
                    key,
                    reason: "must be >= 0".into(),
                });
            }
        }
        Ok((b, k_t))
    }
}

impl LimitsConfig {
    /// `(|τ_d| ≤, |dτ_d/dt| ≤)` per joint (N·m, N·m/s; ∞ where absent).
    fn resolve<const N: usize>(&self) -> Result<(SVector<f64, N>, SVector<f64, N>), ConfigError> {
        let limit = |v: &Option<ScalarOrVector>, key: &'static str| match v {
            None => Ok(SVector::repeat(f64::INFINITY)),
            Some(v) => {
                let l = v.resolve::<N>(key)?;
                if l.iter().any(|x| *x <= 0.0) {
                    return Err(ConfigError::Invalid {
                        key,
                        reason: "limits must be positive".into(),
                    });
                }
                Ok(l)
            }
        };
        Ok((
            limit(&self.torque, "limits.torque")?,
            limit(&self.torque_rate, "limits.torque_rate")?,
        ))
    }
}

impl SingularityConfig {
    /// `(σ₀, δ²)`, finite and non-negative (defaults 0.02 and 0.05).
    fn resolve(&self) -> Result<(f64, f64), ConfigError> {
        let mut out = [0.0; 2];
        for (o, (v, key, default)) in out.iter_mut().zip([
            (self.sigma, "singularity.sigma", 0.02),
            (self.damping, "singularity.damping", 0.05),
        ]) {
            let x = v.unwrap_or(default);
            if !(x.is_finite() && x >= 0.0) {
                return Err(ConfigError::Invalid {
                    key,
                    reason: format!("{x} must be finite and >= 0"),
                });
            }
            *o = x;
        }
        Ok((out[0], out[1]))
    }
}

impl ControllerConfig {
    /// `Λ_d⁻¹` (diagonal, 1/kg, 1/(kg·m²)) where `[inertia_shaping]` is
    /// given; required by the inertia-shaping law.
    fn lambda_d_inverse(&self) -> Result<Option<Matrix6<f64>>, ConfigError> {
        match (&self.law, &self.inertia_shaping) {
            (CartesianLaw::InertiaShaping, None) => Err(ConfigError::Invalid {
                key: "inertia_shaping.lambda_d",
                reason: "the inertia_shaping law needs a desired inertia".into(),
            }),
            (_, Some(cfg)) => {
                let l = cfg.lambda_d.resolve::<6>("inertia_shaping.lambda_d")?;
                if l.iter().any(|x| *x <= 0.0) {
                    return Err(ConfigError::NotPositiveDefinite {
                        key: "inertia_shaping.lambda_d",
                        min_eigenvalue: l.min(),
                    });
                }
                Ok(Some(Matrix6::from_diagonal(&l.map(|x| 1.0 / x))))
            }
            _ => Ok(None),
        }
    }

    /// The Cartesian period, s (positive; default 1 ms).
    fn checked_period(&self) -> Result<f64, ConfigError> {
        let period = positive_time(self.period, "period", 1e-3)?;
        if period == 0.0 {
            return Err(ConfigError::Invalid {
                key: "period",
                reason: "must be positive".into(),
            });
        }
        Ok(period)
    }

    /// Checks the configuration for an `N`-joint robot, section by section.
    ///
    /// # Errors
    /// The first problem found, naming its key.
    pub fn settings<const N: usize>(&self) -> Result<Settings<N>, ConfigError> {
        let stiffness = self.stiffness.resolve()?;
        let (xi, masses) = self.damping.resolve()?;
        let (k_n, d_n, q_n) = self.nullspace.gains::<N>()?;
        let (motor_inertia, torque_gain) = self.reduced_inertia.resolve::<N>()?;
        let lambda_d_inv = self.lambda_d_inverse()?;
        let period = self.checked_period()?;
        let (singularity_sigma, singularity_damping) = self.singularity.resolve()?;
        let (switch_time, nullspace_amplitude) = self.nullspace.timing()?;
        let (torque_limit, torque_rate_limit) = self.limits.resolve::<N>()?;
        let setpoint_time = positive_time(self.smoothing.setpoint, "smoothing.setpoint", 0.0)?;
        let gain_time = positive_time(self.smoothing.stiffness, "smoothing.stiffness", 0.0)?;
        Ok(Settings {
            law: self.law,
            projection: self.projection,
            orientation: self.orientation,
            period,
            stiffness,
            design: self.damping.design,
            xi,
            masses,
            k_n,
            d_n,
            q_n,
            switch_time,
            nullspace_amplitude,
            motor_inertia,
            torque_gain,
            lambda_d_inv,
            torque_limit,
            torque_rate_limit,
            setpoint_time,
            gain_time,
            singularity_sigma,
            singularity_damping,
        })
    }
}
