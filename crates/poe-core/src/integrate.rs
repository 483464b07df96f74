//! Time integration of the forward dynamics: classical fourth-order Runge–Kutta (as the
//! dissertation's open-loop simulation, §3.1.1, after Hoffman & Frankel) and semi-implicit
//! (symplectic) Euler. The torque is held constant over a step (zero-order hold).

use crate::data::Data;
use crate::error::{Result, check_finite, check_vec};
use crate::model::{MAX_DOF, Model};
use crate::rnea::Environment;

impl Model {
    /// One RK4 step of ẋ = f(x), x = (θ, θ̇), f = (θ̇, FD(θ, θ̇, τ)), updating `q` and `qd` in place.
    /// Local error O(dt⁵). Never allocates.
    pub fn rk4_step(
        &self,
        data: &mut Data,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &[f64],
        env: &Environment,
        dt: f64,
    ) -> Result<()> {
        self.check_dynamics()?;
        let n = self.n;
        check_vec("joint positions", q, n)?;
        check_vec("joint velocities", qd, n)?;
        check_vec("joint torques", tau, n)?;
        check_finite("time step", core::slice::from_ref(&dt))?;
        env.check()?;
        let mut kq = [[0.0; MAX_DOF]; 4];
        let mut kv = [[0.0; MAX_DOF]; 4];
        let (mut qs, mut vs) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for stage in 0..4 {
            let h = match stage {
                0 => 0.0,
                1 | 2 => 0.5 * dt,
                _ => dt,
            };
            for i in 0..n {
                let (dq, dv) = if stage == 0 { (0.0, 0.0) } else { (kq[stage - 1][i], kv[stage - 1][i]) };
                qs[i] = q[i] + h * dq;
                vs[i] = qd[i] + h * dv;
            }
            self.forward_dynamics_unchecked(data, &qs[..n], &vs[..n], tau, env)?;
            kq[stage][..n].copy_from_slice(&vs[..n]);
            kv[stage][..n].copy_from_slice(&data.qdd[..n]);
        }
        for i in 0..n {
            q[i] += dt / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
            qd[i] += dt / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
        }
        Ok(())
    }

    /// One semi-implicit Euler step: θ̇ ← θ̇ + dt·θ̈(θ, θ̇, τ), then θ ← θ + dt·θ̇ (new θ̇).
    /// First order, but symplectic: energy errors stay bounded. Never allocates.
    pub fn semi_implicit_euler_step(
        &self,
        data: &mut Data,
        q: &mut [f64],
        qd: &mut [f64],
        tau: &[f64],
        env: &Environment,
        dt: f64,
    ) -> Result<()> {
        self.check_dynamics()?;
        let n = self.n;
        check_vec("joint positions", q, n)?;
        check_vec("joint velocities", qd, n)?;
        check_vec("joint torques", tau, n)?;
        check_finite("time step", core::slice::from_ref(&dt))?;
        env.check()?;
        self.forward_dynamics_unchecked(data, q, qd, tau, env)?;
        for i in 0..n {
            qd[i] += dt * data.qdd[i];
            q[i] += dt * qd[i];
        }
        Ok(())
    }

    /// Mechanical energy (kinetic ½θ̇ᵀM(θ)θ̇, potential −Σ m_i gᵀ p_cg,i over every link of the
    /// tree) [J] at (θ, θ̇) under gravity `g`. Uses `data` for M and FK; never allocates.
    pub fn energy(&self, data: &mut Data, q: &[f64], qd: &[f64], g: &nalgebra::Vector3<f64>) -> Result<(f64, f64)> {
        self.check_dynamics()?;
        let n = self.n;
        check_vec("joint positions", q, n)?;
        check_vec("joint velocities", qd, n)?;
        self.crba_unchecked(data, q);
        let mut kinetic = 0.0;
        for i in 0..n {
            for j in 0..n {
                kinetic += 0.5 * qd[i] * data.mass[(i, j)] * qd[j];
            }
        }
        self.forward_pass_dof(data, q);
        let mut potential = 0.0;
        for i in 0..self.nj {
            // Centre of gravity of link i in {s}: T_{s,j_i} applied to c = h/m.
            let gi = &self.inertia_j[i];
            if gi.mass > 0.0 {
                let c = data.t_sj[i].transform_point(&(gi.h / gi.mass));
                potential -= gi.mass * g.dot(&c);
            }
        }
        Ok((kinetic, potential))
    }
}
