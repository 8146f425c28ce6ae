//! The STL reader: any bytes give a mesh whose triangles index its vertices, or an error. An
//! input whose first byte is 0 becomes a binary STL whose count matches its size (80 zero
//! bytes, the count, the rest cut to whole triangles), 1 an ASCII one (`solid` in front);
//! any other input is the whole file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::load_mesh;
use obscurance_fuzz::{check_mesh, mode, scratch_file};

fuzz_target!(|data: &[u8]| {
    let (m, rest) = mode(data);
    let bytes = match m {
        0 => {
            let n = rest.len() / 50;
            let mut b = vec![0u8; 80];
            b.extend_from_slice(&(n as u32).to_le_bytes());
            b.extend_from_slice(&rest[..50 * n]);
            b
        }
        1 => [b"solid ".as_slice(), rest].concat(),
        _ => data.to_vec(),
    };
    let path = scratch_file("m.stl", &bytes);
    if let Ok(loaded) = load_mesh(&path, &Default::default()) {
        check_mesh(&loaded.mesh);
        let info = loaded.info;
        assert!(info.objects >= 1 && !info.normals && info.uv_sets == 0);
    }
});
