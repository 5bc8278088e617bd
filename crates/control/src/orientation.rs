//! End-effector pose error and its velocity map.
//!
//! The Cartesian error is `e = [p − p_d; e_o]`, world axes. Its rate is
//! `ė = T(e) ṽ` with the twist error `ṽ = [ṗ − ṗ_d; ω − ω_d]` (for a constant
//! desired orientation), `T = blockdiag(I, T_o)`. A stiffness `K_d` then acts
//! through the energy-consistent wrench `−Tᵀ K_d e`, whose potential is
//! `½ eᵀ K_d e`: the laws stay passive for large orientation errors, and for
//! small errors `T_o ≈ I`, so the wrench is the familiar `−K_d e`.
//!
//! Two representations of the orientation error:
//!
//! - [`OrientationCoordinates::Quaternion`] (default): `e_o = 2 R_d ε` with `ε` the
//!   vector part of the error quaternion `Q(R_dᵀ R)` taken in the hemisphere
//!   `η ≥ 0` (the shorter rotation). The factor 2 makes `e_o ≈ θ u` for a small
//!   rotation `θ` about `u`, so a rotational stiffness is in N·m/rad.
//!   `T_o = R_d (η I − [ε]×) R_dᵀ`.
//! - [`OrientationCoordinates::RollPitchYaw`]: local minimal coordinates, the roll,
//!   pitch and yaw `φ` of the error rotation `R_dᵀ R` (URDF convention
//!   `Rz(y) Ry(p) Rx(r)`), `e_o = R_d φ`, `T_o = R_d E(φ)⁻¹ R_dᵀ` with `E`
//!   the map from `φ̇` to angular velocity (singular at pitch ±π/2).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector6};
use serde::Deserialize;

use impedance_rbd::spatial::skew;
use impedance_rbd::Placement;

use crate::tolerances::{ROTATION_TOL, RPY_COS_PITCH_MIN};

/// Whether `r` is a rotation matrix: finite, `RᵀR = I` entry by entry within
/// [`ROTATION_TOL`], and `det R = +1` (not a reflection). A setpoint
/// orientation that is not one has no orientation error to regulate.
#[inline]
pub fn is_rotation(r: &Matrix3<f64>) -> bool {
    let (a, b, c) = (r.column(0), r.column(1), r.column(2));
    let off = a.dot(&b).abs().max(a.dot(&c).abs()).max(b.dot(&c).abs());
    let unit = (a.norm_squared() - 1.0)
        .abs()
        .max((b.norm_squared() - 1.0).abs())
        .max((c.norm_squared() - 1.0).abs());
    // With orthonormal columns det R = ±1: its sign separates a rotation
    // from a reflection. NaN fails every comparison.
    off <= ROTATION_TOL && unit <= ROTATION_TOL && a.cross(&b).dot(&c) > 0.0
}

/// The coordinates in which the orientation error is expressed (a choice
/// of representation, the config key `orientation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationCoordinates {
    /// Vector part of the unit error quaternion (×2), geometric Jacobian.
    #[default]
    Quaternion,
    /// Roll-pitch-yaw of the error rotation.
    #[serde(alias = "rpy")]
    RollPitchYaw,
}

/// The pose error and its velocity map at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseError {
    /// `e = [p − p_d; e_o]`, world axes, m and rad.
    pub e: Vector6<f64>,
    /// `T_o` with `ė_o = T_o (ω − ω_d)`.
    pub t_rot: Matrix3<f64>,
    /// Rotation angle of the error, rad (diagnostics).
    pub angle: f64,
    /// True where the representation is near its singularity (RPY at pitch ±π/2).
    pub near_singular: bool,
}

impl PoseError {
    /// `Tᵀ w` for a 6-vector `w`: the wrench whose power on `ṽ` equals `wᵀ ė`.
    #[inline]
    pub fn t_transpose_times(&self, w: &Vector6<f64>) -> Vector6<f64> {
        let wr = Vector3::new(w[3], w[4], w[5]);
        let r = self.t_rot.transpose() * wr;
        Vector6::new(w[0], w[1], w[2], r.x, r.y, r.z)
    }

    /// `T v` for a twist `v`.
    #[inline]
    pub fn t_times(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let vr = Vector3::new(v[3], v[4], v[5]);
        let r = self.t_rot * vr;
        Vector6::new(v[0], v[1], v[2], r.x, r.y, r.z)
    }
}

