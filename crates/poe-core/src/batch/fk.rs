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

/// The batch FK of `q` into `out`; `AVX512`: this copy is compiled for AVX-512F (the batch
/// dispatch's `avx512` path, taken only on a CPU that has it), and stores whole lane sets of
/// poses through [`store_poses_avx512`].
#[inline(always)]
pub(crate) fn fk_all_chunks<const AVX512: bool>(m: &Model, q: &[f64], out: &mut [Pose]) {
    let mut qf = [F8::ZERO; MAX_JOINTS];
    let mut t_sj = [PoseL::ZERO; MAX_JOINTS];
    let count = out.len();
    for k0 in (0..count).step_by(LANES) {
        load_lanes(m, q, k0, true, &mut qf);
        let tool = if m.serial { serial_tool_lanes(m, &qf) } else { forward_lanes(m, &qf, &mut t_sj) };
        #[cfg(target_arch = "x86_64")]
        if AVX512 && let Ok(chunk) = <&mut [Pose; LANES]>::try_from(&mut out[k0..(k0 + LANES).min(count)]) {
            // A whole lane set. SAFETY: `AVX512` copies run only inside the dispatch's AVX-512F
            // function, which is called only after `is_x86_feature_detected!("avx512f")`.
            unsafe { store_poses_avx512(&tool, chunk) };
            continue;
        }
        for l in 0..LANES.min(count - k0) {
            out[k0 + l] = tool.lane(l);
        }
    }
}

/// Lane l of `t` into `out[l]`, l < 8, by an 8 × 12 transpose in registers: rows 0–7 of the lane
/// pose (R's first eight entries, column-major) in three shuffle stages, rows 8–11 (R₂₂, p) in
/// two, then one 64-byte and one 32-byte store per pose ([`Pose`] is twelve `f64` in a row,
/// `repr(C)`). The scalar form, `out[l] = t.lane(l)`, extracts and stores 96 numbers one by one.
/// Values are moved, never computed on: the bits are those of [`PoseL::lane`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store_poses_avx512(t: &PoseL, out: &mut [Pose; LANES]) {
    use core::arch::x86_64::*;
    const _: () = assert!(core::mem::size_of::<Pose>() == 12 * 8 && LANES == 8);
    let r = &t.r;
    let rows =
        [r[0][0], r[1][0], r[2][0], r[0][1], r[1][1], r[2][1], r[0][2], r[1][2], r[2][2], t.p[0], t.p[1], t.p[2]];
    // SAFETY (loads): each F8 is eight f64, 64-byte aligned.
    let ld = |k: usize| unsafe { _mm512_load_pd(rows[k].0.as_ptr()) };
    let x: [__m512d; 12] = core::array::from_fn(ld);
    // Stage 1: pairs of rows, even and odd lanes interleaved.
    let lo = |a: __m512d, b: __m512d| _mm512_unpacklo_pd(a, b);
    let hi = |a: __m512d, b: __m512d| _mm512_unpackhi_pd(a, b);
    let t1 = [lo(x[0], x[1]), hi(x[0], x[1]), lo(x[2], x[3]), hi(x[2], x[3])];
    let t2 = [lo(x[4], x[5]), hi(x[4], x[5]), lo(x[6], x[7]), hi(x[6], x[7])];
    let t3 = [lo(x[8], x[9]), hi(x[8], x[9]), lo(x[10], x[11]), hi(x[10], x[11])];
    // Stage 2: 128-bit pieces of two stage-1 vectors, so each 256-bit half holds four rows of one
    // lane: `even` takes pieces 0 and 2 of a and b (lanes 0, 4 or 1, 5 …), `odd` pieces 1 and 3.
    let even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
    let odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    let p2 = |a: __m512d, b: __m512d, idx: __m512i| _mm512_permutex2var_pd(a, idx, b);
    // u[k]: rows 0–3 (or 4–7, 8–11) of lanes (k, k + 4) for k = 0, 2, 1, 3 in that order.
    let u = |s: &[__m512d; 4]| [p2(s[0], s[2], even), p2(s[0], s[2], odd), p2(s[1], s[3], even), p2(s[1], s[3], odd)];
    let (ua, ub, uc) = (u(&t1), u(&t2), u(&t3));
    // Lanes of u[j] in order: j = 0 → lanes 0, 4; 1 → 2, 6; 2 → 1, 5; 3 → 3, 7.
    const LANE_OF: [(usize, usize); 4] = [(0, 4), (2, 6), (1, 5), (3, 7)];
    let dst = out.as_mut_ptr() as *mut f64;
    for (j, &(l0, l1)) in LANE_OF.iter().enumerate() {
        // Stage 3: rows 0–3 and 4–7 of one lane side by side (low halves, then high halves).
        let first = _mm512_shuffle_f64x2::<0b01_00_01_00>(ua[j], ub[j]);
        let second = _mm512_shuffle_f64x2::<0b11_10_11_10>(ua[j], ub[j]);
        let (tail0, tail1) = (_mm512_castpd512_pd256(uc[j]), _mm512_extractf64x4_pd::<1>(uc[j]));
        // SAFETY (stores): `out` holds eight poses of twelve f64 each, so lanes l0 and l1 write
        // within it; unaligned stores.
        unsafe {
            _mm512_storeu_pd(dst.add(12 * l0), first);
            _mm256_storeu_pd(dst.add(12 * l0 + 8), tail0);
            _mm512_storeu_pd(dst.add(12 * l1), second);
            _mm256_storeu_pd(dst.add(12 * l1 + 8), tail1);
        }
    }
}
