//! What a task is made of, and what a planner hands on: Bézier curves ([`bezier`], Eq. 3.20),
//! time scaling ([`time_scaling`], Eq. 3.13–3.15), Cartesian trajectories ([`cartesian`],
//! Eq. 3.7–3.12), the [`task::Task`] every planner takes, the [`joint::JointTrajectory`] every
//! stage passes along, and joint profiles ([`profiles`]: QPFJ, moving average, finite
//! differences, Bézier-fitted rates), cubic splines and jerk smoothing ([`spline`]), the
//! consistent-rates stage ([`consistent`]), time-optimal retiming ([`toppra`]) and its jerk
//! stage ([`smooth_timing`]).

pub mod bezier;
pub mod cartesian;
pub mod consistent;
pub mod joint;
pub mod profiles;
pub mod smooth_timing;
pub mod spline;
pub mod task;
pub mod time_scaling;
pub mod toppra;
