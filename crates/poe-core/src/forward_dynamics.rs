//! Forward dynamics θ̈ = M⁻¹(θ)(τ − h(θ, θ̇) − J_bᵀ F_tip) (Eq. 1.2–1.3), by RNEA for h, CRBA for
//! M and an in-place Cholesky solve. For a mimic model both are the coupled ones (τ = Gᵀτ_full,
//! M = GᵀM_full G), so θ̈ is the DoF acceleration of the coupled system.

use crate::data::Data;
use crate::error::{Error, Result, check_vec, finite_result};
use crate::math::sqrt;
use crate::model::Model;
use crate::rnea::Environment;

impl Model {
    pub(crate) fn forward_dynamics_unchecked(
        &self,
        data: &mut Data,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        env: &Environment,
    ) -> Result<()> {
        let n = self.n;
        self.rnea_unchecked(data, q, qd, None, env);
        for i in 0..n {
            data.qdd[i] = tau[i] - data.tau[i];
        }
        // rnea_unchecked already filled t_rel for this q: CRBA reuses it.
        self.crba_from_transforms(data);
        // Cholesky M = L Lᵀ, L in the lower triangle of `chol`.
        let (m, l) = (&data.mass, &mut data.chol);
        for j in 0..n {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[(j, k)] * l[(j, k)];
            }
            if !(d > 0.0) {
                return Err(Error::SingularMassMatrix);
            }
            let d = sqrt(d);
            l[(j, j)] = d;
            let inv = 1.0 / d;
            for i in j + 1..n {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= l[(i, k)] * l[(j, k)];
                }
                l[(i, j)] = s * inv;
            }
        }
        let x = &mut data.qdd;
        for i in 0..n {
            let mut s = x[i];
            for k in 0..i {
                s -= l[(i, k)] * x[k];
            }
            x[i] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= l[(k, i)] * x[k];
            }
            x[i] = s / l[(i, i)];
        }
        Ok(())
    }

    /// Forward dynamics: θ̈ = M(θ)⁻¹ (τ − h(θ, θ̇) − J_bᵀ(θ) F_tip) (Eq. 1.3), with h including the
    /// viscous friction −η θ̇ of `env`. Returns θ̈ [rad/s²] (stored in `data`, which also holds
    /// M(θ) afterwards). Never allocates.
    ///
    /// # Errors
    /// [`Error::SizeMismatch`] / [`Error::NonFinite`] for bad inputs;
    /// [`Error::SingularMassMatrix`] if M(θ) is not positive definite (massless end links).
    pub fn forward_dynamics<'d>(
        &self,
        data: &'d mut Data,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        env: &Environment,
    ) -> Result<&'d [f64]> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        check_vec("joint torques", tau, self.n)?;
        env.check()?;
        self.forward_dynamics_unchecked(data, q, qd, tau, env)?;
        finite_result("joint accelerations", data.qdd())
    }
}
