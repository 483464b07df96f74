//! Parsing of numeric flags: comma-separated lists, fixed-size vectors and scalars.
//!
//! The parsers run inside clap (`value_parser = ...`), so a malformed value is a usage error
//! (exit code 2) whose message names the flag, e.g.
//! `error: invalid value '0.1,abc' for '--joints <q1,..,qn>': value 2 ('abc') is not a number`.
//! Lengths that depend on the robot are checked later with [`expect_len`].

use anyhow::{Result, bail};
use clap::ValueEnum;
use nalgebra::Matrix4;
use poe_core::Pose;
use poe_core::so3::{project_to_so3, so3_deviation};

/// A comma-separated list of finite numbers, e.g. `0.1, 0, -0.2`.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<f64>);

/// Which frame a kinematic quantity is computed or expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Frame {
    /// The space frame {s} at the base (fk: the Eq. 1.7 product; jacobian: J_s).
    Space,
    /// The body frame {b} at the tool (fk: the Eq. 1.8 product; jacobian: J_b).
    Body,
}

impl Frame {
    pub fn as_str(self) -> &'static str {
        match self {
            Frame::Space => "space",
            Frame::Body => "body",
        }
    }
}

/// Parses `s` as comma-separated finite numbers; whitespace around each number is ignored.
pub fn parse_list(s: &str) -> Result<Values, String> {
    if s.trim().is_empty() {
        return Err("expected a comma-separated list of numbers, got nothing".to_string());
    }
    s.split(',').enumerate().map(|(i, item)| parse_item(i + 1, item)).collect::<Result<Vec<_>, _>>().map(Values)
}

fn parse_item(position: usize, item: &str) -> Result<f64, String> {
    let t = item.trim();
    if t.is_empty() {
        return Err(format!("value {position} is empty (two commas in a row, or a trailing comma?)"));
    }
    let x: f64 = t.parse().map_err(|_| {
        if t.starts_with("--") {
            format!("value {position} ('{t}') is not a number (is the value missing before another flag?)")
        } else {
            format!("value {position} ('{t}') is not a number")
        }
    })?;
    if !x.is_finite() {
        return Err(format!("value {position} ('{t}') is not finite (NaN and infinity are not allowed)"));
    }
    Ok(x)
}

fn parse_fixed<const N: usize>(s: &str, names: &str) -> Result<[f64; N], String> {
    let Values(v) = parse_list(s)?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| format!("expected {N} values ({names}), got {}", v.len()))
}

/// Parses a 3-vector such as gravity `gx,gy,gz`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    parse_fixed(s, "x, y, z")
}

/// Parses a wrench `mx,my,mz,fx,fy,fz`: moment first, then force.
pub fn parse_wrench(s: &str) -> Result<[f64; 6], String> {
    parse_fixed(s, "mx, my, mz, fx, fy, fz: moment first")
}

/// Parses a finite number ≥ 0.
pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    let x = parse_item(1, s).map_err(|_| format!("'{}' is not a finite number", s.trim()))?;
    if x < 0.0 {
        return Err(format!("must be >= 0, got {x}"));
    }
    Ok(x)
}

/// Parses a finite number > 0 (a duration or time step in s).
pub fn parse_positive(s: &str) -> Result<f64, String> {
    let x = parse_item(1, s).map_err(|_| format!("'{}' is not a finite number", s.trim()))?;
    if x <= 0.0 {
        return Err(format!("must be > 0, got {x}"));
    }
    Ok(x)
}

/// Parses a fraction in [0, 1), e.g. the model uncertainty 0.02 (= ±2 %).
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    let x = parse_non_negative(s)?;
    if x >= 1.0 {
        return Err(format!("must be a fraction below 1 (0.02 means ±2 %), got {x}"));
    }
    Ok(x)
}

/// A target position with an optional orientation: `x,y,z` [m] or `x,y,z,roll,pitch,yaw`
/// [m, rad] (URDF convention, R = Rz(yaw)·Ry(pitch)·Rx(roll), fixed axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseSpec {
    pub position: [f64; 3],
    pub rpy: Option<[f64; 3]>,
}

/// Parses `x,y,z` or `x,y,z,roll,pitch,yaw`.
pub fn parse_pose(s: &str) -> Result<PoseSpec, String> {
    let Values(v) = parse_list(s)?;
    match v.len() {
        3 => Ok(PoseSpec { position: [v[0], v[1], v[2]], rpy: None }),
        6 => Ok(PoseSpec { position: [v[0], v[1], v[2]], rpy: Some([v[3], v[4], v[5]]) }),
        n => Err(format!("expected 3 values (x, y, z) or 6 (x, y, z, roll, pitch, yaw), got {n}")),
    }
}

