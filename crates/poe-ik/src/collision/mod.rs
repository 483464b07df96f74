//! Obstacles ([`Scene`]), collision geometry of the arm and clearance queries against a scene
//! (the "real link geometry" of SI-PoE, issue 5, replacing the point membership of Eq. 5.9–5.10).
//!
//! - [`Scene`]: obstacles (sphere, box, capsule, cylinder, half-space) placed in {s} and the
//!   required clearance; exact signed point distances ([`Obstacle::signed_distance`]).
//! - [`RobotGeometry`]: collision parts (sphere, capsule, cylinder, box, convex hull) rigidly attached to
//!   links, placed at θ = 0: the built-in Sawyer's URDF primitives ([`RobotGeometry::sawyer`]),
//!   a URDF's `<collision>` elements (`poe_io::urdf::robot_geometry`) or a capsule per link
//!   ([`RobotGeometry::capsules_along_chain`]).
//! - [`CollisionChecker`]: the signed distance between every part and every obstacle by
//!   parry3d-f64, the minimum ([`CollisionChecker::clearance`]), the pairs below a cutoff (for
//!   gradients), the minimum along a joint-space segment with a travel bound that prevents
//!   tunnelling ([`CollisionChecker::swept_clearance`]), and the part poses.
//!
//! Distances are signed: negative is penetration. Self-collision (pairs of the arm's own parts
//! on different bodies, minus the allowed ones of an [`AllowedCollisions`]) is checked once a
//! checker is built [`CollisionChecker::with_self_collision`] (`self_collision.rs`).
//!
//! ```
//! use poe_core::{Data, robots};
//! use poe_ik::collision::{CollisionChecker, RobotGeometry, Scene};
//! let model = robots::sawyer();
//! let checker = CollisionChecker::new(&model, &RobotGeometry::sawyer(), &Scene::thesis_spheres());
//! let mut data = Data::new(&model);
//! // At home the arm runs through the first thesis sphere.
//! let c = checker.clearance(&mut data, &[0.0; 7]).unwrap();
//! assert!(c.distance < 0.0 && c.obstacle == 0);
//! ```

mod checker;
mod geometry;
mod hull_support;
mod narrow;
mod scene;
mod self_collision;

pub use checker::{Clearance, CollisionChecker, MAX_SWEEP_STEPS};
pub use geometry::{HullPoints, MESH_CAPSULE_RADIUS, Part, PartShape, RobotGeometry, chain_anchors, segment_part};
pub use hull_support::{HullSupport, START_DIRECTIONS};
pub use scene::{Obstacle, Scene, Shape};
pub use self_collision::{
    AllowedCollisions, AllowedSource, CONTACT_TOLERANCE, DEFAULT_SELF_MARGIN, SelfClearance, reference_posture,
};
