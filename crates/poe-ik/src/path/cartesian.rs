//! End-effector trajectories in SE(3) with their exact spatial twists and accelerations.
//!
//! A trajectory is a path in SE(3) (position law and orientation law) run by a time scaling
//! s(t) (Eq. 3.13–3.15). Sampling it gives, at each time, the desired pose T_sd(t), its spatial
//! twist V_s = (ω_s, v_s) with [V_s] = Ṫ T⁻¹ and its derivative V̇_s, so that joint rates follow
//! exactly from θ̇ = J_s†V_s and θ̈ = J_s†(V̇_s − J̇_sθ̇) instead of numerical differentiation.
//!
//! Paths (§3.2.1, §4.1.1):
//! - [`PathLaw::Line`]: the decoupled Cartesian straight line p(s) = p₀ + s(p₁ − p₀) (Eq. 3.10);
//! - [`PathLaw::Bezier`]: p(s) = B(s), the Bézier parameter running with the time scaling;
//! - [`PathLaw::Screw`]: the constant-screw-axis motion T(s) = T₀ exp(log(T₀⁻¹T₁)s) (Eq. 3.9, 4.2),
//!   which moves position and orientation together (and is not straight in Cartesian space).
//!
//! Orientation laws for the first two: [`OrientationLaw::Fixed`] (keep R₀), [`OrientationLaw::Slerp`]
//! R(s) = R₀ exp(log(R₀ᵀR₁)s) (Eq. 3.10), and [`OrientationLaw::Free`] (position-only task; the
//! sampled R is R₀ and its rates are zero, and the IK ignores orientation).

use crate::path::bezier::Bezier;
use crate::path::time_scaling::ScalingSample;
use crate::path::time_scaling::TimeScaling;
use nalgebra::{Matrix3, Vector3};
use poe_core::se3::{Pose, Twist, exp6, log6, point_velocity, stack};
use poe_core::so3::{exp3, log3};

/// How the tool position moves along the path parameter s ∈ [0, 1]. Serde:
/// `{"kind": "line", "from": [x, y, z], "to": [x, y, z]}`,
/// `{"kind": "bezier", "control_points": [[x, y, z], …]}`,
/// `{"kind": "screw", "from": pose, "to": pose}` (poses as in `poe_core`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PathLaw {
    /// Straight line from `from` to `to` [m] (Eq. 3.10).
    Line { from: Vector3<f64>, to: Vector3<f64> },
    /// A Bézier curve in ℝ³ [m]; its first control point is the start position.
    Bezier(Bezier),
    /// Constant screw axis from `from` to `to` (Eq. 3.9 / 4.2); the orientation law is ignored.
    Screw { from: Pose, to: Pose },
}

/// How the tool orientation moves along s. Serde (rotations as three rows):
/// `{"kind": "fixed", "rotation": R}`, `{"kind": "slerp", "from": R, "to": R}`,
/// `{"kind": "free", "rotation": R}`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "OrientationSpec", into = "OrientationSpec")]
pub enum OrientationLaw {
    /// Keep the start orientation.
    Fixed(Matrix3<f64>),
    /// R(s) = R₀ exp(log(R₀ᵀR₁) s) (Eq. 3.10).
    Slerp { from: Matrix3<f64>, to: Matrix3<f64> },
    /// Position only: the orientation is left to the IK (the samples carry R₀).
    Free(Matrix3<f64>),
}

/// [`OrientationLaw`] as written: internally tagged (which tuple variants cannot be), rotations
/// row by row.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum OrientationSpec {
    Fixed {
        #[serde(with = "poe_core::serde_rows")]
        rotation: Matrix3<f64>,
    },
    Slerp {
        #[serde(with = "poe_core::serde_rows")]
        from: Matrix3<f64>,
        #[serde(with = "poe_core::serde_rows")]
        to: Matrix3<f64>,
    },
    Free {
        #[serde(with = "poe_core::serde_rows")]
        rotation: Matrix3<f64>,
    },
}

impl From<OrientationSpec> for OrientationLaw {
    fn from(s: OrientationSpec) -> Self {
        match s {
            OrientationSpec::Fixed { rotation } => OrientationLaw::Fixed(rotation),
            OrientationSpec::Slerp { from, to } => OrientationLaw::Slerp { from, to },
            OrientationSpec::Free { rotation } => OrientationLaw::Free(rotation),
        }
    }
}

impl From<OrientationLaw> for OrientationSpec {
    fn from(o: OrientationLaw) -> Self {
        match o {
            OrientationLaw::Fixed(rotation) => OrientationSpec::Fixed { rotation },
            OrientationLaw::Slerp { from, to } => OrientationSpec::Slerp { from, to },
            OrientationLaw::Free(rotation) => OrientationSpec::Free { rotation },
        }
    }
}

impl OrientationLaw {
    /// Whether the IK should track orientation.
    pub fn tracks_orientation(&self) -> bool {
        !matches!(self, OrientationLaw::Free(_))
    }
}

