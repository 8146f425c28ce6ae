//! The `obscurance` command line.
fn main() {}