/// Rotation vector of a rotation matrix (the logarithm map `log(R)`), rad:
/// `θ a` with `2 sin θ · a = vee(R − Rᵀ)` and `2 cos θ + 1 = tr R`, the
/// angle by `atan2` (accurate at small angles, never NaN for a matrix that
/// rounding has taken slightly off the rotations, where `acos` of the trace
/// is NaN), the axis near `θ = π` from the symmetric part
/// `(R + Rᵀ)/2 − cos θ I = (1 − cos θ) a aᵀ`.
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = 0.5 * v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = s.atan2(c);
    if c > -0.5 {
        // θ < 2π/3: sin θ is well away from 0 or θ is small, where
        // θ / sin θ → 1.
        let k = if s > 0.0 { theta / (2.0 * s) } else { 0.5 };
        return v * k;
    }
    let b = (r + r.transpose()) * 0.5 - Matrix3::from_diagonal_element(c);
    let i = (0..3)
        .max_by(|&x, &y| b[(x, x)].total_cmp(&b[(y, y)]))
        .unwrap_or(0);
    let norm = (b[(i, i)] * (1.0 - c)).sqrt();
    if norm.is_nan() || norm <= 0.0 {
        return Vector3::zeros();
    }
    let mut a = b.column(i) / norm;
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// Cartesian error `e_x = [p − p_d; log(R R_dᵀ)]` of the pose `x` against
/// `x_d` (m, rad; world axes): the error the simulator logs and the gravity
/// PD controller acts on.
pub fn pose_error(x: &Placement, x_d: &Placement) -> Vector6<f64> {
    let e = x.trans - x_d.trans;
    let r = rotation_vector(&(x.rot * x_d.rot.transpose()));
    Vector6::new(e.x, e.y, e.z, r.x, r.y, r.z)
}

/// Roll, pitch, yaw of `r = Rz(y) Ry(p) Rx(r)`.
pub fn rpy_of(r: &Matrix3<f64>) -> Vector3<f64> {
    let sp = (-r[(2, 0)]).clamp(-1.0, 1.0);
    Vector3::new(
        r[(2, 1)].atan2(r[(2, 2)]),
        sp.asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    )
}

