//! Build script: an rpath for the Embree library directory, nothing else.
//!
//! With the `embree` feature, `embree-sys` exports the directory it linked `libembree4` from
//! as `DEP_EMBREE4_LIB_DIR`. A -sys crate cannot give its dependents an rpath, so this script
//! does, for a directory outside the system library paths (a local prefix such as `.embree/`,
//! whose library, copied from a wheel, the loader would not otherwise find). The link argument
//! applies to the binary, tests, benches and examples, which then run without
//! `LD_LIBRARY_PATH`.

use std::env;
use std::path::Path;

/// Directories the dynamic loader searches anyway.
const SYSTEM_LIB_DIRS: &[&str] = &[
    "/lib",
    "/lib64",
    "/usr/lib",
    "/usr/lib64",
    "/lib/x86_64-linux-gnu",
    "/usr/lib/x86_64-linux-gnu",
    "/lib/aarch64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let Some(dir) = env::var_os("DEP_EMBREE4_LIB_DIR") else {
        return;
    };
    let dir = Path::new(&dir);
    let unix = env::var("CARGO_CFG_TARGET_FAMILY").is_ok_and(|f| f.split(',').any(|f| f == "unix"));
    let system = SYSTEM_LIB_DIRS
        .iter()
        .any(|s| Path::new(s) == dir || dir.canonicalize().is_ok_and(|c| c == Path::new(s)));
    if unix && !system {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}