/// A desired tool state at one time.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSample {
    /// Time [s].
    pub t: f64,
    /// The time scaling at t.
    pub scaling: ScalingSample,
    /// Desired pose T_sd(t) in {s}.
    pub pose: Pose,
    /// Spatial twist V_s = (ω_s, v_s), [V_s] = Ṫ T⁻¹ [rad/s, m/s].
    pub twist: Twist,
    /// dV_s/dt [rad/s², m/s²].
    pub accel: Twist,
    /// Linear velocity ṗ of the tool origin [m/s].
    pub p_dot: Vector3<f64>,
    /// Linear acceleration p̈ of the tool origin [m/s²].
    pub p_ddot: Vector3<f64>,
}

/// An SE(3) trajectory: a path law, an orientation law, a duration and a time scaling.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartesianTrajectory {
    pub path: PathLaw,
    pub orientation: OrientationLaw,
    /// t_f [s].
    pub duration: f64,
    pub scaling: TimeScaling,
}

/// Spatial twist of a pose moving with origin velocity `p_dot` and angular velocity `w`, and its
/// derivative: v_s = ṗ − ω × p, v̇_s = p̈ − ω̇ × p − ω × ṗ.
fn spatial(
    p: &Vector3<f64>,
    p_dot: &Vector3<f64>,
    p_ddot: &Vector3<f64>,
    w: &Vector3<f64>,
    w_dot: &Vector3<f64>,
) -> (Twist, Twist) {
    let v = p_dot - w.cross(p);
    let a = p_ddot - w_dot.cross(p) - w.cross(p_dot);
    (stack(w, &v), stack(w_dot, &a))
}

impl CartesianTrajectory {
    /// A straight Cartesian line from `start` to `end` with the orientation slerped between them
    /// (the thesis's closed-loop case, Eq. 3.10, 3.16–3.17).
    pub fn line(start: &Pose, end: &Pose, duration: f64, scaling: TimeScaling) -> Self {
        CartesianTrajectory {
            path: PathLaw::Line { from: start.translation, to: end.translation },
            orientation: OrientationLaw::Slerp { from: start.rotation, to: end.rotation },
            duration,
            scaling,
        }
    }

    /// The pose at s = 0.
    pub fn start_pose(&self) -> Pose {
        self.pose_at(0.0).0
    }

    /// The pose at s = 1.
    pub fn end_pose(&self) -> Pose {
        self.pose_at(1.0).0
    }

    /// Pose at path parameter s with dp/ds, d²p/ds², and the angular rates per unit s (ω/ṡ) and
    /// its s-derivative, for Line/Bezier laws.
    fn pose_at(&self, s: f64) -> (Pose, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (p, dp, ddp) = match &self.path {
            PathLaw::Line { from, to } => (from + (to - from) * s, to - from, Vector3::zeros()),
            PathLaw::Bezier(b) => {
                let v = |k: usize| {
                    let x = b.eval_derivative(s, k);
                    Vector3::new(x[0], x[1], x[2])
                };
                (v(0), v(1), v(2))
            }
            PathLaw::Screw { from, to } => {
                let k = log6(&from.inv_mul(to));
                return (from.mul(&exp6(&k, s)), Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
            }
        };
        let (r, w_per_s) = match &self.orientation {
            OrientationLaw::Fixed(r) | OrientationLaw::Free(r) => (*r, Vector3::zeros()),
            OrientationLaw::Slerp { from, to } => {
                let k = log3(&(from.transpose() * to));
                // Ṙ Rᵀ = R₀[k]R₀ᵀ ṡ: a constant spatial axis R₀k.
                (from * exp3(&(k * s)), from * k)
            }
        };
        (Pose::new(r, p), dp, ddp, w_per_s)
    }

    /// The desired state at time t (clamped to [0, t_f]).
    pub fn sample(&self, t: f64) -> TaskSample {
        let sc = self.scaling.eval(t, self.duration);
        if let PathLaw::Screw { from, to } = &self.path {
            // T(s) = T₀ exp([K]s): body twist K ṡ, spatial twist Ad_T K ṡ, V̇_s = Ad_T K s̈ (the
            // spatial twist of a constant-screw motion keeps its axis: ad_{V_s} V_s = 0).
            let k = log6(&from.inv_mul(to));
            let pose = from.mul(&exp6(&k, sc.s));
            let ks = pose.act_twist(&k);
            let twist = ks * sc.sd;
            let accel = ks * sc.sdd;
            let w = Vector3::new(twist[0], twist[1], twist[2]);
            let p_dot = point_velocity(&w, &Vector3::new(twist[3], twist[4], twist[5]), &pose.translation);
            let wd = Vector3::new(accel[0], accel[1], accel[2]);
            let p_ddot = Vector3::new(accel[3], accel[4], accel[5]) + wd.cross(&pose.translation) + w.cross(&p_dot);
            return TaskSample { t, scaling: sc, pose, twist, accel, p_dot, p_ddot };
        }
        let (pose, dp, ddp, w_per_s) = self.pose_at(sc.s);
        let p_dot = dp * sc.sd;
        let p_ddot = ddp * (sc.sd * sc.sd) + dp * sc.sdd;
        let w = w_per_s * sc.sd;
        let w_dot = w_per_s * sc.sdd;
        let (twist, accel) = spatial(&pose.translation, &p_dot, &p_ddot, &w, &w_dot);
        TaskSample { t, scaling: sc, pose, twist, accel, p_dot, p_ddot }
    }

    /// Samples at the given times.
    pub fn sample_times(&self, times: &[f64]) -> Vec<TaskSample> {
        times.iter().map(|&t| self.sample(t)).collect()
    }
}
