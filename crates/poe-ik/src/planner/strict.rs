//! Whether a plan can be executed as is (#17 item 4): [`first_violation`] finds the first sample at
//! which a stored θ, θ̇ or τ leaves the model's joint limits, the check behind the requests'
//! `strict_limits` option ([`super::PlanError::LimitsExceeded`], [`super::SimError::LimitsExceeded`])
//! and the `"first_limit_violation"` of the metrics. It agrees with [`crate::plan::PlanMetrics`]'s
//! `within_limits`: a finite plan has no violation exactly when it is within limits.

use crate::plan::Plan;
use poe_core::{JointKind, Model};
use serde::Serialize;

/// Which limit a violation exceeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// θ outside [lower, upper] [rad or m].
    Position,
    /// |θ̇| above the velocity limit [rad/s or m/s].
    Velocity,
    /// |τ| above the effort limit [N·m or N].
    Effort,
}

impl Quantity {
    /// "position", "velocity" or "effort".
    pub fn as_str(self) -> &'static str {
        match self {
            Quantity::Position => "position",
            Quantity::Velocity => "velocity",
            Quantity::Effort => "effort",
        }
    }

    /// The SI unit of the quantity of a revolute (`true`) or prismatic joint.
    pub fn unit(self, revolute: bool) -> &'static str {
        match (self, revolute) {
            (Quantity::Position, true) => "rad",
            (Quantity::Position, false) => "m",
            (Quantity::Velocity, true) => "rad/s",
            (Quantity::Velocity, false) => "m/s",
            (Quantity::Effort, true) => "N·m",
            (Quantity::Effort, false) => "N",
        }
    }
}

/// The first sample of a plan at which a joint leaves its limits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitViolation {
    /// The sample (0-based).
    pub sample: usize,
    /// Its time [s].
    pub t: f64,
    /// The joint, 1-based.
    pub joint: usize,
    /// Its name.
    pub joint_name: String,
    /// "position", "velocity" or "effort".
    pub quantity: Quantity,
    /// θ_i (position, signed), |θ̇_i| (velocity) or |τ_i| (effort) at that sample.
    pub value: f64,
    /// The limit exceeded: the lower or upper position limit passed, or the velocity or effort limit.
    pub limit: f64,
    /// The unit of `value` and `limit`: "rad", "rad/s", "N·m" (revolute) or "m", "m/s", "N" (prismatic).
    pub unit: &'static str,
}

impl std::fmt::Display for LimitViolation {
    /// "joint 4 (right_j3) velocity 2.31 rad/s exceeds its limit 2 rad/s at t = 5.91 s (sample 591)".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let u = self.unit;
        let what = match self.quantity {
            Quantity::Position if self.value < self.limit => "is below its lower limit",
            Quantity::Position => "is above its upper limit",
            _ => "exceeds its limit",
        };
        write!(
            f,
            "joint {} ({}) {} {} {u} {what} {} {u} at t = {} s (sample {})",
            self.joint,
            self.joint_name,
            self.quantity.as_str(),
            sig(self.value),
            sig(self.limit),
            sig(self.t),
            self.sample
        )
    }
}

/// `x` with 4 significant digits, without trailing zeros.
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// The first violation of the model's joint limits in `plan`: samples in time order; within a
/// sample, joints in chain order; within a joint, position (θ < lower or θ > upper), then velocity
/// (|θ̇| > limit), then effort (|τ| > limit, τ the plan's stored torque). Infinite limits are never
/// exceeded. `None`: the plan is executable as is.
pub fn first_violation(model: &Model, plan: &Plan) -> Option<LimitViolation> {
    let traj = &plan.trajectory;
    let n = traj.dof;
    for k in 0..traj.len() {
        let (q, qd) = (traj.q(k), traj.qd(k));
        let tau = plan.tau.get(k * n..(k + 1) * n);
        for (i, joint) in model.joints().iter().enumerate().take(n) {
            let l = &joint.limits;
            let found = if q[i] < l.lower {
                Some((Quantity::Position, q[i], l.lower))
            } else if q[i] > l.upper {
                Some((Quantity::Position, q[i], l.upper))
            } else if qd[i].abs() > l.velocity {
                Some((Quantity::Velocity, qd[i].abs(), l.velocity))
            } else {
                tau.map(|tau| tau[i].abs()).filter(|&e| e > l.effort).map(|e| (Quantity::Effort, e, l.effort))
            };
            if let Some((quantity, value, limit)) = found {
                let joint_name = plan.joint_names.get(i).cloned().unwrap_or_else(|| joint.name.to_string());
                let unit = quantity.unit(joint.kind == JointKind::Revolute);
                return Some(LimitViolation {
                    sample: k,
                    t: traj.t[k],
                    joint: i + 1,
                    joint_name,
                    quantity,
                    value,
                    limit,
                    unit,
                });
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::sig;

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(sig(2.3149), "2.315");
        assert_eq!(sig(2.0), "2");
        assert_eq!(sig(5.91), "5.91");
        assert_eq!(sig(1234.6), "1235");
        assert_eq!(sig(-0.0012346), "-0.001235");
    }
}
