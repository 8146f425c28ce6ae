//! The OBJ loader: any bytes give a mesh whose triangles index its vertices, or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::load_mesh;
use obscurance_fuzz::{check_mesh, scratch_file};

fuzz_target!(|data: &[u8]| {
    let path = scratch_file("m.obj", data);
    if let Ok(mesh) = load_mesh(&path, &Default::default()).map(|l| l.mesh) {
        check_mesh(&mesh);
    }
});
