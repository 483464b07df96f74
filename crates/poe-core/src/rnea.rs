//! Recursive Newton–Euler inverse dynamics (Eq. 1.1, §3.1.1; MR §8.3.2, Featherstone 2008 ch. 5).
//!
//! On a tree (MR §8.4; Featherstone 2008 §5.3, parent indices λ(i)) the forward pass starts each
//! joint from its parent link's twist and acceleration, and the backward pass adds each link's
//! wrench to its parent's. Mimic joints: the recursion runs at the expanded θ_full = Gθ + offset,
//! θ̇_full = Gθ̇, θ̈_full = Gθ̈, and the result is τ = Gᵀτ_full — the generalized force of the
//! coupled system (virtual work: δW = τ_fullᵀ G δθ), what Pinocchio's mimic model returns.

use crate::data::Data;
use crate::error::{Result, check_finite, check_vec, finite_result};
use crate::model::{JointKind, Model};
use crate::se3::{Twist, Wrench, angular, linear, stack};
use nalgebra::Vector3;

/// The world a chain moves in: gravity, a wrench at the tool, viscous joint friction.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(default, deny_unknown_fields))]
pub struct Environment {
    /// Gravitational acceleration g in {s} [m/s²]. Default (0, 0, −9.81).
    pub gravity: Vector3<f64>,
    /// F_tip = (m, f): the wrench the tool applies to the environment, in the tool frame
    /// [N·m, N] (as MR's `Ftip`). Default zero.
    pub f_tip: Wrench,
    /// η ≥ 0 of the viscous friction τ_fr = −η θ̇ at every joint (§3.1.2) [N·m·s/rad]. Default 0.
    pub friction: f64,
}

impl Default for Environment {
    fn default() -> Self {
        Environment { gravity: Vector3::new(0.0, 0.0, -9.81), f_tip: Wrench::zeros(), friction: 0.0 }
    }
}

impl Environment {
    /// No gravity, no tip wrench, no friction.
    pub const NONE: Environment = Environment {
        gravity: Vector3::new(0.0, 0.0, 0.0),
        f_tip: Wrench::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        friction: 0.0,
    };

    /// Gravity only.
    pub fn gravity(g: Vector3<f64>) -> Environment {
        Environment { gravity: g, ..Environment::NONE }
    }

    pub(crate) fn check(&self) -> Result<()> {
        check_finite("gravity", self.gravity.as_slice())?;
        check_finite("tip wrench", self.f_tip.as_slice())?;
        check_finite("friction", core::slice::from_ref(&self.friction))
    }
}

impl Model {
    /// RNEA without input checks; `qdd = None` means θ̈ = 0.
    pub(crate) fn rnea_unchecked(
        &self,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        qdd: Option<&[f64]>,
        env: &Environment,
    ) {
        let nj = self.nj;
        // A serial chain (every joint a DoF) runs on θ, θ̇, θ̈ as given; a tree on the expanded
        // θ_full, θ̇_full, θ̈_full (kept on the stack).
        const ZEROS: [f64; crate::MAX_JOINTS] = [0.0; crate::MAX_JOINTS];
        let full;
        let (qf, qdf, qddf): (&[f64], &[f64], &[f64]) = if self.serial {
            (q, qd, qdd.unwrap_or(&ZEROS[..nj]))
        } else {
            full = (self.expand(q, true), self.expand(qd, false), qdd.map_or(ZEROS, |x| self.expand(x, false)));
            (&full.0[..nj], &full.1[..nj], &full.2[..nj])
        };
        self.relative_transforms(data, qf);
        // Forward: V_i = Ad_{T_{i,p}} V_p + A_i θ̇_i,
        //          V̇_i = Ad_{T_{i,p}} V̇_p + ad_{V_i} A_i θ̇_i + A_i θ̈_i, with V̇_0 = (0, −g).
        let a0 = stack(&Vector3::zeros(), &(-env.gravity));
        for i in 0..nj {
            let t = &data.t_rel[i];
            let p = self.parents[i];
            let (v_prev, a_prev) = if p == 0 { (Twist::zeros(), a0) } else { (data.vel[p - 1], data.acc[p - 1]) };
            let mut v = t.inv_act_twist(&v_prev);
            let mut a = t.inv_act_twist(&a_prev);
            let (qdi, qddi) = (qdf[i], qddf[i]);
            match self.joints[i].kind {
                JointKind::Revolute => {
                    // ad_V (e_z θ̇, 0) = θ̇ (ω_y, −ω_x, 0; v_y, −v_x, 0), V before adding θ̇.
                    a[0] += v[1] * qdi;
                    a[1] -= v[0] * qdi;
                    a[3] += v[4] * qdi;
                    a[4] -= v[3] * qdi;
                    a[2] += qddi;
                    v[2] += qdi;
                }
                JointKind::Prismatic => {
                    // ad_V (0, e_z θ̇) = θ̇ (0; ω_y, −ω_x, 0).
                    a[3] += v[1] * qdi;
                    a[4] -= v[0] * qdi;
                    a[5] += qddi;
                    v[5] += qdi;
                }
            }
            data.vel[i] = v;
            data.acc[i] = a;
            data.f_child[i] = Wrench::zeros();
        }
        // The tool's wrench acts on the tool's link (nothing when the tool is on the base).
        if self.tool_link > 0 {
            data.f_child[self.tool_link - 1] = self.tool_in_joint.act_wrench(&env.f_tip);
        }
        // Backward: F_i = G_i V̇_i − ad_{V_i}ᵀ G_i V_i + Σ_children Ad_{T_{c,i}}ᵀ F_c,
        // τ_full,i = A_iᵀ F_i, τ_k = Σ_{i follows k} mult_i τ_full,i (+ η θ̇_k).
        data.tau[..self.n].fill(0.0);
        for i in (0..nj).rev() {
            let g = &self.inertia_j[i];
            let v = &data.vel[i];
            let p = g.mul_twist(v);
            let (w, l) = (angular(v), linear(v));
            let (pm, pf) = (angular(&p), linear(&p));
            let mut f = g.mul_twist(&data.acc[i]);
            let bias = stack(&(w.cross(&pm) + l.cross(&pf)), &w.cross(&pf));
            f += bias + data.f_child[i];
            data.force[i] = f;
            let ti = match self.joints[i].kind {
                JointKind::Revolute => f[2],
                JointKind::Prismatic => f[5],
            };
            let k = self.dof_of[i];
            data.tau[k] += if self.joints[i].mimic.is_some() { self.mult[i] * ti } else { ti };
            let parent = self.parents[i];
            if parent > 0 {
                let up = data.t_rel[i].act_wrench(&f);
                data.f_child[parent - 1] += up;
            }
        }
        for k in 0..self.n {
            data.tau[k] += env.friction * qd[k];
        }
    }

