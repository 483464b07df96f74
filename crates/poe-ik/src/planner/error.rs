//! Why [`super::plan`] stopped: an inconsistent request, or the method's own error.

use super::request::RequestError;
use super::strict::LimitViolation;
use crate::ik::tracking::TrackingError;
use crate::path::joint::JointTrajectory;
use crate::plan::{FinishError, Plan};
use crate::planners::csa::{CsaError, CsaPlanError};
use crate::planners::dqn_ik::DqnIkError;
use crate::planners::si_poe::SiPoeError;

/// Why [`super::plan`] stopped. The messages do not say "planning failed": faces prefix them.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The request is inconsistent (bad input).
    #[error(transparent)]
    Request(#[from] RequestError),
    /// NR tracking, or the finishing stage every method ends with.
    #[error(transparent)]
    Finish(#[from] FinishError),
    /// SI-PoE.
    #[error(transparent)]
    SiPoe(#[from] SiPoeError),
    /// CSA: the fit, or NR tracking of the fitted screw.
    #[error(transparent)]
    Csa(#[from] CsaPlanError),
    /// DQN-IK.
    #[error(transparent)]
    DqnIk(#[from] DqnIkError),
    /// The time-optimal retiming (`timing` optimal, or a joint path's retiming).
    #[error("retiming: {0}")]
    Retime(#[from] super::RetimeError),
    /// The request asked for `strict_limits` and the finished plan leaves the joint limits: the
    /// first violation ([`super::first_violation`]) and the plan that was refused.
    #[error("the plan is not executable as is: {violation} (strict limits)")]
    LimitsExceeded { violation: LimitViolation, plan: Box<Plan> },
}

impl PlanError {
    /// Whether the input was wrong (a bad request, invalid start joints or options, a path the
    /// method cannot take) rather than the task infeasible.
    pub fn is_input(&self) -> bool {
        match self {
            PlanError::Request(_) => true,
            PlanError::Finish(e) => e.is_input(),
            PlanError::SiPoe(e) => matches!(e, SiPoeError::InvalidInput(_)),
            PlanError::Csa(CsaPlanError::Plan(e)) => e.is_input(),
            PlanError::Csa(CsaPlanError::Csa(CsaError::TimedOut(_))) => false,
            PlanError::Csa(_) => true,
            PlanError::DqnIk(e) => !matches!(e, DqnIkError::NotConverged { .. } | DqnIkError::TimedOut(_)),
            PlanError::Retime(e) => e.is_input(),
            PlanError::LimitsExceeded { .. } => false,
        }
    }

    /// The time budget that ran out ([`crate::budget`]), when that is why the plan stopped.
    pub fn timed_out(&self) -> Option<crate::budget::TimedOut> {
        match self {
            PlanError::Finish(FinishError::Tracking(TrackingError::TimedOut(t)))
            | PlanError::Csa(CsaPlanError::Plan(FinishError::Tracking(TrackingError::TimedOut(t))))
            | PlanError::Csa(CsaPlanError::Csa(CsaError::TimedOut(t)))
            | PlanError::SiPoe(SiPoeError::TimedOut(t))
            | PlanError::DqnIk(DqnIkError::TimedOut(t)) => Some(*t),
            _ => None,
        }
    }

    /// The failing sample (waypoint), its time [s], a short reason ("ik", "jump", "singular",
    /// "non_finite", "out_of_reach", "waypoint_in_obstacle", "no_collision_free_posture",
    /// "velocity_limit", "swept_collision", "swept_self_collision", "not_converged", "limits_exceeded") and the
    /// trajectory solved before it, when the failure is at a sample ("limits_exceeded": the whole refused plan).
    pub fn at_sample(&self) -> Option<(usize, f64, &'static str, &JointTrajectory)> {
        match self {
            PlanError::Request(_) => None,
            PlanError::Finish(e) | PlanError::Csa(CsaPlanError::Plan(e)) => finish_at(e),
            PlanError::Csa(_) => None,
            PlanError::SiPoe(e) => {
                let (reason, t) = match e {
                    SiPoeError::WaypointInObstacle { t, .. } => ("waypoint_in_obstacle", *t),
                    SiPoeError::OutOfReach { t, .. } => ("out_of_reach", *t),
                    SiPoeError::NoCollisionFreePosture { t, .. } => ("no_collision_free_posture", *t),
                    SiPoeError::VelocityLimit { t, .. } => ("velocity_limit", *t),
                    SiPoeError::SweptCollision { t, .. } => ("swept_collision", *t),
                    SiPoeError::SweptSelfCollision { t, .. } => ("swept_self_collision", *t),
                    SiPoeError::InvalidInput(_) | SiPoeError::TimedOut(_) => return None,
                };
                Some((e.waypoint()?, t, reason, &e.partial()?.trajectory))
            }
            PlanError::DqnIk(DqnIkError::NotConverged { waypoint, t, partial, .. }) => {
                Some((*waypoint, *t, "not_converged", &partial.trajectory))
            }
            PlanError::DqnIk(_) | PlanError::Retime(_) => None,
            PlanError::LimitsExceeded { violation, plan } => {
                Some((violation.sample, violation.t, "limits_exceeded", &plan.trajectory))
            }
        }
    }
}

/// The failing sample of a tracking or finishing error, as [`PlanError::at_sample`].
fn finish_at(e: &FinishError) -> Option<(usize, f64, &'static str, &JointTrajectory)> {
    match e {
        FinishError::Tracking(TrackingError::Ik { step, t, partial, .. }) => Some((*step, *t, "ik", partial)),
        FinishError::Tracking(TrackingError::Jump { step, t, partial, .. }) => Some((*step, *t, "jump", partial)),
        FinishError::Tracking(TrackingError::Singular { step, t, partial }) => Some((*step, *t, "singular", partial)),
        FinishError::NonFiniteRates { sample, t, partial, .. }
        | FinishError::NonFiniteTorque { sample, t, partial } => Some((*sample, *t, "non_finite", partial)),
        _ => None,
    }
}