/// How far a `--pose-matrix` may be from SE(3) (‖RᵀR − 1‖_max + |det R − 1| + the deviation of
/// the last row from (0, 0, 0, 1)): loose enough for rotations typed with 4 decimals, such as
/// the dissertation's Eq. 3.17; the rotation is then orthonormalised (nearest rotation).
pub const POSE_MATRIX_TOL: f64 = 1.0e-3;

/// A `--pose-matrix` rotation this close to SO(3) (rounding of a printed f64 matrix) is used as
/// given; anything further is replaced by the nearest rotation.
const EXACT_ROTATION: f64 = 1.0e-12;

/// Parses a 4×4 homogeneous matrix given as 16 numbers, row by row, and checks that it is in
/// SE(3) to [`POSE_MATRIX_TOL`].
pub fn parse_pose_matrix(s: &str) -> Result<Pose, String> {
    let m: [f64; 16] = parse_fixed(s, "r11, r12, .., r44: a 4×4 matrix row by row")?;
    let m = Matrix4::from_row_slice(&m);
    let pose = Pose::try_from_matrix(&m, POSE_MATRIX_TOL).map_err(|dev| {
        format!(
            "not a rigid transform: the rotation is not orthonormal with det +1, or the last row is not \
             (0, 0, 0, 1) (deviation {dev:.3e}, tolerance {POSE_MATRIX_TOL:e})"
        )
    })?;
    if so3_deviation(&pose.rotation) <= EXACT_ROTATION {
        return Ok(pose);
    }
    let r = project_to_so3(&pose.rotation).ok_or("not a rigid transform: the rotation block is singular")?;
    Ok(Pose::new(r, pose.translation))
}

