//! Forward kinematics, frame placements, Jacobians and `J̇ q̇`.

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

use crate::data::{mul_rz, Data};
use crate::model::{FrameId, JointKind, Model};
use crate::spatial::{Motion, Placement};

/// Forward kinematics of the bodies: fills `data.o_m_body`, the world motion
/// subspaces `data.s` and the world centres of mass `data.com`.
///
/// `S_i = [p_i × a_i; a_i]` for a revolute joint with world axis `a_i`
/// through `p_i`, `[a_i; 0]` for a prismatic joint. Cost O(N).
pub fn forward_kinematics<const N: usize>(
    model: &Model<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
) {
    let mut parent = Placement::identity();
    for i in 0..N {
        let jt = &model.joints[i];
        let r_joint = parent.rot * jt.placement.rot;
        let mut p = parent.trans + parent.rot * jt.placement.trans;
        let axis: Vector3<f64> = r_joint.column(2).into_owned();
        let body = match jt.kind {
            JointKind::Revolute => {
                let (s, c) = q[i].sin_cos();
                data.s[i] = Motion::new(p.cross(&axis), axis);
                Placement::new(mul_rz(&r_joint, c, s), p)
            }
            JointKind::Prismatic => {
                p += axis * q[i];
                data.s[i] = Motion::new(axis, Vector3::zeros());
                Placement::new(r_joint, p)
            }
        };
        data.com[i] = body.act_point(&model.bodies[i].com);
        data.o_m_body[i] = body;
        parent = body;
    }
    data.o_m_ee = frame_placement_from_bodies(model, data, model.ee);
}

#[inline]
fn frame_placement_from_bodies<const N: usize>(
    model: &Model<N>,
    data: &Data<N>,
    frame: FrameId,
) -> Placement {
    let f = &model.frames[frame];
    match f.body {
        None => f.placement,
        Some(b) => data.o_m_body[b].compose(&f.placement),
    }
}

/// World placement of `frame`, after [`forward_kinematics`].
pub fn frame_placement<const N: usize>(
    model: &Model<N>,
    data: &Data<N>,
    frame: FrameId,
) -> Placement {
    frame_placement_from_bodies(model, data, frame)
}

/// Fills `data.o_m_frame` with the world placement of every frame, after
/// [`forward_kinematics`].
pub fn update_frame_placements<const N: usize>(model: &Model<N>, data: &mut Data<N>) {
    for k in 0..model.frames.len() {
        let x = frame_placement_from_bodies(model, data, k);
        data.o_m_frame[k] = x;
    }
}

/// Spatial velocities `v_i` and `Ṡ_i = v_i ×ₘ S_i`, after [`forward_kinematics`].
pub(crate) fn velocity_pass<const N: usize>(data: &mut Data<N>, qd: &SVector<f64, N>) {
    let mut v = Motion::zero();
    for i in 0..N {
        v = v.add_scaled(&data.s[i], qd[i]);
        data.v[i] = v;
        data.sdot[i] = v.cross_motion(&data.s[i]);
    }
}

/// The frame Jacobian of `frame` (LOCAL_WORLD_ALIGNED, `[linear; angular]`),
/// written into `out`, after [`forward_kinematics`]. Columns of joints that do
/// not move the frame are zero.
pub fn frame_jacobian<const N: usize>(
    model: &Model<N>,
    data: &Data<N>,
    frame: FrameId,
    out: &mut SMatrix<f64, 6, N>,
) {
    let last = model.frames[frame].body.map_or(0, |b| b + 1);
    let p = frame_placement_from_bodies(model, data, frame).trans;
    jacobian_columns(&data.s, &p, last, out);
}

