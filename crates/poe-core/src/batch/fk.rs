//! Batch forward kinematics (Eq. 1.7), eight configurations per lane set: the lane form of
//! [`crate::Model::fk_space`]'s forward pass (joint transforms, then T_s,i = T_s,p(i) T_p(i),i).

use super::load_lanes;
use crate::lanes::spatial::PoseL;
use crate::lanes::{F8, LANES};
use crate::model::{MAX_JOINTS, Model};
use crate::se3::Pose;

/// Joint frames T_s,i = (T_s,p · X_i) · Rot_z(θ_i) of one lane set into `t_sj` and the tool
/// pose, from θ_full lanes (the scalar forward pass's association; a placement whose rotation
/// relabels axes takes [`PoseL::mul_axes`]).
#[inline(always)]
pub(crate) fn forward_lanes(m: &Model, qf: &[F8; MAX_JOINTS], t_sj: &mut [PoseL; MAX_JOINTS]) -> PoseL {
    for i in 0..m.nj {
        let (s, c) = qf[i].sin_cos();
        let p = m.parents[i];
        let placed = if p == 0 {
            PoseL::splat(&m.x_rel[i])
        } else {
            t_sj[p - 1].mul_placement(&m.x_rel[i], m.x_axes[i].as_ref())
        };
        t_sj[i] = placed.turn(m.joints[i].kind, qf[i], s, c);
    }
    let l = m.tool_link;
    if l == 0 {
        PoseL::splat(&m.tool_in_joint)
    } else {
        t_sj[l - 1].mul_placement(&m.tool_in_joint, m.tool_axes.as_ref())
    }
}

/// The tool pose of one lane set on a serial chain: the running product kept in registers (no
/// joint frames stored), the same operations as [`forward_lanes`].
#[inline(always)]
fn serial_tool_lanes(m: &Model, qf: &[F8; MAX_JOINTS]) -> PoseL {
    let (s, c) = qf[0].sin_cos();
    let mut t = PoseL::splat(&m.x_rel[0]).turn(m.joints[0].kind, qf[0], s, c);
    for i in 1..m.nj {
        let (s, c) = qf[i].sin_cos();
        t = t.mul_placement(&m.x_rel[i], m.x_axes[i].as_ref()).turn(m.joints[i].kind, qf[i], s, c);
    }
    t.mul_placement(&m.tool_in_joint, m.tool_axes.as_ref())
}

#[inline(always)]
pub(crate) fn fk_all_chunks(m: &Model, q: &[f64], out: &mut [Pose]) {
    let mut qf = [F8::ZERO; MAX_JOINTS];
    let mut t_sj = [PoseL::ZERO; MAX_JOINTS];
    let count = out.len();
    for k0 in (0..count).step_by(LANES) {
        load_lanes(m, q, k0, true, &mut qf);
        let tool = if m.serial { serial_tool_lanes(m, &qf) } else { forward_lanes(m, &qf, &mut t_sj) };
        for l in 0..LANES.min(count - k0) {
            out[k0 + l] = tool.lane(l);
        }
    }
}
