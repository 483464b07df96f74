//! Poses, twists, wrenches and spatial inertias in [`F8`] lanes (eight configurations of a batch,
//! or eight columns of one call):
//! the lane forms of [`crate::se3`] and [`crate::inertia`], formula for formula and in the same
//! order of operations, so that each lane matches the scalar result to rounding (the batch
//! contract in [`crate::batch`]).

use crate::inertia::SpatialInertia;
use crate::lanes::F8;
use crate::model::JointKind;
use crate::placement::AxisMap;
use crate::se3::Pose;

/// A 3-vector of lanes.
pub(crate) type V3 = [F8; 3];
/// A twist (ω, v) or wrench (m, f) of lanes.
pub(crate) type V6 = [F8; 6];

pub(crate) const V6_ZERO: V6 = [F8::ZERO; 6];

#[inline(always)]
pub(crate) fn splat3(v: &nalgebra::Vector3<f64>) -> V3 {
    [F8::splat(v.x), F8::splat(v.y), F8::splat(v.z)]
}

#[inline(always)]
pub(crate) fn splat6(v: &nalgebra::Vector6<f64>) -> V6 {
    [F8::splat(v[0]), F8::splat(v[1]), F8::splat(v[2]), F8::splat(v[3]), F8::splat(v[4]), F8::splat(v[5])]
}