impl OrientationCoordinates {
    /// Pose error of `x` with respect to the desired pose `x_d`.
    pub fn pose_error(&self, x: &Placement, x_d: &Placement) -> PoseError {
        let rd = &x_d.rot;
        let re = rd.transpose() * x.rot;
        let dp = x.trans - x_d.trans;
        match self {
            OrientationCoordinates::Quaternion => {
                let uq =
                    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(re));
                let mut qv = *uq.quaternion();
                if qv.w < 0.0 {
                    qv = -qv;
                }
                let eps = Vector3::new(qv.i, qv.j, qv.k);
                let eta = qv.w;
                let eo = rd * (eps * 2.0);
                let t_local = Matrix3::from_diagonal_element(eta) - skew(&eps);
                let t_rot = rd * t_local * rd.transpose();
                PoseError {
                    e: Vector6::new(dp.x, dp.y, dp.z, eo.x, eo.y, eo.z),
                    t_rot,
                    angle: 2.0 * eps.norm().atan2(eta),
                    near_singular: false,
                }
            }
            OrientationCoordinates::RollPitchYaw => {
                let phi = rpy_of(&re);
                let (sp, cp) = phi.y.sin_cos();
                let (sy, cy) = phi.z.sin_cos();
                let near_singular = cp.abs() < RPY_COS_PITCH_MIN;
                let cpc = if near_singular {
                    RPY_COS_PITCH_MIN.copysign(cp)
                } else {
                    cp
                };
                // ω = E φ̇, columns for roll, pitch, yaw rates (spatial, desired axes).
                let e = Matrix3::new(cy * cpc, -sy, 0.0, sy * cpc, cy, 0.0, -sp, 0.0, 1.0);
                // E⁻¹ in closed form (det E = cos p).
                let e_inv = Matrix3::new(
                    cy / cpc,
                    sy / cpc,
                    0.0,
                    -sy,
                    cy,
                    0.0,
                    cy * sp / cpc,
                    sy * sp / cpc,
                    1.0,
                );
                debug_assert!((e * e_inv - Matrix3::identity()).norm() < 1e-6);
                let eo = rd * phi;
                let t_rot = rd * e_inv * rd.transpose();
                let angle = {
                    let c = ((re.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
                    c.acos()
                };
                PoseError {
                    e: Vector6::new(dp.x, dp.y, dp.z, eo.x, eo.y, eo.z),
                    t_rot,
                    angle,
                    near_singular,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use impedance_rbd::spatial::rpy_to_matrix;

    fn placement(rpy: [f64; 3], p: [f64; 3]) -> Placement {
        Placement::new(
            rpy_to_matrix(rpy[0], rpy[1], rpy[2]),
            Vector3::new(p[0], p[1], p[2]),
        )
    }

    /// The log map inverts Rodrigues' formula (nalgebra's exponential map)
    /// over the whole range of angles, small and near π included, and stays
    /// finite where rounding puts the trace above 3 (where `acos` of it, as
    /// in nalgebra's `scaled_axis`, is NaN).
    #[test]
    fn rotation_vector_inverts_the_exponential_map() {
        let axes = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.3, -0.8, 0.52).normalize(),
            Vector3::new(-0.2, 0.1, -0.97).normalize(),
        ];
        for a in axes {
            for theta in [
                0.0,
                1e-12,
                1e-8,
                1e-3,
                0.5,
                2.0,
                2.2,
                3.0,
                3.1,
                std::f64::consts::PI - 1e-6,
                std::f64::consts::PI,
            ] {
                let w = a * theta;
                let r = Rotation3::from_scaled_axis(w).into_inner();
                let back = rotation_vector(&r);
                let err = (back - w).norm();
                assert!(
                    err <= 1e-12 + 1e-9 * theta,
                    "θ = {theta}: {back:?} vs {w:?}"
                );
            }
        }
        // tr R = 3 + 4e-16, a tiny rotation off by rounding: NaN through acos.
        let mut r = Matrix3::<f64>::identity();
        r[(0, 0)] = 1.0 + 4e-16;
        r[(1, 0)] = 1e-12;
        r[(0, 1)] = -1e-12;
        assert!(Rotation3::from_matrix_unchecked(r).scaled_axis().z.is_nan());
        let v = rotation_vector(&r);
        assert!((v - Vector3::new(0.0, 0.0, 1e-12)).norm() < 1e-20, "{v:?}");
    }

    #[test]
    fn a_rotation_is_told_from_other_matrices() {
        let r = rpy_to_matrix(0.3, -0.5, 1.1);
        assert!(is_rotation(&r));
        // Float32 round-off passes.
        assert!(is_rotation(&r.map(|x| f64::from(x as f32))));
        assert!(!is_rotation(&(r * 1.01)), "a scaled rotation");
        assert!(!is_rotation(&(-r)), "a reflection (det = −1)");
        let mut shear = r;
        shear[(0, 1)] += 1e-3;
        assert!(!is_rotation(&shear));
        assert!(!is_rotation(&Matrix3::zeros()));
        let mut nan = r;
        nan[(2, 2)] = f64::NAN;
        assert!(!is_rotation(&nan));
    }

    /// `ė = T ṽ`: finite differences of the error along a rotation of `x`.
    #[test]
    fn velocity_map_matches_finite_differences() {
        let xd = placement([0.3, -0.5, 1.1], [0.2, 0.1, 0.5]);
        let x = placement([0.9, 0.2, 0.4], [0.3, 0.0, 0.6]);
        let w = Vector3::new(0.4, -0.7, 0.25);
        let h = 1e-6;
        for kind in [
            OrientationCoordinates::Quaternion,
            OrientationCoordinates::RollPitchYaw,
        ] {
            let rot = |t: f64| {
                let r = Rotation3::from_scaled_axis(w * t).into_inner() * x.rot;
                Placement::new(r, x.trans)
            };
            let ep = kind.pose_error(&rot(h), &xd).e;
            let em = kind.pose_error(&rot(-h), &xd).e;
            let fd = (ep - em) / (2.0 * h);
            let pe = kind.pose_error(&x, &xd);
            let pred = pe.t_times(&Vector6::new(0.0, 0.0, 0.0, w.x, w.y, w.z));
            assert!((fd - pred).norm() < 1e-7, "{kind:?}: {fd} vs {pred}");
        }
    }

    #[test]
    fn small_errors_are_angle_times_axis() {
        let xd = placement([0.3, -0.5, 1.1], [0.0, 0.0, 0.0]);
        let u = Vector3::new(1.0, 2.0, -0.5).normalize();
        let theta = 1e-4;
        let r = xd.rot * Rotation3::from_scaled_axis(u * theta).into_inner();
        let x = Placement::new(r, Vector3::zeros());
        for kind in [
            OrientationCoordinates::Quaternion,
            OrientationCoordinates::RollPitchYaw,
        ] {
            let e = kind.pose_error(&x, &xd).e;
            let expect = xd.rot * u * theta;
            let eo = Vector3::new(e[3], e[4], e[5]);
            assert!((eo - expect).norm() < 1e-8 * theta.max(1.0), "{kind:?}");
        }
    }

    #[test]
    fn quaternion_error_takes_the_short_way() {
        let xd = placement([0.0, 0.0, 0.0], [0.0; 3]);
        // 350° about z is −10°.
        let x = placement([0.0, 0.0, 350f64.to_radians()], [0.0; 3]);
        let pe = OrientationCoordinates::Quaternion.pose_error(&x, &xd);
        assert!((pe.angle - 10f64.to_radians()).abs() < 1e-12);
        assert!(pe.e[5] < 0.0);
    }
}
