//! Build script: an rpath for the Embree library directory.
fn main() {}