#[inline(always)]
pub(crate) fn cross(a: &V3, b: &V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn add3(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub3(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// A rotation (rows `r[i][j]`) and translation of lanes.
#[derive(Clone, Copy)]
pub(crate) struct PoseL {
    pub r: [[F8; 3]; 3],
    pub p: V3,
}

impl PoseL {
    pub(crate) const ZERO: PoseL = PoseL { r: [[F8::ZERO; 3]; 3], p: [F8::ZERO; 3] };

    /// The same pose in every lane.
    #[inline(always)]
    pub(crate) fn splat(x: &Pose) -> PoseL {
        let m = &x.rotation;
        let mut r = [[F8::ZERO; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = F8::splat(m[(i, j)]);
            }
        }
        PoseL { r, p: splat3(&x.translation) }
    }

    /// Lane `l` as a scalar pose.
    #[inline(always)]
    pub(crate) fn lane(&self, l: usize) -> Pose {
        let r = &self.r;
        Pose::new(
            nalgebra::Matrix3::new(
                r[0][0].0[l],
                r[0][1].0[l],
                r[0][2].0[l],
                r[1][0].0[l],
                r[1][1].0[l],
                r[1][2].0[l],
                r[2][0].0[l],
                r[2][1].0[l],
                r[2][2].0[l],
            ),
            nalgebra::Vector3::new(self.p[0].0[l], self.p[1].0[l], self.p[2].0[l]),
        )
    }

    /// R v.
    #[inline(always)]
    pub(crate) fn rotate(&self, v: &V3) -> V3 {
        let r = &self.r;
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ]
    }

    /// Rᵀ v.
    #[inline(always)]
    pub(crate) fn rotate_back(&self, v: &V3) -> V3 {
        let r = &self.r;
        [
            r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
            r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
            r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
        ]
    }

    /// T·X for a constant X (the scalar [`Pose::mul`], X's entries broadcast).
    #[inline(always)]
    pub(crate) fn mul_const(&self, x: &Pose) -> PoseL {
        let a = &self.r;
        let (b, bp) = (&x.rotation, &x.translation);
        let mut r = [[F8::ZERO; 3]; 3];
        let mut p = [F8::ZERO; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = a[i][0] * b[(0, j)] + a[i][1] * b[(1, j)] + a[i][2] * b[(2, j)];
            }
            p[i] = a[i][0] * bp.x + a[i][1] * bp.y + a[i][2] * bp.z + self.p[i];
        }
        PoseL { r, p }
    }

    /// T·X for a constant X whose rotation is the signed permutation `a`
    /// ([`crate::placement`]): the rotation's columns are T's, chosen and signed, with the bits
    /// of [`PoseL::mul_const`] (up to signed zeros); the translation as there.
    #[inline(always)]
    pub(crate) fn mul_axes(&self, a: &AxisMap, x: &Pose) -> PoseL {
        let r0 = &self.r;
        let bp = &x.translation;
        let mut r = [[F8::ZERO; 3]; 3];
        let mut p = [F8::ZERO; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = r0[i][a.row[j].index()] * a.sign[j];
            }
            p[i] = r0[i][0] * bp.x + r0[i][1] * bp.y + r0[i][2] * bp.z + self.p[i];
        }
        PoseL { r, p }
    }

    /// T·X with X's rotation a signed permutation when `a` is given, else [`PoseL::mul_const`].
    #[inline(always)]
    pub(crate) fn mul_placement(&self, x: &Pose, a: Option<&AxisMap>) -> PoseL {
        match a {
            Some(a) => self.mul_axes(a, x),
            None => self.mul_const(x),
        }
    }

    /// T·Rot_z(θ) (revolute, from sin and cos) or T·Trans_z(θ) (prismatic): the lane form of
    /// [`crate::fk`]'s `joint_transform` on a pose of lanes.
    #[inline(always)]
    pub(crate) fn turn(&self, kind: JointKind, theta: F8, s: F8, c: F8) -> PoseL {
        let mut out = *self;
        match kind {
            JointKind::Revolute => {
                for i in 0..3 {
                    out.r[i][0] = c * self.r[i][0] + s * self.r[i][1];
                    out.r[i][1] = c * self.r[i][1] - s * self.r[i][0];
                }
            }
            JointKind::Prismatic => {
                for i in 0..3 {
                    out.p[i] = self.p[i] + self.r[i][2] * theta;
                }
            }
        }
        out
    }

    /// Ad_{T⁻¹} V ([`Pose::inv_act_twist`]): ω' = Rᵀω, v' = Rᵀ(v − p × ω).
    #[inline(always)]
    pub(crate) fn inv_act_twist(&self, v: &V6) -> V6 {
        let w = [v[0], v[1], v[2]];
        let l = [v[3], v[4], v[5]];
        let wb = self.rotate_back(&w);
        let vb = self.rotate_back(&sub3(&l, &cross(&self.p, &w)));
        [wb[0], wb[1], wb[2], vb[0], vb[1], vb[2]]
    }

    /// Ad_{T⁻¹}ᵀ F ([`Pose::act_wrench`]): f' = Rf, m' = Rm + p × Rf.
    #[inline(always)]
    pub(crate) fn act_wrench(&self, f: &V6) -> V6 {
        let fa = self.rotate(&[f[3], f[4], f[5]]);
        let ma = add3(&self.rotate(&[f[0], f[1], f[2]]), &cross(&self.p, &fa));
        [ma[0], ma[1], ma[2], fa[0], fa[1], fa[2]]
    }
}

/// X·Rot_z(θ) or X·Trans_z(θ) for a constant joint placement X ([`crate::fk`]'s
/// `joint_transform`), from the lanes' sin θ and cos θ (revolute) or θ (prismatic).
#[inline(always)]
pub(crate) fn joint_transform(x: &Pose, kind: JointKind, theta: F8, s: F8, c: F8) -> PoseL {
    let r = &x.rotation;
    let k = |i: usize, j: usize| F8::splat(r[(i, j)]);
    match kind {
        JointKind::Revolute => {
            let mut out = PoseL { r: [[F8::ZERO; 3]; 3], p: splat3(&x.translation) };
            for i in 0..3 {
                out.r[i][0] = c * k(i, 0) + s * k(i, 1);
                out.r[i][1] = c * k(i, 1) - s * k(i, 0);
                out.r[i][2] = k(i, 2);
            }
            out
        }
        JointKind::Prismatic => {
            let mut out = PoseL::splat(x);
            for i in 0..3 {
                out.p[i] = F8::splat(x.translation[i]) + k(i, 2) * theta;
            }
            out
        }
    }
}

