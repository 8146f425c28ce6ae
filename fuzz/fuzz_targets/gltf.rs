//! The glTF loader: any bytes, as a `.gltf`/`.glb` alone or with files beside it, give a mesh
//! whose triangles index its vertices and whose recorded primitive instances tile its
//! vertices, or an error; whatever the document's URIs say, nothing outside the asset's folder
//! is read; and under a memory limit a document's instancing, accessors and images are refused
//! before they are allocated (libFuzzer's `-malloc_limit_mb` fails any allocation past it).
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::files::FilePolicy;
use obscurance::scene::{LoadOptions, load_mesh};
use obscurance_fuzz::{check_mesh, mode, scratch_dir, scratch_file};

/// The limit the loads run under: far below libFuzzer's 2048 MiB per allocation, so that an
/// estimate that misses an amplification shows as a failed allocation.
const MAX_MEMORY: u64 = 256 << 20;

fuzz_target!(|data: &[u8]| {
    // Mode bit 0: the input's first two bytes give the length of the glTF; the rest is
    // `m.bin`, the external buffer a document may name (also as `sub/../m.bin`,
    // `%6D.bin` or the link `link.bin`).
    // Mode bit 1: the images are read too (as for a GLB output).
    // Mode bit 2: the load is confined to the asset's folder (`--confine`).
    // Beside the asset's folder lie `../secret.bin` and the link `link-out.bin` to it, which a
    // document may name (the dictionary has them) and which must never be read.
    let (m, rest) = mode(data);
    let asset = scratch_dir().join("asset");
    if !asset.exists() {
        std::fs::create_dir_all(asset.join("sub")).expect("asset folder");
        scratch_file("secret.bin", &[0x5a; 4096]);
        let _ = std::os::unix::fs::symlink("m.bin", asset.join("link.bin"));
        let _ = std::os::unix::fs::symlink("../secret.bin", asset.join("link-out.bin"));
    }
    let gltf = match (m & 1, rest) {
        (1, [a, b, tail @ ..]) => {
            let n = (u16::from_le_bytes([*a, *b]) as usize).min(tail.len());
            std::fs::write(asset.join("m.bin"), &tail[n..]).expect("m.bin");
            &tail[..n]
        }
        _ => rest,
    };
    let path = asset.join("m.gltf");
    std::fs::write(&path, gltf).expect("m.gltf");
    let mut files = FilePolicy::default();
    if m & 4 != 0 {
        files = files.confine(&asset).expect("confine");
    }
    let options = LoadOptions {
        uv_set: 0,
        images: m & 2 != 0,
        max_memory: Some(MAX_MEMORY),
        files,
    };
    if let Ok(loaded) = load_mesh(&path, &options) {
        let root = asset.canonicalize().expect("asset folder");
        for reference in &loaded.references {
            let resolved = reference.canonicalize().expect("a reference read exists");
            assert!(
                resolved.starts_with(&root),
                "read outside the asset: {}",
                reference.display()
            );
        }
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
        // Positions (12 bytes) and indices (4 per corner) alone stay within the limit.
        let bytes = 12 * n as u64 + 12 * mesh.num_triangles() as u64;
        assert!(bytes <= MAX_MEMORY, "{bytes} bytes loaded under {MAX_MEMORY}");
    }
});