    /// Inverse dynamics τ = M(θ)θ̈ + h(θ, θ̇) + J_bᵀ(θ)F_tip (Eq. 1.1), by recursive Newton–Euler.
    ///
    /// h holds the Coriolis, centripetal and gravity terms and the viscous friction η θ̇ the
    /// actuators must overcome (§3.1.2). Inputs `q`, `qd`, `qdd` have `dof()` entries [rad, rad/s,
    /// rad/s²]; returns τ [N·m] (stored in `data`), for a mimic model τ = Gᵀτ_full (module docs).
    /// Never allocates.
    ///
    /// ```
    /// use poe_core::{Data, Environment, robots};
    /// let model = robots::sawyer();
    /// let mut data = Data::new(&model);
    /// let z = [0.0; 7];
    /// let tau = model.rnea(&mut data, &z, &z, &z, &Environment::default()).unwrap();
    /// assert!(tau[1] < -30.0); // joint 2 holds the outstretched arm against gravity
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::SizeMismatch`] or [`crate::Error::NonFinite`] for a bad input;
    /// [`crate::Error::NonFiniteResult`] when finite inputs overflow (e.g. θ̇ ≈ 1e200), here and
    /// in the other torque functions below.
    pub fn rnea<'d>(
        &self,
        data: &'d mut Data,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        env: &Environment,
    ) -> Result<&'d [f64]> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        check_vec("joint accelerations", qdd, self.n)?;
        env.check()?;
        self.rnea_unchecked(data, q, qd, Some(qdd), env);
        finite_result("joint torques", data.tau())
    }

    /// h(θ, θ̇) = RNEA(θ, θ̇, 0) (Eq. 3.2): Coriolis, centripetal, gravity and friction torques,
    /// plus J_bᵀF_tip when `env` has a tip wrench.
    pub fn bias<'d>(&self, data: &'d mut Data, q: &[f64], qd: &[f64], env: &Environment) -> Result<&'d [f64]> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        env.check()?;
        self.rnea_unchecked(data, q, qd, None, env);
        finite_result("joint torques", data.tau())
    }

    /// Gravity torques g(θ) = RNEA(θ, 0, 0) with gravity `g` only (MR `GravityForces`).
    pub fn gravity_torques<'d>(&self, data: &'d mut Data, q: &[f64], g: &Vector3<f64>) -> Result<&'d [f64]> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        check_finite("gravity", g.as_slice())?;
        let zero = [0.0; crate::MAX_DOF];
        self.rnea_unchecked(data, q, &zero[..self.n], None, &Environment::gravity(*g));
        finite_result("joint torques", data.tau())
    }

    /// J_bᵀ(θ) F_tip: the joint torques that make the tool apply the wrench `f_tip` (tool frame),
    /// computed by RNEA without gravity or motion (MR `EndEffectorForces`).
    pub fn tip_torques<'d>(&self, data: &'d mut Data, q: &[f64], f_tip: &Wrench) -> Result<&'d [f64]> {
        check_vec("joint positions", q, self.n)?;
        check_finite("tip wrench", f_tip.as_slice())?;
        let zero = [0.0; crate::MAX_DOF];
        let env = Environment { f_tip: *f_tip, ..Environment::NONE };
        self.rnea_unchecked(data, q, &zero[..self.n], None, &env);
        finite_result("joint torques", data.tau())
    }

    /// c(θ, θ̇) = RNEA(θ, θ̇, 0) without gravity, tip wrench or friction: the Coriolis and
    /// centripetal torques (MR `VelQuadraticForces`).
    pub fn velocity_torques<'d>(&self, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d [f64]> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        self.rnea_unchecked(data, q, qd, None, &Environment::NONE);
        finite_result("joint torques", data.tau())
    }
}
