//! The OBJ loader: any bytes give a mesh whose triangles index its vertices, or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::load_mesh;
use obscurance_fuzz::scratch_file;

fuzz_target!(|data: &[u8]| {
    let path = scratch_file("m.obj", data);
    if let Ok(mesh) = load_mesh(&path, &Default::default()).map(|l| l.mesh) {
        let n = mesh.num_vertices();
        assert!(mesh.num_triangles() > 0);
        assert!(mesh.indices().iter().flatten().all(|&i| (i as usize) < n));
        assert!((0..n as u32).all(|i| mesh.vertex(i).is_finite()));
        if let Some(uvs) = mesh.uvs() {
            assert_eq!(uvs.len(), n);
        }
        let _ = mesh.bounds().diagonal();
    }
});