/// A spatial inertia of lanes ([`SpatialInertia`]): mass, first moment h, I_o (rows).
#[derive(Clone, Copy)]
pub(crate) struct InertiaL {
    pub mass: F8,
    pub h: V3,
    pub i_o: [[F8; 3]; 3],
}

impl InertiaL {
    pub(crate) const ZERO: InertiaL = InertiaL { mass: F8::ZERO, h: [F8::ZERO; 3], i_o: [[F8::ZERO; 3]; 3] };

    #[inline(always)]
    pub(crate) fn splat(g: &SpatialInertia) -> InertiaL {
        let mut i_o = [[F8::ZERO; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                i_o[i][j] = F8::splat(g.i_o[(i, j)]);
            }
        }
        InertiaL { mass: F8::splat(g.mass), h: splat3(&g.h), i_o }
    }

    /// G V for a constant G (the same in every lane: its entries broadcast where used rather
    /// than held in registers), the same operations as [`SpatialInertia::mul_twist`].
    #[inline(always)]
    pub(crate) fn const_mul_twist(g: &SpatialInertia, v: &V6) -> V6 {
        let w = [v[0], v[1], v[2]];
        let l = [v[3], v[4], v[5]];
        let i = &g.i_o;
        let h = splat3(&g.h);
        let iw = [
            w[0] * i[(0, 0)] + w[1] * i[(0, 1)] + w[2] * i[(0, 2)],
            w[0] * i[(1, 0)] + w[1] * i[(1, 1)] + w[2] * i[(1, 2)],
            w[0] * i[(2, 0)] + w[1] * i[(2, 1)] + w[2] * i[(2, 2)],
        ];
        let m = add3(&iw, &cross(&h, &l));
        let hw = cross(&h, &w);
        [m[0], m[1], m[2], l[0] * g.mass - hw[0], l[1] * g.mass - hw[1], l[2] * g.mass - hw[2]]
    }

    /// Sum of two inertias in one frame.
    #[inline(always)]
    pub(crate) fn add(&self, o: &InertiaL) -> InertiaL {
        let mut i_o = self.i_o;
        for i in 0..3 {
            for j in 0..3 {
                i_o[i][j] += o.i_o[i][j];
            }
        }
        InertiaL { mass: self.mass + o.mass, h: add3(&self.h, &o.h), i_o }
    }

    /// This inertia (in frame b) in frame a, `t` = T_ab ([`SpatialInertia::transformed`]):
    /// h' = Rh + m p, I_o' = R I_o Rᵀ − Rh pᵀ − p h'ᵀ + (Rh·p + p·h') 1 (upper triangle,
    /// mirrored).
    #[inline(always)]
    pub(crate) fn transformed(&self, t: &PoseL) -> InertiaL {
        let (r, p, m) = (&t.r, &t.p, self.mass);
        let rh = t.rotate(&self.h);
        let h = [rh[0] + p[0] * m, rh[1] + p[1] * m, rh[2] + p[2] * m];
        // R I_o, then (R I_o) Rᵀ.
        let mut ri = [[F8::ZERO; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                ri[i][j] = r[i][0] * self.i_o[0][j] + r[i][1] * self.i_o[1][j] + r[i][2] * self.i_o[2][j];
            }
        }
        let diag = (rh[0] * p[0] + rh[1] * p[1] + rh[2] * p[2]) + (p[0] * h[0] + p[1] * h[1] + p[2] * h[2]);
        let mut i_o = [[F8::ZERO; 3]; 3];
        for i in 0..3 {
            for j in i..3 {
                let rot = ri[i][0] * r[j][0] + ri[i][1] * r[j][1] + ri[i][2] * r[j][2];
                let v = rot - rh[i] * p[j] - p[i] * h[j];
                i_o[i][j] = v;
                i_o[j][i] = v;
            }
            i_o[i][i] += diag;
        }
        InertiaL { mass: m, h, i_o }
    }
}
