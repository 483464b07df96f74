//! Writes the built-in Sawyer as URDF: `cargo run -p poe-core --example write_sawyer_urdf > assets/sawyer.urdf`.
fn main() {
    print!("{}", poe_io::urdf::to_urdf(&poe_core::robots::sawyer(), "sawyer"));
}
