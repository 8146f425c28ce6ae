//! The glTF loader: any bytes, as a `.gltf`/`.glb` alone or with a `.bin` beside it, give a
//! mesh whose triangles index its vertices and whose recorded primitive instances tile its
//! vertices, or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::load_mesh;
use obscurance_fuzz::{check_mesh, mode, scratch_file};

fuzz_target!(|data: &[u8]| {
    // Mode bit 0: the input's first two bytes give the length of the glTF; the rest is
    // `m.bin`, the external buffer a document may name.
    let (m, rest) = mode(data);
    let gltf = match (m & 1, rest) {
        (1, [a, b, tail @ ..]) => {
            let n = (u16::from_le_bytes([*a, *b]) as usize).min(tail.len());
            scratch_file("m.bin", &tail[n..]);
            &tail[..n]
        }
        _ => rest,
    };
    let path = scratch_file("m.gltf", gltf);
    if let Ok(loaded) = load_mesh(&path, &Default::default()) {
        let mesh = loaded.mesh;
        check_mesh(&mesh);
        let n = mesh.num_vertices();
        let source = loaded.gltf.expect("a glTF keeps its source");
        let mut next = 0;
        for instance in &source.instances {
            assert_eq!(instance.first_vertex, next);
            next += instance.vertex_count;
        }
        assert_eq!(next as usize, n);
    }
});