/// Columns `[S_lin + S_ang × p; S_ang]` of the joints `0..last` (the others
/// zero): the LOCAL_WORLD_ALIGNED Jacobian of the point `p` of body `last − 1`.
#[inline]
fn jacobian_columns<const N: usize>(
    s: &[Motion; N],
    p: &Vector3<f64>,
    last: usize,
    out: &mut SMatrix<f64, 6, N>,
) {
    for (i, si) in s.iter().enumerate() {
        if i < last {
            let lin = si.lin + si.ang.cross(p);
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&si.ang);
        } else {
            out.column_mut(i).fill(0.0);
        }
    }
}

/// Computes the end-effector placement and Jacobian: fills `data.o_m_ee` and
/// `data.j`. Includes the forward kinematics.
pub fn ee_jacobian<'a, const N: usize>(
    model: &Model<N>,
    data: &'a mut Data<N>,
    q: &SVector<f64, N>,
) -> &'a SMatrix<f64, 6, N> {
    forward_kinematics(model, data, q);
    fill_ee_jacobian(model, data);
    &data.j
}

pub(crate) fn fill_ee_jacobian<const N: usize>(model: &Model<N>, data: &mut Data<N>) {
    let last = model.frames[model.ee].body.map_or(0, |b| b + 1);
    let p = data.o_m_ee.trans;
    jacobian_columns(&data.s, &p, last, &mut data.j);
}

/// Classical acceleration of the ee origin with `q̈ = 0`, from `data.v`,
/// `data.sdot`: `[p̈; ω̇] = [a + ω̇ × p + ω × v_p; ω̇]`.
pub(crate) fn fill_ee_jdot_qd<const N: usize>(
    model: &Model<N>,
    data: &mut Data<N>,
    qd: &SVector<f64, N>,
) {
    let f = &model.frames[model.ee];
    let Some(last) = f.body else {
        data.jdot_qd = Vector6::zeros();
        return;
    };
    let mut a = Motion::zero();
    for i in 0..=last {
        a = a.add_scaled(&data.sdot[i], qd[i]);
    }
    let p = data.o_m_ee.trans;
    let v = &data.v[last];
    let vp = v.point_velocity(&p);
    let lin = a.lin + a.ang.cross(&p) + v.ang.cross(&vp);
    data.jdot_qd = Vector6::new(lin.x, lin.y, lin.z, a.ang.x, a.ang.y, a.ang.z);
}

/// `J̇ q̇` of the end-effector frame (classical acceleration of its origin at
/// `q̈ = 0`, `[linear; angular]`, world axes). Fills `data.jdot_qd` (and the
/// kinematics). O(N).
pub fn ee_jdot_qd<'a, const N: usize>(
    model: &Model<N>,
    data: &'a mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> &'a Vector6<f64> {
    forward_kinematics(model, data, q);
    velocity_pass(data, qd);
    fill_ee_jdot_qd(model, data, qd);
    &data.jdot_qd
}

pub(crate) fn fill_ee_jdot<const N: usize>(model: &Model<N>, data: &mut Data<N>) {
    let f = &model.frames[model.ee];
    data.jdot.fill(0.0);
    let Some(last) = f.body else {
        return;
    };
    let p = data.o_m_ee.trans;
    let vp = data.v[last].point_velocity(&p);
    for i in 0..=last {
        let s = &data.s[i];
        let sd = &data.sdot[i];
        let lin = sd.lin + sd.ang.cross(&p) + s.ang.cross(&vp);
        data.jdot.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        data.jdot.fixed_view_mut::<3, 1>(3, i).copy_from(&sd.ang);
    }
}

/// The time derivative `J̇(q, q̇)` of the end-effector Jacobian (the matrix,
/// not its product with `q̇`). Fills `data.jdot`, `data.j` and the
/// kinematics. O(N).
pub fn ee_jacobian_time_variation<'a, const N: usize>(
    model: &Model<N>,
    data: &'a mut Data<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> &'a SMatrix<f64, 6, N> {
    forward_kinematics(model, data, q);
    velocity_pass(data, qd);
    fill_ee_jacobian(model, data);
    fill_ee_jdot(model, data);
    &data.jdot
}
