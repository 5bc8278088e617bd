//! The reusable workspace of the algorithms.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::model::Model;
use crate::spatial::{Force, Motion, Placement, SpatialInertia};

/// Workspace for a [`Model`] with `N` joints. Made once by
/// [`Model::make_data`]; every algorithm writes its results here and
/// allocates nothing.
///
/// Body `i` is the body moved by joint `i`. Spatial quantities are in world
/// axes about the world origin (see [`crate::spatial`]).
#[derive(Clone, Debug)]
pub struct Data<const N: usize> {
    /// World placement of each body's internal frame (joint axis = local z),
    /// filled by [`crate::forward_kinematics`].
    pub o_m_body: [Placement; N],
    /// Joint motion subspace `S_i` in world coordinates, filled by
    /// [`crate::forward_kinematics`]; for a revolute joint `[p × a; a]`.
    pub s: [Motion; N],
    /// Centre of mass of each body, world coordinates, m.
    pub com: [Vector3<f64>; N],
    /// Spatial inertia of each body about the world origin, filled by the
    /// dynamics algorithms.
    pub inertia: [SpatialInertia; N],
    /// Composite inertia of the subtree `i..N`, filled by [`crate::crba`].
    pub composite: [SpatialInertia; N],
    /// Spatial velocity of each body, filled by the algorithms taking `qd`.
    pub v: [Motion; N],
    /// `Ṡ_i = v_i ×ₘ S_i`, filled with `v`.
    pub sdot: [Motion; N],
    /// Spatial acceleration of each body (RNEA forward pass; includes the
    /// fictitious gravity acceleration).
    pub a: [Motion; N],
    /// Spatial force transmitted by joint `i` (RNEA backward pass).
    pub f: [Force; N],
    /// Joint torque from [`crate::rnea`], N·m or N.
    pub tau: SVector<f64, N>,
    /// Gravity torque `g(q)` from [`crate::gravity`].
    pub g: SVector<f64, N>,
    /// Nonlinear effects `C(q, q̇) q̇ + g(q)` from [`crate::nonlinear_effects`].
    pub nle: SVector<f64, N>,
    /// Joint-space inertia `M(q)`, N×N, kg·m², from [`crate::crba`]; symmetric.
    pub m: SMatrix<f64, N, N>,
    /// Christoffel Coriolis matrix `C(q, q̇)` from [`crate::coriolis_matrix`].
    pub c: SMatrix<f64, N, N>,
    /// Joint acceleration from [`crate::forward_dynamics`], rad/s².
    pub qdd: SVector<f64, N>,
    /// World placement of each frame, filled by [`crate::update_frame_placements`].
    pub o_m_frame: Vec<Placement>,
    /// World placement of the end-effector frame.
    pub o_m_ee: Placement,
    /// End-effector Jacobian `J`, 6×N, LOCAL_WORLD_ALIGNED, `[linear; angular]`.
    pub j: SMatrix<f64, 6, N>,
    /// Time derivative `J̇` of that Jacobian, from [`crate::ee_jacobian_time_variation`].
    pub jdot: SMatrix<f64, 6, N>,
    /// `J̇ q̇`: classical acceleration of the ee origin at `q̈ = 0`, `[linear; angular]`.
    pub jdot_qd: Vector6<f64>,
    /// Scratch for the Coriolis matrix: `Σ_{k≥i}` of the linear momenta.
    pub(crate) bc_f: [Vector3<f64>; N],
    /// Scratch for the Coriolis matrix: `Σ_{k≥i} B22_k`.
    pub(crate) bc22: [Matrix3<f64>; N],
    /// Scratch for the Coriolis matrix: angular part of `Bc_iᵀ S_i`.
    pub(crate) bct_s: [Vector3<f64>; N],
    /// Scratch: `Ic_i S_i`.
    pub(crate) ics: [Force; N],
}

impl<const N: usize> Data<N> {
    /// A zeroed workspace sized for `model`.
    pub fn new(model: &Model<N>) -> Self {
        Self {
            o_m_body: [Placement::identity(); N],
            s: [Motion::zero(); N],
            com: [Vector3::zeros(); N],
            inertia: [SpatialInertia::zero(); N],
            composite: [SpatialInertia::zero(); N],
            v: [Motion::zero(); N],
            sdot: [Motion::zero(); N],
            a: [Motion::zero(); N],
            f: [Force::zero(); N],
            tau: SVector::zeros(),
            g: SVector::zeros(),
            nle: SVector::zeros(),
            m: SMatrix::zeros(),
            c: SMatrix::zeros(),
            qdd: SVector::zeros(),
            o_m_frame: vec![Placement::identity(); model.frames().len()],
            o_m_ee: Placement::identity(),
            j: SMatrix::zeros(),
            jdot: SMatrix::zeros(),
            jdot_qd: Vector6::zeros(),
            bc_f: [Vector3::zeros(); N],
            bc22: [Matrix3::zeros(); N],
            bct_s: [Vector3::zeros(); N],
            ics: [Force::zero(); N],
        }
    }
}

/// Rotation about local z, applied on the right: returns `r · Rz(q)`.
#[inline]
pub(crate) fn mul_rz(r: &Matrix3<f64>, c: f64, s: f64) -> Matrix3<f64> {
    let c0 = r.column(0);
    let c1 = r.column(1);
    let n0 = c0 * c + c1 * s;
    let n1 = c1 * c - c0 * s;
    Matrix3::from_columns(&[n0, n1, r.column(2).into_owned()])
}
