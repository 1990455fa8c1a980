//! `cargo xtask`: builds the report.
fn main() {}
