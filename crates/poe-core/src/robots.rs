//! Built-in robots.
//!
//! [`sawyer`] is the dissertation's model of the Rethink Robotics Sawyer exactly as published,
//! with the three typos corrected that the reference reconciliation identifies. Where each number
//! comes from:
//! - screw axes S_1..S_7: Eq. 1.13–1.14 (they agree with the official URDF at 4 d.p.);
//! - tool home pose M_s7: Eq. 1.15 (= Eq. 3.16, 5.5, 5.8). **This frame is the link-7 CG frame**,
//!   not the URDF flange `right_hand` (which sits at x = 1.0155 m), and it omits the −10°
//!   (−0.17453 rad) twist of the URDF's `right_j6` origin: θ7 here = j6 on the robot − 0.17453 rad
//!   (see [`SAWYER_J7_OFFSET`]);
//! - link masses: Table 1.1 (mass 5 as printed, 1.12 kg);
//! - CG positions: Table 1.1, with CG 3 x = 0.3568 (the table's 0.03568 drops a digit) and
//!   CG 5 x = 0.7401 (the table's 0.7301 is a typo; Eq. 5.4 has 0.7401);
//! - CG frame rotations: Eq. 5.2–5.5, with M_s4's rotation corrected to [[0,−1,0],[0,0,1],[−1,0,0]]
//!   (the printed matrix has a misplaced 1 and is not a rotation);
//! - inertias about the CG in the CG frame axes: Table 1.2, converted from g·m² to kg·m²;
//! - joint limits: the official URDF (`sawyer_base.urdf.xacro`, gazebo:=false), with j7's
//!   position range shifted by −0.17453 rad to this model's θ7.

use crate::model::{Joint, JointLimits, Link, Model};
use crate::se3::{Pose, Twist};
use nalgebra::{Matrix3, Vector3};

/// θ7 of [`sawyer`] = (Sawyer `right_j6` position) − `SAWYER_J7_OFFSET` [rad]: the thesis drops
/// the −10° twist in the URDF's `right_j6` origin rpy (−0.17453 rad).
pub const SAWYER_J7_OFFSET: f64 = 0.17453;

/// Joint names of the Sawyer arm, as on the robot.
pub const SAWYER_JOINT_NAMES: [&str; 7] =
    ["right_j0", "right_j1", "right_j2", "right_j3", "right_j4", "right_j5", "right_j6"];
const SAWYER_LINK_NAMES: [&str; 7] =
    ["right_l0", "right_l1", "right_l2", "right_l3", "right_l4", "right_l5", "right_l6"];

/// The 7-DoF Rethink Sawyer of the dissertation (see the module docs for every number's source).
pub fn sawyer() -> Model {
    // Eq. 1.13–1.14: (ω; v).
    let screws: [[f64; 6]; 7] = [
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.081],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.1925],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.481],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.024],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.881],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.1603],
    ];
    // Official URDF limits (rad, rad/s, N·m); j7's range shifted to the thesis's θ7.
    let limits: [[f64; 4]; 7] = [
        [-3.0503, 3.0503, 1.74, 80.0],
        [-3.8095, 2.2736, 1.328, 80.0],
        [-3.0426, 3.0426, 1.957, 40.0],
        [-3.0439, 3.0439, 1.957, 40.0],
        [-2.9761, 2.9761, 3.485, 9.0],
        [-2.9761, 2.9761, 3.485, 9.0],
        [-4.7124 - SAWYER_J7_OFFSET, 4.7124 - SAWYER_J7_OFFSET, 4.545, 9.0],
    ];
    // Table 1.1 masses [kg] and CG positions [m] (CG 3 x and CG 5 x corrected).
    let masses = [5.32, 4.51, 1.75, 2.51, 1.12, 1.56, 0.33];
    let cg: [[f64; 3]; 7] = [
        [0.0244, 0.0110, 0.2236],
        [0.1078, 0.1425, 0.3201],
        [0.3568, 0.1775, 0.3172],
        [0.5091, 0.0663, 0.3218],
        [0.7401, 0.0309, 0.3189],
        [0.9047, 0.1314, 0.3109],
        [0.9860, 0.1517, 0.3170],
    ];
    // Eq. 5.2–5.5 CG frame rotations (M_s4 corrected), row-major.
    let r_a = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let r_b = [0.0, -1.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0];
    let r_c = [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0];
    let r_7 = [0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0];
    let rot = [r_a, r_b, r_c, r_b, r_c, r_b, r_7];
    // Table 1.2 [g·m²]: Ixx, Ixy, Ixz, Iyy, Iyz, Izz.
    let inertia_gm2: [[f64; 6]; 7] = [
        [53.31, 4.71, 11.73, 57.90, 8.02, 23.66],
        [22.40, -0.24, -0.29, 14.61, -6.09, 17.30],
        [25.51, 0.00, 0.01, 25.30, -3.32, 3.42],
        [10.16, -0.01, 0.27, 6.57, 3.03, 6.91],
        [13.56, 0.02, 0.14, 13.56, 1.06, 1.37],
        [4.73, 0.12, 0.05, 2.97, -1.16, 3.18],
        [0.31, 0.00, 0.00, 0.22, -0.01, 0.36],
    ];

    let mut joints = [Joint::revolute("", Twist::zeros()); 7];
    let mut links = [Link::massless("", Pose::IDENTITY); 7];
    for i in 0..7 {
        let [lo, hi, vel, eff] = limits[i];
        joints[i] = Joint::revolute(SAWYER_JOINT_NAMES[i], Twist::from_row_slice(&screws[i]))
            .with_limits(JointLimits { lower: lo, upper: hi, velocity: vel, effort: eff });
        let [ixx, ixy, ixz, iyy, iyz, izz] = inertia_gm2[i].map(|x| x * 1e-3);
        let inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let home = Pose::new(Matrix3::from_row_slice(&rot[i]), Vector3::from_row_slice(&cg[i]));
        links[i] = Link::new(SAWYER_LINK_NAMES[i], masses[i], home, inertia);
    }
    // Eq. 1.15.
    let tool = Pose::new(Matrix3::from_row_slice(&r_7), Vector3::new(0.9860, 0.1517, 0.3170));
    // The numbers above are fixed and valid: construction cannot fail (a unit test checks it).
    let mut model = match Model::new(&joints, &links, tool) {
        Ok(m) => m,
        Err(e) => panic!("built-in Sawyer model is invalid: {e}"),
    };
    model.set_tool_name("tool");
    model
}
