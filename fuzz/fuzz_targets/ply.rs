//! The PLY reader: any bytes give a mesh whose triangles index its vertices, or an error. An
//! input whose first byte is below 4 gets a header line written in front of the rest
//! (nothing, or the format line of ASCII, binary little- or big-endian), so that the fuzzer
//! spends its time in the header's elements and the body; any other input is the whole file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::load_mesh;
use obscurance_fuzz::{check_mesh, mode, scratch_file};

fuzz_target!(|data: &[u8]| {
    let (m, rest) = mode(data);
    let framed;
    let bytes = if m < 4 {
        let head = match m {
            0 => "ply\n",
            1 => "ply\nformat ascii 1.0\n",
            2 => "ply\nformat binary_little_endian 1.0\n",
            _ => "ply\nformat binary_big_endian 1.0\n",
        };
        framed = [head.as_bytes(), rest].concat();
        &framed
    } else {
        data
    };
    let path = scratch_file("m.ply", bytes);
    if let Ok(loaded) = load_mesh(&path, &Default::default()) {
        check_mesh(&loaded.mesh);
    }
});
