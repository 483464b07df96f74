//! # poe-examples: the examples ladder
//!
//! Nothing to import: this package exists for its cargo examples, short programs a newcomer reads
//! and runs in order (each checks its own results and exits non-zero if a check fails):
//!
//! ```text
//! cargo run -p poe-examples --example 01_fk_jacobian   # FK of the tool and a link, J_s, J_b
//! cargo run -p poe-examples --example 02_dynamics      # RNEA, mass matrix, forward dynamics
//! cargo run -p poe-examples --example 03_ik            # numerical IK, and an unreachable target
//! cargo run -p poe-examples --example 06_urdf          # a URDF robot against the built-in Sawyer
//! ```
//!
//! The same steps in Python are `crates/poe-py/examples/NN_name.py`.
