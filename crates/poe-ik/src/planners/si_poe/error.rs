//! Why a plan stopped, with the plan solved before it.

use super::planner::Joints;
use super::report::{SiPoePlan, WaypointReport};

/// Why [`plan`] stopped. Every per-waypoint variant carries the plan solved before it.
#[derive(Clone, Debug, thiserror::Error)]
pub enum SiPoeError {
    /// The desired tool point of waypoint `waypoint` is within the margin of (or inside) an
    /// obstacle: no posture can meet it. Detected before solving (`partial` is empty).
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): the desired tool point is {} obstacle {} ('{name}'): signed distance {distance:.4} m, margin {margin} m",
        if *distance < 0.0 { "inside" } else { "within the margin of" }, obstacle + 1
    )]
    WaypointInObstacle {
        waypoint: usize,
        t: f64,
        obstacle: usize,
        name: String,
        distance: f64,
        margin: f64,
        partial: Box<SiPoePlan>,
    },
    /// No posture reaches the tool target of `waypoint` (IK without obstacles fails too).
    #[error(
        "waypoint {waypoint} (t = {t:.3} s) is out of reach: the closest posture found misses the tool target by {position_error:.4} m"
    )]
    OutOfReach { waypoint: usize, t: f64, position_error: f64, partial: Box<SiPoePlan> },
    /// The target is reachable, but no posture found keeps the clearance.
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): no collision-free posture found (best: clearance {clearance:.4} m against margin {margin} m, tool error {position_error:.2e} m)"
    )]
    NoCollisionFreePosture {
        waypoint: usize,
        t: f64,
        clearance: f64,
        margin: f64,
        position_error: f64,
        partial: Box<SiPoePlan>,
    },
    /// Reaching `waypoint` collision-free needs joint `joint` (0-based) faster than its limit.
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): joint {} would need {speed:.3} (limit {limit}) per second; slow the trajectory down",
        joint + 1
    )]
    VelocityLimit { waypoint: usize, t: f64, joint: usize, speed: f64, limit: f64, partial: Box<SiPoePlan> },
    /// The joint-space segment into `waypoint` passes closer than the margin to an obstacle.
    #[error(
        "segment {} → {waypoint} (t = {t:.3} s): link {link} comes within {clearance:.4} m of obstacle {} at {:.0}% of the segment (margin {margin} m)",
        waypoint - 1, obstacle + 1, fraction * 100.0
    )]
    SweptCollision {
        waypoint: usize,
        t: f64,
        fraction: f64,
        clearance: f64,
        margin: f64,
        link: usize,
        obstacle: usize,
        partial: Box<SiPoePlan>,
    },
    /// The joint-space segment into `waypoint` brings two of the arm's own parts closer than
    /// the self margin.
    #[error(
        "segment {} → {waypoint} (t = {t:.3} s): parts '{}' and '{}' of the arm come within {clearance:.4} m of each other at {:.0}% of the segment (self margin {self_margin} m)",
        waypoint - 1, parts[0], parts[1], fraction * 100.0
    )]
    SweptSelfCollision {
        waypoint: usize,
        t: f64,
        fraction: f64,
        clearance: f64,
        self_margin: f64,
        parts: [String; 2],
        partial: Box<SiPoePlan>,
    },
    /// Bad start joints, times or options.
    #[error("invalid SI-PoE input: {0}")]
    InvalidInput(String),
    /// The time budget ([`crate::budget`]) ran out.
    #[error(transparent)]
    TimedOut(#[from] crate::budget::TimedOut),
}

impl SiPoeError {
    /// The plan solved before the failure (`None` for invalid input).
    pub fn partial(&self) -> Option<&SiPoePlan> {
        match self {
            SiPoeError::WaypointInObstacle { partial, .. }
            | SiPoeError::OutOfReach { partial, .. }
            | SiPoeError::NoCollisionFreePosture { partial, .. }
            | SiPoeError::VelocityLimit { partial, .. }
            | SiPoeError::SweptCollision { partial, .. }
            | SiPoeError::SweptSelfCollision { partial, .. } => Some(partial),
            SiPoeError::InvalidInput(_) | SiPoeError::TimedOut(_) => None,
        }
    }

    /// The failing waypoint (`None` for invalid input).
    pub fn waypoint(&self) -> Option<usize> {
        match self {
            SiPoeError::WaypointInObstacle { waypoint, .. }
            | SiPoeError::OutOfReach { waypoint, .. }
            | SiPoeError::NoCollisionFreePosture { waypoint, .. }
            | SiPoeError::VelocityLimit { waypoint, .. }
            | SiPoeError::SweptCollision { waypoint, .. }
            | SiPoeError::SweptSelfCollision { waypoint, .. } => Some(*waypoint),
            SiPoeError::InvalidInput(_) | SiPoeError::TimedOut(_) => None,
        }
    }
}

impl SiPoeError {
    pub(super) fn partial_mut(&mut self) -> Option<&mut SiPoePlan> {
        match self {
            SiPoeError::WaypointInObstacle { partial, .. }
            | SiPoeError::OutOfReach { partial, .. }
            | SiPoeError::NoCollisionFreePosture { partial, .. }
            | SiPoeError::VelocityLimit { partial, .. }
            | SiPoeError::SweptCollision { partial, .. }
            | SiPoeError::SweptSelfCollision { partial, .. } => Some(partial),
            SiPoeError::InvalidInput(_) | SiPoeError::TimedOut(_) => None,
        }
    }
}

/// Why a waypoint failed (the error without its waypoint, time and partial plan).
pub(super) enum Failure {
    Velocity { joint: usize, speed: f64, limit: f64 },
    OutOfReach { position_error: f64 },
    NoPosture { clearance: f64, position_error: f64 },
    Swept { fraction: f64, clearance: f64, link: usize, obstacle: usize },
    SelfSwept { fraction: f64, clearance: f64, parts: [String; 2] },
}

impl Failure {
    pub(super) fn into_error(
        self,
        waypoint: usize,
        t: f64,
        (margin, self_margin): (f64, f64),
        partial: Box<SiPoePlan>,
    ) -> SiPoeError {
        match self {
            Failure::Velocity { joint, speed, limit } => {
                SiPoeError::VelocityLimit { waypoint, t, joint, speed, limit, partial }
            }
            Failure::OutOfReach { position_error } => SiPoeError::OutOfReach { waypoint, t, position_error, partial },
            Failure::NoPosture { clearance, position_error } => {
                SiPoeError::NoCollisionFreePosture { waypoint, t, clearance, margin, position_error, partial }
            }
            Failure::Swept { fraction, clearance, link, obstacle } => {
                SiPoeError::SweptCollision { waypoint, t, fraction, clearance, margin, link, obstacle, partial }
            }
            Failure::SelfSwept { fraction, clearance, parts } => {
                SiPoeError::SweptSelfCollision { waypoint, t, fraction, clearance, self_margin, parts, partial }
            }
        }
    }
}

/// The outcome of [`Planner::diagnose`].
pub(super) enum Diagnosis {
    Recovered(Box<(Joints, WaypointReport)>),
    Velocity { joint: usize, speed: f64 },
    OutOfReach { position_error: f64 },
    NoPosture,
}
