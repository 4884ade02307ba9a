//! The `handey` command line (under construction).
fn main() {}
