//! What the integration tests share: the fixtures (scenes and rays, from
//! `obscurance::internals::testing`), the backends each test runs on, the worker pool tests
//! trace in, and the helpers that run the binary and read what it writes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

pub use obscurance::internals::testing::*;

/// How many standard errors a Monte Carlo mean may lie from its exact value. A correct
/// estimator strays further in about 1 case in 16,000 (the two-sided normal tail at 4σ); the
/// seeds are fixed, so a pass is reproducible and a failure is a real bias.
pub const SE_TOLERANCE: f64 = 4.0;

/// The `obscurance` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_obscurance");

/// The path of `scenes/NAME`.
pub fn scene(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    p.to_str().expect("utf-8 path").to_owned()
}

/// Runs the binary with `args` and waits for it.
pub fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("runs")
}

/// [`run`], and checks that it succeeded.
pub fn ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// What a run wrote to stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `p` as a string, for an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// The width and height of an EXR written by `render` or `bake --lightmap`, and its channels
/// Y and A.
pub fn read_exr(path: &Path) -> (usize, usize, Vec<f32>, Vec<f32>) {
    use exr::prelude::*;
    let image = read_all_flat_layers_from_file(path).expect("valid EXR");
    let layer = &image.layer_data[0];
    let channel = |name: &str| -> Vec<f32> {
        let c = layer.channel_data.list.iter().find(|c| c.name == *name);
        let c = c.unwrap_or_else(|| panic!("channel {name}"));
        c.sample_data.values_as_f32().collect()
    };
    (layer.size.0, layer.size.1, channel("Y"), channel("A"))
}

/// The obscurance column of a CSV written by `points` or `bake --csv`.
pub fn last_column(path: &Path) -> Vec<f32> {
    let text = std::fs::read_to_string(path).expect("read");
    text.lines()
        .filter(|l| !l.starts_with(['x', 'v']))
        .map(|l| {
            l.rsplit(',')
                .next()
                .expect("field")
                .parse()
                .expect("number")
        })
        .collect()
}

/// The CLI flags of every compiled-in backend and mode: obvhs, then Embree fast and robust
/// where Embree is built.
pub fn backend_modes() -> Vec<Vec<&'static str>> {
    let mut m = vec![vec!["--backend", "obvhs"]];
    if cfg!(feature = "embree") {
        m.push(vec!["--backend", "embree"]);
        m.push(vec!["--backend", "embree", "--robust"]);
    }
    m
}

/// The library's worker pool (FTZ/DAZ set in every worker, as in every job), shared by the
/// tests.
pub fn pool() -> &'static rayon::ThreadPool {
    static POOL: OnceLock<rayon::ThreadPool> = OnceLock::new();
    POOL.get_or_init(|| obscurance::backend::worker_pool(None).expect("test worker pool"))
}

/// Runs `f` on a worker of [`pool`], in the floating-point mode production traces in.
pub fn in_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    pool().install(f)
}

/// Runs `$body` with `$b` bound to each compiled-in backend (brute force, then Embree and
/// obvhs where their features are on) over `$mesh`, a `TriangleMesh` or an `Arc` of one, on a
/// worker of [`pool`].
macro_rules! each_backend {
    ($mesh:expr, |$b:ident| $body:expr) => {{
        let mesh: std::sync::Arc<obscurance::scene::TriangleMesh> = ($mesh).into();
        let config = obscurance::backend::BackendConfig::default();
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::brute::BruteForceBackend::new(mesh.clone(), &config)
                .expect("brute");
            $body
        });
        #[cfg(feature = "embree")]
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::embree::EmbreeBackend::new(mesh.clone(), &config)
                .expect("embree");
            $body
        });
        #[cfg(feature = "obvhs")]
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::obvhs::ObvhsBackend::new(mesh.clone(), &config)
                .expect("obvhs");
            $body
        });
    }};
}
pub(crate) use each_backend;

/// Runs the Khronos glTF Validator (`scripts/gltf-validate`, the npm package scripts/setup
/// installs into .tools/) on `path` and fails on any error; warnings are printed, infos
/// ignored. Skips with a printed message where node or the package is absent.
pub fn validate_gltf(path: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let package = root.join(".tools/node_modules/gltf-validator/package.json");
    if !package.exists() {
        println!(
            "skipped glTF validation of {}: run scripts/setup to install gltf-validator",
            path.display()
        );
        return;
    }
    let o = match Command::new("node")
        .arg(root.join("scripts/gltf-validate"))
        .arg(path)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("skipped glTF validation of {}: node: {e}", path.display());
            return;
        }
    };
    let report = String::from_utf8_lossy(&o.stdout);
    for line in report.lines().filter(|l| l.contains(": warning ")) {
        println!("{line}");
    }
    println!("{}", report.lines().last().unwrap_or("no report"));
    assert!(
        o.status.success(),
        "{}: the glTF Validator reports errors:\n{report}{}",
        path.display(),
        stderr(&o)
    );
}

