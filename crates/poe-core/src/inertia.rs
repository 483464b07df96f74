//! Spatial inertia G = [[I_o, [h]], [[h]ᵀ, m·1]] about a frame's origin, with h = m·c, stored in
//! its ten-number form. Expressed in a CG frame (c = 0) it is MR's G = diag(I_b, m·1) (Eq. 3.3).

use crate::math::mul_add;
use crate::se3::{Pose, Twist, Wrench};
use crate::so3::hat;
use nalgebra::{Matrix3, Matrix6, Vector3};

/// A spatial inertia about the origin of the frame it is expressed in.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct SpatialInertia {
    /// Mass m [kg].
    pub mass: f64,
    /// First moment h = m·c [kg·m], c the centre of gravity in this frame.
    pub h: Vector3<f64>,
    /// Rotational inertia about this frame's origin, in its axes [kg·m²]: I_o = I_c − m[c]².
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_rows"))]
    pub i_o: Matrix3<f64>,
}

impl SpatialInertia {
    /// The zero inertia (a massless body).
    pub const ZERO: SpatialInertia = SpatialInertia {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The inertia of a body of mass `m` whose rotational inertia about its CG is `i_cg` in the
    /// axes of the CG frame `t_cg` (the CG frame's pose in the frame of the result).
    pub fn from_cg(mass: f64, i_cg: &Matrix3<f64>, t_cg: &Pose) -> Self {
        let r = &t_cg.rotation;
        let c = t_cg.translation;
        let hc = hat(&c);
        SpatialInertia { mass, h: c * mass, i_o: r * i_cg * r.transpose() - hc * hc * mass }
    }

    /// G V = (I_o ω + h × v, m v − h × ω): the momentum of the body moving with twist V.
    ///
    /// Written out so that the products fuse where the build has FMA ([`crate::math::mul_add`]);
    /// a build without FMA performs exactly the operations of `I_o ω + h × v` and `m v − h × ω`
    /// in nalgebra's order (and of the batch lanes' `const_mul_twist`), so the same bits.
    #[inline(always)]
    pub fn mul_twist(&self, v: &Twist) -> Wrench {
        let (w, l) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let (i, h, m) = (&self.i_o, [self.h.x, self.h.y, self.h.z], self.mass);
        // a × b, each entry a_j b_k − a_k b_j with the first product fused.
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                mul_add(a[1], b[2], -(a[2] * b[1])),
                mul_add(a[2], b[0], -(a[0] * b[2])),
                mul_add(a[0], b[1], -(a[1] * b[0])),
            ]
        };
        let (hl, hw) = (cross(h, l), cross(h, w));
        let iw = |k: usize| mul_add(w[2], i[(k, 2)], mul_add(w[1], i[(k, 1)], w[0] * i[(k, 0)]));
        let lin = |k: usize| mul_add(l[k], m, -hw[k]);
        Wrench::new(iw(0) + hl[0], iw(1) + hl[1], iw(2) + hl[2], lin(0), lin(1), lin(2))
    }

    /// This inertia, given in frame b, expressed in frame a, where `t_ab` = (R, p) is b in a:
    /// G_a = Ad_{T_ba}ᵀ G_b Ad_{T_ba}. No division: with h' = Rh + m p (the new first moment),
    /// I_o' = R I_o Rᵀ − ([Rh][p] + [p][Rh]) − m[p]² = R I_o Rᵀ − Rh pᵀ − p h'ᵀ + (Rh·p + p·h') 1
    /// (from [a][b] + [b][a] = b aᵀ + a bᵀ − 2(a·b)1 and [p]² = p pᵀ − |p|² 1). I_o' is
    /// symmetric: its upper triangle is computed and mirrored (exactly symmetric).
    #[inline(always)]
    pub fn transformed(&self, t_ab: &Pose) -> SpatialInertia {
        let r = &t_ab.rotation;
        let p = t_ab.translation;
        let m = self.mass;
        let i = &self.i_o;
        // Products written out so that they fuse where the build has FMA (crate::math::mul_add).
        let dot3 = |a: [f64; 3], b: [f64; 3]| mul_add(a[2], b[2], mul_add(a[1], b[1], a[0] * b[0]));
        let row = |k: usize| [r[(k, 0)], r[(k, 1)], r[(k, 2)]];
        let rows = [row(0), row(1), row(2)];
        let h0 = [self.h.x, self.h.y, self.h.z];
        // Written out: `array::map` is not always inlined in the mass matrix's loop.
        let rh = [dot3(rows[0], h0), dot3(rows[1], h0), dot3(rows[2], h0)];
        let h = [mul_add(p[0], m, rh[0]), mul_add(p[1], m, rh[1]), mul_add(p[2], m, rh[2])];
        // ri = R I_o, row by row (I_o's columns are its rows: it is symmetric).
        let col = |k: usize| [i[(0, k)], i[(1, k)], i[(2, k)]];
        let cols = [col(0), col(1), col(2)];
        let ri_row = |rk: [f64; 3]| [dot3(rk, cols[0]), dot3(rk, cols[1]), dot3(rk, cols[2])];
        let ri = [ri_row(rows[0]), ri_row(rows[1]), ri_row(rows[2])];
        let pv = [p.x, p.y, p.z];
        let diag = dot3(rh, pv) + dot3(pv, h);
        let mut i_o = Matrix3::zeros();
        for a in 0..3 {
            for b in a..3 {
                let rot = dot3(ri[a], rows[b]);
                let v = mul_add(-pv[a], h[b], mul_add(-rh[a], pv[b], rot));
                i_o[(a, b)] = v;
                i_o[(b, a)] = v;
            }
            i_o[(a, a)] += diag;
        }
        SpatialInertia { mass: m, h: Vector3::new(h[0], h[1], h[2]), i_o }
    }

    /// Sum of two inertias expressed in the same frame.
    #[inline]
    pub fn add(&self, o: &SpatialInertia) -> SpatialInertia {
        SpatialInertia { mass: self.mass + o.mass, h: self.h + o.h, i_o: self.i_o + o.i_o }
    }

    /// The 6×6 matrix [[I_o, [h]], [[h]ᵀ, m·1]] in (ω, v) order.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut g = Matrix6::zeros();
        let hh = hat(&self.h);
        g.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i_o);
        g.fixed_view_mut::<3, 3>(0, 3).copy_from(&hh);
        g.fixed_view_mut::<3, 3>(3, 0).copy_from(&hh.transpose());
        g.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * self.mass));
        g
    }
}
