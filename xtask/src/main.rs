//! `cargo xtask`: project automation (under construction).
fn main() {}
