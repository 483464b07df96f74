//! The joint trajectory every stage passes along: θ, θ̇, θ̈ at the sample times.

/// A joint trajectory: N samples of n joints, stored row-major. Serde writes the fields as they
/// are and checks on reading that `q`, `qd` and `qdd` hold `t.len()·dof` values each.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "JointTrajectorySpec")]
pub struct JointTrajectory {
    /// Joints per sample.
    pub dof: usize,
    /// Sample times [s].
    pub t: Vec<f64>,
    /// Positions, N × n row-major [rad, m].
    pub q: Vec<f64>,
    /// Velocities, N × n.
    pub qd: Vec<f64>,
    /// Accelerations, N × n.
    pub qdd: Vec<f64>,
}

/// What a [`JointTrajectory`] is read from, before its sizes are checked.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JointTrajectorySpec {
    dof: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl TryFrom<JointTrajectorySpec> for JointTrajectory {
    type Error = String;
    fn try_from(s: JointTrajectorySpec) -> Result<Self, String> {
        let n = s.t.len().checked_mul(s.dof).ok_or("joint trajectory: t.len()·dof overflows")?;
        for (what, v) in [("q", &s.q), ("qd", &s.qd), ("qdd", &s.qdd)] {
            if v.len() != n {
                return Err(format!(
                    "joint trajectory: {what} has {} values, expected {} samples × {} joints = {n}",
                    v.len(),
                    s.t.len(),
                    s.dof
                ));
            }
        }
        Ok(JointTrajectory { dof: s.dof, t: s.t, q: s.q, qd: s.qd, qdd: s.qdd })
    }
}

impl JointTrajectory {
    /// An empty trajectory for `dof` joints.
    pub fn new(dof: usize) -> Self {
        JointTrajectory { dof, t: Vec::new(), q: Vec::new(), qd: Vec::new(), qdd: Vec::new() }
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// θ at sample k.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.dof..(k + 1) * self.dof]
    }
    /// θ̇ at sample k.
    pub fn qd(&self, k: usize) -> &[f64] {
        &self.qd[k * self.dof..(k + 1) * self.dof]
    }
    /// θ̈ at sample k.
    pub fn qdd(&self, k: usize) -> &[f64] {
        &self.qdd[k * self.dof..(k + 1) * self.dof]
    }
    /// Appends a sample.
    /// max over joints and sample steps of |θ̈_{k+1} − θ̈_k| / Δt (steps of zero length skipped)
    /// [rad/s³ or m/s³]: the peak jerk of the stored accelerations.
    pub fn peak_jerk(&self) -> f64 {
        let n = self.dof;
        let mut peak = 0.0f64;
        for k in 1..self.len() {
            let dt = self.t[k] - self.t[k - 1];
            if dt > 0.0 {
                for i in 0..n {
                    peak = peak.max((self.qdd[k * n + i] - self.qdd[(k - 1) * n + i]).abs() / dt);
                }
            }
        }
        peak
    }

    pub fn push(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.t.push(t);
        self.q.extend_from_slice(q);
        self.qd.extend_from_slice(qd);
        self.qdd.extend_from_slice(qdd);
    }
}