/// A GLB's JSON document and BIN chunk.
pub fn read_glb(path: &Path) -> (serde_json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).expect("read GLB");
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4")) as usize;
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!((word(4), word(8)), (2, bytes.len()));
    let json_len = word(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let doc = serde_json::from_slice(&bytes[20..20 + json_len]).expect("GLB JSON");
    let at = 20 + json_len;
    let bin = if at < bytes.len() {
        assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
        bytes[at + 8..at + 8 + word(at)].to_vec()
    } else {
        Vec::new()
    };
    (doc, bin)
}

/// The bytes of buffer view `view` of a GLB (buffer 0, the BIN chunk).
pub fn glb_view<'a>(doc: &serde_json::Value, bin: &'a [u8], view: usize) -> &'a [u8] {
    let v = &doc["bufferViews"][view];
    assert_eq!(v["buffer"], 0);
    let at = v["byteOffset"].as_u64().unwrap_or(0) as usize;
    &bin[at..at + v["byteLength"].as_u64().expect("byteLength") as usize]
}

/// The floats of a tightly packed float accessor of a GLB.
pub fn glb_floats(doc: &serde_json::Value, bin: &[u8], accessor: usize) -> Vec<f32> {
    let a = &doc["accessors"][accessor];
    assert_eq!(a["componentType"], 5126, "a float accessor");
    let width = match a["type"].as_str().expect("type") {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        t => panic!("accessor type {t}"),
    };
    let count = a["count"].as_u64().expect("count") as usize;
    let data = glb_view(doc, bin, a["bufferView"].as_u64().expect("view") as usize);
    let at = a["byteOffset"].as_u64().unwrap_or(0) as usize;
    data[at..at + 4 * width * count]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("4")))
        .collect()
}

/// The vertex properties of a binary little-endian PLY with float, uint and uchar properties,
/// as (name, values) pairs, floats from their bits (uint and uchar as their value).
pub fn ply_vertices(path: &Path) -> Vec<(String, Vec<f32>)> {
    let bytes = std::fs::read(path).expect("read PLY");
    let end = b"end_header\n";
    let at = bytes
        .windows(end.len())
        .position(|w| w == end)
        .expect("header")
        + end.len();
    let header = std::str::from_utf8(&bytes[..at]).expect("ascii");
    let mut nv = 0;
    // (name, bytes, whether an integer)
    let mut props: Vec<(String, usize, bool)> = Vec::new();
    let mut in_vertex = false;
    for line in header.lines() {
        let words: Vec<&str> = line.split(' ').collect();
        match words[..] {
            ["element", "vertex", n] => (nv, in_vertex) = (n.parse().expect("count"), true),
            ["element", ..] => in_vertex = false,
            ["property", "float", name] if in_vertex => props.push((name.into(), 4, false)),
            ["property", "uint", name] if in_vertex => props.push((name.into(), 4, true)),
            ["property", "uchar", name] if in_vertex => props.push((name.into(), 1, true)),
            _ => {}
        }
    }
    let stride: usize = props.iter().map(|p| p.1).sum();
    let mut out: Vec<(String, Vec<f32>)> = props
        .iter()
        .map(|(n, ..)| (n.clone(), Vec::new()))
        .collect();
    for record in bytes[at..at + nv * stride].chunks_exact(stride) {
        let mut off = 0;
        for (k, (_, size, int)) in props.iter().enumerate() {
            let bytes: [u8; 4] = match size {
                4 => record[off..off + 4].try_into().expect("4"),
                _ => [record[off], 0, 0, 0],
            };
            let v = match int {
                true => u32::from_le_bytes(bytes) as f32,
                false => f32::from_le_bytes(bytes),
            };
            out[k].1.push(v);
            off += size;
        }
    }
    out
}

/// The values of the property `name` among [`ply_vertices`]'s.
pub fn property<'a>(props: &'a [(String, Vec<f32>)], name: &str) -> &'a [f32] {
    &props.iter().find(|p| p.0 == name).expect(name).1
}
