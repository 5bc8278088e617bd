//! Spatial algebra in the `[linear; angular]` convention.
//!
//! All spatial quantities in this crate are expressed in world axes and
//! referred to the world origin (Featherstone's "world-frame" formulation):
//! a [`Motion`] `[v; ω]` holds the angular velocity `ω` and the velocity `v`
//! of the body-fixed point that currently coincides with the world origin; a
//! [`Force`] `[f; n]` holds the force `f` and the moment `n` about the world
//! origin. A point `p` of the body then moves with `v + ω × p`.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A rigid transform `X = (R, p)` mapping coordinates in a child frame to a
/// parent frame: `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Rotation `R`, columns are the child axes in parent coordinates.
    pub rot: Matrix3<f64>,
    /// Translation `p`, the child origin in parent coordinates, m.
    pub trans: Vector3<f64>,
}

impl Default for Placement {
    fn default() -> Self {
        Self::identity()
    }
}

impl Placement {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// Builds a transform from a rotation and a translation.
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    /// Composition `self * other` (apply `other` first).
    #[inline]
    pub fn compose(&self, other: &Placement) -> Placement {
        Placement {
            rot: self.rot * other.rot,
            trans: self.trans + self.rot * other.trans,
        }
    }

    /// Inverse transform.
    pub fn inverse(&self) -> Placement {
        let rt = self.rot.transpose();
        Placement {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// Maps a point from child to parent coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// Rotation matrix from URDF roll-pitch-yaw angles: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// A spatial motion vector `[v; ω]` (twist or spatial acceleration).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Linear part, m/s (or m/s²).
    pub lin: Vector3<f64>,
    /// Angular part, rad/s (or rad/s²).
    pub ang: Vector3<f64>,
}

impl Default for Motion {
    fn default() -> Self {
        Self::zero()
    }
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// Builds a motion from its linear and angular parts.
    #[inline]
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Self { lin, ang }
    }

    /// `self + s * other`.
    #[inline]
    pub fn add_scaled(&self, other: &Motion, s: f64) -> Motion {
        Motion {
            lin: self.lin + other.lin * s,
            ang: self.ang + other.ang * s,
        }
    }

    /// `self * s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }

    /// Motion cross product `self ×ₘ m = [ω×v₂ + v×ω₂; ω×ω₂]`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// Force cross product `self ×* f = [ω×f; ω×n + v×f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// Power pairing `self · f = v·f + ω·n`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }

    /// Velocity of the body-fixed point `p`: `v + ω × p`.
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.lin + self.ang.cross(p)
    }

    /// As a 6-vector `[v; ω]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }

    /// From a 6-vector `[v; ω]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            lin: Vector3::new(v[0], v[1], v[2]),
            ang: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

/// A spatial force vector `[f; n]`, moment `n` about the world origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force {
    /// Force, N.
    pub lin: Vector3<f64>,
    /// Moment about the reference point, N·m.
    pub ang: Vector3<f64>,
}

impl Default for Force {
    fn default() -> Self {
        Self::zero()
    }
}

impl Force {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// `self + other`.
    #[inline]
    pub fn add(&self, other: &Force) -> Force {
        Force {
            lin: self.lin + other.lin,
            ang: self.ang + other.ang,
        }
    }

    /// As a 6-vector `[f; n]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
}

/// Spatial inertia of a rigid body about the world origin, world axes, in the
/// compact form `(m, h, Ī)`: mass `m` (kg), first moment `h = m c` (kg·m, `c`
/// the centre of mass) and rotational inertia about the origin
/// `Ī = I_c + m [c]×ᵀ[c]×` (kg·m²). As a 6×6 matrix acting on `[v; ω]`:
/// `[[m 1, −[h]×], [[h]×, Ī]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass `m c`, kg·m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the reference point, kg·m².
    pub rot: Matrix3<f64>,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl SpatialInertia {
    /// The inertia of nothing.
    #[inline]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }

    /// Inertia of a body of mass `m` with centre of mass `c` and rotational
    /// inertia `i_c` about the centre of mass, all in the same axes, referred
    /// to the origin of those axes.
    pub fn from_com(mass: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Self {
        let cc = c.dot(c);
        let shift = Matrix3::from_diagonal_element(cc) - c * c.transpose();
        Self {
            mass,
            h: c * mass,
            rot: i_c + shift * mass,
        }
    }

    /// Momentum `I m = [m v + ω × h; h × v + Ī ω]`.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            lin: m.lin * self.mass + m.ang.cross(&self.h),
            ang: self.h.cross(&m.lin) + self.rot * m.ang,
        }
    }

    /// `self += other`.
    #[inline]
    pub fn add_assign(&mut self, other: &SpatialInertia) {
        self.mass += other.mass;
        self.h += other.h;
        self.rot += other.rot;
    }

    /// The dense 6×6 matrix.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let hx = skew(&self.h);
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::from_diagonal_element(self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn motion_matrix(m: &Motion) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&m.ang));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&m.lin));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&m.ang));
        out
    }

    #[test]
    fn cross_products_match_their_matrices() {
        let a = Motion::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(-0.7, 0.2, 0.5));
        let b = Motion::new(Vector3::new(1.1, 0.4, -0.2), Vector3::new(0.9, -0.3, 0.8));
        let f = Force {
            lin: Vector3::new(2.0, -1.0, 0.5),
            ang: Vector3::new(-0.4, 0.6, 1.5),
        };
        let x = motion_matrix(&a);
        assert_relative_eq!(
            a.cross_motion(&b).to_vector(),
            x * b.to_vector(),
            epsilon = 1e-14
        );
        // The force cross product is the negative transpose of the motion one.
        assert_relative_eq!(
            a.cross_force(&f).to_vector(),
            -x.transpose() * f.to_vector(),
            epsilon = 1e-14
        );
    }

    #[test]
    fn inertia_apply_matches_matrix_and_kinetic_energy() {
        let c = Vector3::new(0.1, -0.2, 0.3);
        let ic = Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.04);
        let i = SpatialInertia::from_com(2.5, &c, &ic);
        let m = Motion::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(-0.7, 0.2, 0.5));
        assert_relative_eq!(
            i.apply(&m).to_vector(),
            i.to_matrix() * m.to_vector(),
            epsilon = 1e-14
        );
        // Kinetic energy from the centre-of-mass velocity.
        let vc = m.point_velocity(&c);
        let ke = 0.5 * 2.5 * vc.dot(&vc) + 0.5 * m.ang.dot(&(ic * m.ang));
        assert_relative_eq!(0.5 * m.dot(&i.apply(&m)), ke, epsilon = 1e-14);
    }

    #[test]
    fn rpy_is_z_y_x() {
        let r = rpy_to_matrix(0.3, -0.4, 1.2);
        let rx = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -0.4);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 1.2);
        assert_relative_eq!(r, (rz * ry * rx).into_inner(), epsilon = 1e-15);
    }
}