/// Checks that `flag` got one value per joint of `robot` (n = `dof`).
pub fn expect_len(flag: &str, values: &[f64], dof: usize, robot: &str) -> Result<()> {
    if values.len() != dof {
        bail!("{flag}: expected {dof} values for the {robot}, got {}", values.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_plain_lists() {
        assert_eq!(parse_list("0.1,0,-0.2").unwrap().0, vec![0.1, 0.0, -0.2]);
        assert_eq!(parse_list("1").unwrap().0, vec![1.0]);
        assert_eq!(parse_list("1e-3,-2E2,+3").unwrap().0, vec![1e-3, -200.0, 3.0]);
    }

    #[test]
    fn accepts_spaces_around_values() {
        assert_eq!(parse_list(" 0.1, 0 ,\t-0.2 ").unwrap().0, vec![0.1, 0.0, -0.2]);
    }

    #[test]
    fn rejects_non_numbers_and_names_the_position() {
        let e = parse_list("0.1,abc,0").unwrap_err();
        assert!(e.contains("value 2") && e.contains("'abc'") && e.contains("not a number"), "{e}");
    }

    #[test]
    fn rejects_non_finite_values() {
        for s in ["nan", "0,NaN", "inf", "0,-inf", "1e400"] {
            let e = parse_list(s).unwrap_err();
            assert!(e.contains("not finite"), "{s}: {e}");
        }
    }

    #[test]
    fn rejects_empty_items_and_empty_lists() {
        assert!(parse_list("").unwrap_err().contains("got nothing"));
        assert!(parse_list("  ").unwrap_err().contains("got nothing"));
        assert!(parse_list("1,,2").unwrap_err().contains("value 2 is empty"));
        assert!(parse_list("1,2,").unwrap_err().contains("value 3 is empty"));
    }

    #[test]
    fn hints_at_a_missing_value() {
        assert!(parse_list("--json").unwrap_err().contains("missing"));
    }

    #[test]
    fn fixed_sizes() {
        assert_eq!(parse_vec3("0,0,-9.81").unwrap(), [0.0, 0.0, -9.81]);
        assert!(parse_vec3("0,-9.81").unwrap_err().contains("expected 3 values"));
        assert_eq!(parse_wrench("1,2,3,4,5,6").unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!(parse_wrench("1,2,3,4,5").unwrap_err().contains("expected 6 values"));
    }

    #[test]
    fn non_negative_scalars() {
        assert_eq!(parse_non_negative("0.5").unwrap(), 0.5);
        assert_eq!(parse_non_negative("0").unwrap(), 0.0);
        assert!(parse_non_negative("-1").unwrap_err().contains(">= 0"));
        assert!(parse_non_negative("nan").unwrap_err().contains("not a finite number"));
        assert!(parse_non_negative("x").unwrap_err().contains("not a finite number"));
    }

    #[test]
    fn positive_scalars_and_fractions() {
        assert_eq!(parse_positive("0.01").unwrap(), 0.01);
        assert!(parse_positive("0").unwrap_err().contains("> 0"));
        assert!(parse_positive("-1").unwrap_err().contains("> 0"));
        assert!(parse_positive("inf").unwrap_err().contains("not a finite number"));
        assert_eq!(parse_fraction("0.02").unwrap(), 0.02);
        assert!(parse_fraction("1").unwrap_err().contains("below 1"));
        assert!(parse_fraction("-0.1").unwrap_err().contains(">= 0"));
    }

    #[test]
    fn poses_have_3_or_6_values() {
        assert_eq!(parse_pose("0.6,0.1,1").unwrap(), PoseSpec { position: [0.6, 0.1, 1.0], rpy: None });
        assert_eq!(parse_pose("1,2,3,0.1,-0.2,3").unwrap().rpy, Some([0.1, -0.2, 3.0]));
        for bad in ["1,2", "1,2,3,4", "1,2,3,4,5,6,7"] {
            assert!(parse_pose(bad).unwrap_err().contains("expected 3 values"), "{bad}");
        }
    }

    #[test]
    fn pose_matrices_must_be_rigid_transforms() {
        let identity = "1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1";
        assert_eq!(parse_pose_matrix(identity).unwrap(), Pose::IDENTITY);
        // Eq. 3.17, typed with 4 decimals: accepted and orthonormalised.
        let thesis = "-0.8192,0,0.5736,0.6001, 0,-1,0,0.1517, 0.5736,0,0.8192,1.0584, 0,0,0,1";
        let t = parse_pose_matrix(thesis).unwrap();
        assert!((t.rotation.transpose() * t.rotation - nalgebra::Matrix3::identity()).abs().max() < 1e-12);
        assert!(parse_pose_matrix("2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1").unwrap_err().contains("not a rigid"));
        assert!(parse_pose_matrix("1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1").unwrap_err().contains("not a rigid"));
        assert!(parse_pose_matrix("-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1").unwrap_err().contains("not a rigid"));
        assert!(parse_pose_matrix("1,0,0").unwrap_err().contains("expected 16 values"));
    }

    #[test]
    fn length_check_names_flag_robot_and_counts() {
        let e = expect_len("--joints", &[0.0; 6], 7, "sawyer").unwrap_err().to_string();
        assert_eq!(e, "--joints: expected 7 values for the sawyer, got 6");
        assert!(expect_len("--joints", &[0.0; 7], 7, "sawyer").is_ok());
    }
}

/// Planning methods of the dissertation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Newton–Raphson IK at every sample (Eq. 3.18–3.19), warm-started from the previous one,
    /// with configuration jumps refused (chapter 3).
    Nr,
    /// Swarm-intelligence PoE IK with obstacle avoidance (chapter 5): real link geometry,
    /// refinement and swept checks (or --faithful for the published algorithm).
    #[value(name = "si-poe")]
    SiPoe,
    /// Constant-screw-axis trajectory (chapter 4): the end orientation whose screw motion
    /// T(s) = T₀exp(log(T₀⁻¹T₁)s) is closest to the Bézier path (Eq. 4.12) is fitted by --solver
    /// pso|q|dqn, then the screw motion is planned by NR IK.
    Csa,
    /// Deep Q-learning IK (chapter 6): a DQN agent moves the joints by ±δθ until each waypoint's
    /// fitness ‖log(T⁻¹T_d)‖ is within 0.005 (or --faithful for Table 6.1's setting).
    Dqn,
}

/// The CSA solvers of §4.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CsaSolverArg {
    /// Particle swarm from a 5×5×5 grid over ±90° with constriction (Eq. 4.13–4.15).
    Pso,
    /// Tabular Q-learning, 27 actions of ±0.1° (α = 1.1, γ = 0.8).
    Q,
    /// Deep Q-network 3→24→48→27 (Table 4.1).
    Dqn,
}

impl Method {
    /// The library's name of the method (poe_ik::planner::METHOD_NAMES).
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Nr => "nr",
            Method::SiPoe => "si-poe",
            Method::Csa => "csa",
            Method::Dqn => "dqn",
        }
    }
}

impl CsaSolverArg {
    /// The library's name of the solver (poe_ik::planner::csa_solver).
    pub fn as_str(self) -> &'static str {
        match self {
            CsaSolverArg::Pso => "pso",
            CsaSolverArg::Q => "q",
            CsaSolverArg::Dqn => "dqn",
        }
    }
}
