//! Exact joint rates along a task (§3.2.3 made exact): θ̇ = J†V and θ̈ = d/dt(J†V) through the
//! Jacobian and its time derivative, for full-pose tasks (J_s) and position-only tasks (the point
//! Jacobian of the tool origin).

use crate::path::cartesian::TaskSample;
use nalgebra::{SMatrix, Vector3};
use poe_core::dls::Cholesky;
use poe_core::se3::point_velocity;
use poe_core::{Data, MAX_DOF, Model};

/// Minimum-norm solution of A x = b for a full-row-rank A (r × n, r = 3 or 6):
/// x = Aᵀy with y = (AAᵀ + λ²1)⁻¹b. Returns (x, y).
fn pinv_solve<const R: usize>(
    a: &SMatrix<f64, R, MAX_DOF>,
    b: &SMatrix<f64, R, 1>,
    n: usize,
    damping: f64,
) -> Option<([f64; MAX_DOF], SMatrix<f64, R, 1>)> {
    let mut aat = [[0.0; R]; R];
    for i in 0..R {
        for j in 0..=i {
            aat[i][j] = (0..n).map(|k| a[(i, k)] * a[(j, k)]).sum();
        }
    }
    let y = SMatrix::<f64, R, 1>::from(Cholesky::<R>::factor(&aat, R, damping * damping)?.solve((*b).into()));
    let mut x = [0.0; MAX_DOF];
    for k in 0..n {
        x[k] = (0..R).map(|i| a[(i, k)] * y[i]).sum();
    }
    Some((x, y))
}

/// θ̇ = J†V and θ̈ = d/dt(J†V) for task rows J (r × n) with derivative J̇, task rate `v` and its
/// derivative `v_dot`. Differentiating J† = Jᵀ(JJᵀ + λ²)⁻¹ gives
/// θ̈ = J†(V̇ − J̇θ̇) + (1 − J†J) J̇ᵀy with y = (JJᵀ + λ²)⁻¹V: the minimum-norm acceleration plus
/// the null-space term that keeps θ̈ the true derivative of the minimum-norm rate (without it a
/// redundant arm's θ̈ disagrees with the differenced θ̇).
fn min_norm_rates<const R: usize>(
    j: &SMatrix<f64, R, MAX_DOF>,
    jd: &SMatrix<f64, R, MAX_DOF>,
    v: &SMatrix<f64, R, 1>,
    v_dot: &SMatrix<f64, R, 1>,
    n: usize,
    damping: f64,
) -> Option<([f64; MAX_DOF], [f64; MAX_DOF])> {
    let (qd, y) = pinv_solve(j, v, n, damping)?;
    let mut bias = SMatrix::<f64, R, 1>::zeros();
    for k in 0..n {
        bias += jd.column(k) * qd[k];
    }
    let (mut qdd, _) = pinv_solve(j, &(v_dot - bias), n, damping)?;
    // z = J̇ᵀy; add z − J†(J z).
    let mut z = [0.0; MAX_DOF];
    for k in 0..n {
        z[k] = (0..R).map(|i| jd[(i, k)] * y[i]).sum();
    }
    let mut jz = SMatrix::<f64, R, 1>::zeros();
    for k in 0..n {
        jz += j.column(k) * z[k];
    }
    let (proj, _) = pinv_solve(j, &jz, n, damping)?;
    for k in 0..n {
        qdd[k] += z[k] - proj[k];
    }
    Some((qd, qdd))
}

/// θ̇ and θ̈ at `q` for the task sample (exact, through J† and J̇); `None` when JJᵀ is singular.
pub fn joint_rates(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    sample: &TaskSample,
    position_only: bool,
    damping: f64,
) -> Option<([f64; MAX_DOF], [f64; MAX_DOF])> {
    let n = model.dof();
    model.jacobian_space(data, q).ok()?;
    // J into a stack matrix (Data's J is overwritten by J̇ below).
    let mut js = SMatrix::<f64, 6, MAX_DOF>::zeros();
    for k in 0..n {
        js.set_column(k, &data.jacobian().column(k));
    }
    let j = &js;
    let p = data.tool_pose().translation;
    if position_only {
        // Point Jacobian of the tool origin p: J_p = J_v − [p] J_ω (ṗ = v_s + ω_s × p).
        let mut jp = SMatrix::<f64, 3, MAX_DOF>::zeros();
        for k in 0..n {
            let w = Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
            let v = Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
            jp.set_column(k, &point_velocity(&w, &v, &p));
        }
        // J̇_p needs θ̇ (through ṗ and J̇), which needs J_p only: solve the rate first.
        let (qd, _) = pinv_solve(&jp, &sample.p_dot, n, damping)?;
        model.jacobian_dot_space(data, q, &qd[..n]).ok()?;
        let jd = data.jacobian_dot();
        let p_dot: Vector3<f64> = (0..n).map(|k| jp.column(k) * qd[k]).sum();
        // d/dt (v_k + ω_k × p) = v̇_k + ω̇_k × p + ω_k × ṗ.
        let mut jpd = SMatrix::<f64, 3, MAX_DOF>::zeros();
        for k in 0..n {
            let w = Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
            let wd = Vector3::new(jd[(0, k)], jd[(1, k)], jd[(2, k)]);
            let vd = Vector3::new(jd[(3, k)], jd[(4, k)], jd[(5, k)]);
            jpd.set_column(k, &(vd + wd.cross(&p) + w.cross(&p_dot)));
        }
        return min_norm_rates(&jp, &jpd, &sample.p_dot, &sample.p_ddot, n, damping);
    }
    let (qd, _) = pinv_solve(&js, &sample.twist, n, damping)?;
    model.jacobian_dot_space(data, q, &qd[..n]).ok()?;
    let jd = data.jacobian_dot();
    let mut jsd = SMatrix::<f64, 6, MAX_DOF>::zeros();
    for k in 0..n {
        jsd.set_column(k, &jd.column(k));
    }
    min_norm_rates(&js, &jsd, &sample.twist, &sample.accel, n, damping)
}
