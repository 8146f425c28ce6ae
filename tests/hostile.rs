//! Hostile assets: generated files for every way an asset, or a folder around it, can try to
//! make the engine read what it should not, allocate past its limit, hang, or replace a file
//! the user did not name. Each case gets its refusal (exit 1, one line naming the file, the
//! URI or the flag, nothing written) or its safe result.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::limits::peak_rss_any;
use obscurance::internals::gltf_build::{BufferAt, square};

use crate::util::{BIN, ok, read_glb, run, s, scene, stderr};

/// Bytes no output may ever contain: they stand for a secret outside the asset.
const SECRET: &[u8] = b"SECRET-7f3a9c-not-for-any-output";

/// `args` exits 1 with one line containing every one of `needles`.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    err
}

/// Whether `path` is one of the files the tests plant with [`SECRET`] in them: under a folder
/// `secret/`, or named `unused.*`.
fn is_planted(path: &Path) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    path.parent().and_then(Path::file_name) == Some("secret".as_ref())
        || name.is_some_and(|n| n.starts_with("unused."))
}

/// Whether any file under `dir` (recursively) holds [`SECRET`], other than those planted.
fn leaked(dir: &Path) -> Option<PathBuf> {
    for e in std::fs::read_dir(dir).expect("ls").flatten() {
        let path = e.path();
        let kind = std::fs::symlink_metadata(&path).expect("stat").file_type();
        if kind.is_dir() {
            if let Some(p) = leaked(&path) {
                return Some(p);
            }
        } else if kind.is_file() && !is_planted(&path) {
            let bytes = std::fs::read(&path).expect("read");
            if bytes.windows(SECRET.len()).any(|w| w == SECRET) {
                return Some(path);
            }
        }
    }
    None
}

/// A folder `asset/` holding a square's `m.bin`, beside `secret/` holding files of
/// [`SECRET`] bytes (`secret/s.bin`, `secret/s.png`) and a symlink `asset/link.bin` to one.
fn asset_folder() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let asset = dir.path().join("asset");
    let secret = dir.path().join("secret");
    std::fs::create_dir_all(&asset).expect("mkdir");
    std::fs::create_dir_all(&secret).expect("mkdir");
    std::fs::write(secret.join("s.bin"), SECRET.repeat(8)).expect("write");
    std::fs::write(secret.join("s.png"), SECRET).expect("write");
    std::os::unix::fs::symlink(secret.join("s.bin"), asset.join("link.bin")).expect("link");
    std::os::unix::fs::symlink(secret.join("s.png"), asset.join("link.png")).expect("link");
    let mut b = square();
    b.node(json!({"mesh": 0}));
    std::fs::write(asset.join("m.bin"), &b.bin).expect("write");
    (dir, asset)
}

/// The square's document with its buffer at `m.bin`, as [`asset_folder`] writes it.
fn square_doc() -> Value {
    let mut b = square();
    b.node(json!({"mesh": 0}));
    b.json(BufferAt::File("m.bin"))
}

/// `doc` with one image at `uri`, shown by the base colour of a material every primitive has.
fn with_image(mut doc: Value, uri: &str) -> Value {
    doc["images"] = json!([{ "uri": uri }]);
    doc["textures"] = json!([{ "source": 0 }]);
    doc["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    doc
}

/// Writes `doc` as `dir/name`.
fn put(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, doc.to_string()).expect("write");
    p
}

#[test]
fn uris_that_leave_the_asset_folder_are_refused_naming_them() {
    let (dir, asset) = asset_folder();
    let secret = dir.path().join("secret/s.bin");
    let abs = s(&secret).to_owned();
    let encoded = abs.replace('/', "%2F");
    // Every way out: `..`, an absolute path, the same percent-encoded, `..` percent-encoded,
    // `..` after a folder, a symlink inside that points out, the process's own environment.
    let escapes = [
        "../secret/s.bin",
        abs.as_str(),
        encoded.as_str(),
        "..%2Fsecret%2Fs.bin",
        "sub/../../secret/s.bin",
        "link.bin",
        "/proc/self/environ",
    ];
    let out = asset.join("out.glb");
    for uri in escapes {
        // A buffer is read by every command: each refuses it.
        let mut doc = square_doc();
        doc["buffers"][0]["uri"] = json!(uri);
        let gltf = put(&asset, "buffer.gltf", &doc);
        refused(&["info", s(&gltf)], &["buffer.gltf", "buffers[0]", uri]);
        refused(
            &["bake", s(&gltf), "--per-vertex", s(&out), "-q"],
            &["buffers[0]", uri],
        );
        // An image is read only for an output that keeps the asset, and then refused.
        let gltf = put(&asset, "image.gltf", &with_image(square_doc(), uri));
        refused(
            &["bake", s(&gltf), "--per-vertex", s(&out), "-q"],
            &["image.gltf", "images[0]", uri],
        );
        assert!(!out.exists(), "{uri}");
    }
    // A URI that stays inside (through a folder and back) is read.
    std::fs::create_dir(asset.join("sub")).expect("mkdir");
    let mut doc = square_doc();
    doc["buffers"][0]["uri"] = json!("sub/../m.bin");
    let gltf = put(&asset, "inside.gltf", &doc);
    ok(&["bake", s(&gltf), "--per-vertex", s(&out), "-q"]);
    assert_eq!(leaked(dir.path()), None);
    // --asset-root widens the allowed folder to the one above: the same `..` is read.
    let mut doc = square_doc();
    std::fs::write(
        dir.path().join("up.bin"),
        std::fs::read(asset.join("m.bin")).expect("bin"),
    )
    .expect("write");
    doc["buffers"][0]["uri"] = json!("../up.bin");
    let gltf = put(&asset, "up.gltf", &doc);
    refused(&["info", s(&gltf)], &["`..` leaves the asset's folder"]);
    ok(&["info", s(&gltf), "--asset-root", s(dir.path())]);
}

#[test]
fn unused_buffers_and_images_are_neither_read_nor_written() {
    let (dir, asset) = asset_folder();
    std::fs::write(asset.join("unused.bin"), SECRET.repeat(4)).expect("write");
    std::fs::write(asset.join("unused.png"), SECRET).expect("write");
    std::fs::write(asset.join("used.png"), b"\x89PNG used image bytes").expect("write");
    let mut doc = with_image(square_doc(), "used.png");
    // A buffer no view lies in (one on a file that does not exist, one on the secret), an
    // image no texture shows.
    doc["buffers"].as_array_mut().expect("buffers").extend([
        json!({"uri": "unused.bin", "byteLength": SECRET.len() * 4}),
        json!({"uri": "gone.bin", "byteLength": 64}),
    ]);
    doc["images"]
        .as_array_mut()
        .expect("images")
        .insert(0, json!({"uri": "unused.png"}));
    doc["textures"][0]["source"] = json!(1);
    let gltf = put(&asset, "m.gltf", &doc);
    let out = asset.join("out.glb");
    ok(&["bake", s(&gltf), "--per-vertex", s(&out), "-q"]);
    assert_eq!(leaked(dir.path()), None);
    let (json, bin) = read_glb(&out);
    assert_eq!(json["images"].as_array().map(Vec::len), Some(1), "{json}");
    assert_eq!(json["textures"][0]["source"], 0);
    assert!(bin.windows(15).any(|w| w == b"used image byte"));
    crate::util::validate_gltf(&out);
}

#[test]
fn images_are_read_only_for_an_output_that_keeps_the_asset() {
    let (_dir, asset) = asset_folder();
    // An image that is a FIFO would block whoever reads it.
    let fifo = asset.join("blocks.png");
    let st = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(st.success());
    let gltf = put(&asset, "m.gltf", &with_image(square_doc(), "blocks.png"));
    let ply = asset.join("out.ply");
    let o = ok_within(&["bake", s(&gltf), "--per-vertex", s(&ply), "-q"]);
    assert!(!stderr(&o).contains("images"), "{}", stderr(&o));
    // A GLB keeps the asset: the image is opened, found not to be a file, and left out with a
    // warning rather than waited on.
    let out = asset.join("out.glb");
    let o = ok_within(&["bake", s(&gltf), "--per-vertex", s(&out), "-q"]);
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

/// [`ok`], failing the test where the command takes more than 20 seconds (a hang).
fn ok_within(args: &[&str]) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("{args:?} hangs");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().expect("output");
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// A glTF of `nodes` root nodes each drawing mesh 0, whose one primitive's POSITION is a
/// sparse accessor of `count` zero vertices (no buffer view; one sparse value): a few bytes
/// per node that ask for `nodes × count` vertices.
fn sparse_instances(nodes: usize, count: usize) -> Value {
    let bin: Vec<u8> = [0u32.to_le_bytes().as_slice(), &[0u8; 12]].concat();
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes).collect::<Vec<_>>()}],
        "nodes": vec![json!({"mesh": 0}); nodes],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{
            "componentType": 5126, "count": count, "type": "VEC3",
            "min": [0, 0, 0], "max": [0, 0, 0],
            "sparse": {
                "count": 1,
                "indices": {"bufferView": 0, "componentType": 5125},
                "values": {"bufferView": 1}
            }
        }],
        "bufferViews": [
            {"buffer": 0, "byteLength": 4},
            {"buffer": 0, "byteOffset": 4, "byteLength": 12}
        ],
        "buffers": [{"byteLength": 16, "uri": format!("data:application/octet-stream;base64,{b64}")}]
    })
}

/// The square drawn by `nodes` root nodes.
fn instanced_squares(nodes: usize) -> Value {
    let mut b = square();
    for _ in 0..nodes {
        b.node(json!({"mesh": 0}));
    }
    b.scene(&(0..nodes).collect::<Vec<_>>());
    b.json(BufferAt::DataUri)
}

#[test]
fn amplifications_are_refused_within_the_limit_they_were_given() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let out = d.join("out.glb");
    const GIB: u64 = 1 << 30;
    // 65,535 nodes drawing a 65,536-vertex sparse accessor: 1 MB asking for 2^32 vertices.
    let sparse = put(d, "sparse.gltf", &sparse_instances(65_535, 65_536));
    // 2^20 nodes drawing one square: the document's own structures are the amplification.
    let nodes = put(d, "nodes.gltf", &instanced_squares(1 << 20));
    // Eight images naming one 256 MiB file (sparse on disk): 2 GiB for a GLB to embed.
    let big = d.join("big.png");
    std::fs::File::create(&big)
        .and_then(|f| f.set_len(256 << 20))
        .expect("big");
    let mut eight = with_image(square_doc(), "big.png");
    eight["images"] = json!(vec![json!({"uri": "big.png"}); 8]);
    eight["textures"] = json!((0..8).map(|i| json!({"source": i})).collect::<Vec<_>>());
    std::fs::write(d.join("m.bin"), square().bin).expect("bin");
    let eight = put(d, "eight.gltf", &eight);
    for (args, limit) in [
        (vec!["info", s(&sparse), "--max-memory", "1G"], GIB),
        (
            vec![
                "bake",
                s(&sparse),
                "--per-vertex",
                s(&out),
                "--max-memory",
                "1G",
            ],
            GIB,
        ),
        (vec!["info", s(&nodes), "--max-memory", "1G"], GIB),
        (
            vec![
                "bake",
                s(&eight),
                "--per-vertex",
                s(&out),
                "--max-memory",
                "256M",
            ],
            256 << 20,
        ),
    ] {
        let err = refused(
            &args,
            &["loading the mesh needs about", "more than --max-memory"],
        );
        let (code, peak) = peak_rss_any(&args);
        assert_eq!(code, Some(1), "{args:?}");
        assert!(peak < limit, "{args:?}: peak {peak} over {limit}: {err}");
        assert!(!out.exists());
    }
    // 2^15 nodes drawing one scene-sized square: a mesh small enough to load, whose
    // coincident big triangles the contact index once split into 2^10 references each
    // (3.3 GB at this size, 24 GB at 2^20).
    let squares = put(d, "squares.gltf", &instanced_squares(1 << 15));
    let args = ["info", s(&squares), "--max-memory", "1G"];
    let (code, peak) = peak_rss_any(&args);
    assert_eq!(code, Some(0), "{args:?}");
    assert!(peak < GIB, "{args:?}: peak {peak} over 1 GiB");
    // Without an output that keeps the asset, the images are not read at all.
    ok(&["info", s(&eight), "--max-memory", "256M"]);
    ok(&[
        "bake",
        s(&eight),
        "--per-vertex",
        s(&d.join("o.ply")),
        "--max-memory",
        "256M",
        "-q",
    ]);
    // The same budget holds for the meshes a bake reads besides its own.
    let ply = d.join("o2.ply");
    let box_obj = scene("box.obj");
    refused(
        &[
            "bake",
            &box_obj,
            "--per-vertex",
            s(&ply),
            "--occluders",
            s(&sparse),
            "--max-memory",
            "1G",
        ],
        &["loading the mesh needs about"],
    );
    assert!(!ply.exists());
}

#[test]
fn inputs_that_are_not_regular_files_are_refused_before_they_are_read() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let fifo = d.join("fifo.obj");
    let st = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(st.success());
    // 2 GiB of zero bytes (sparse on disk): refused from its first bytes, not read whole.
    let zeros = d.join("zeros.obj");
    std::fs::File::create(&zeros)
        .and_then(|f| f.set_len(2 << 30))
        .expect("zeros");
    let out = d.join("o.ply");
    for (mesh, why) in [
        (s(&fifo), "is a FIFO"),
        ("/dev/zero", "is a character device"),
        (s(d), "is a folder"),
        (s(&zeros), "not a mesh format obscurance recognises"),
    ] {
        let start = Instant::now();
        refused(&["bake", mesh, "--per-vertex", s(&out)], &[why]);
        assert!(start.elapsed() < Duration::from_secs(10), "{mesh}");
    }
    let box_obj = scene("box.obj");
    let csv = d.join("o.csv");
    refused(
        &["points", &box_obj, "--input", s(&fifo), "--out", s(&csv)],
        &["fifo.obj", "is a FIFO"],
    );
    refused(&["merge", s(&fifo), "--out", s(&out)], &["is a FIFO"]);
    // A sidecar that is a FIFO beside an ordinary mesh.
    std::fs::copy(&box_obj, d.join("m.obj")).expect("copy");
    let st = Command::new("mkfifo")
        .arg(d.join("m.toml"))
        .status()
        .expect("mkfifo");
    assert!(st.success());
    refused(&["info", s(&d.join("m.obj"))], &["m.toml", "is a FIFO"]);
    assert!(!out.exists() && !csv.exists());
}

#[test]
fn the_address_space_limit_is_part_of_the_default_memory_limit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("r.exr");
    // Under `ulimit -v` a render too large for what is left is refused, not aborted.
    let command = format!(
        "ulimit -v 6000000 && exec {BIN} render {} --width 16384 --height 16384 --samples 1 --out {}",
        scene("box.obj"),
        s(&out)
    );
    let o = Command::new("sh")
        .arg("-c")
        .arg(&command)
        .output()
        .expect("sh");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the address space left under ulimit -v"),
        "{err}"
    );
    assert!(!out.exists());
}

/// The shard `path` with `from` replaced by `to` in its header and its checksum made again:
/// what a tampered shard looks like to the merge.
fn tamper(path: &Path, from: &str, to: &str) {
    let bytes = std::fs::read(path).expect("shard");
    let body = &bytes[..bytes.len() - 8];
    let text = String::from_utf8_lossy(body);
    assert!(text.contains(from), "{from}");
    let end = body.windows(2).position(|w| w == b"\n\n").expect("header");
    let header = String::from_utf8(body[..end].to_vec()).expect("text");
    let mut new = header.replace(from, to).into_bytes();
    new.extend_from_slice(&body[end..]);
    let mut hash = obscurance::hash::Fnv64::default();
    hash.update(&new);
    new.extend_from_slice(&hash.finish().to_le_bytes());
    std::fs::write(path, new).expect("write");
}

#[test]
fn merge_estimates_its_memory_before_it_allocates() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exr = dir.path().join("lm.exr");
    let uv = scene("box_uv.obj");
    ok(&[
        "bake",
        &uv,
        "--lightmap",
        "64",
        "--out",
        s(&exr),
        "--shard",
        "0/1",
        "-q",
    ]);
    let shard = dir.path().join("lm.exr.shard-0-of-1");
    tamper(&shard, "size=64", "size=16384");
    let args = ["merge", s(&shard), "--out", s(&exr), "--max-memory", "100M"];
    refused(
        &args,
        &["merge needs about", "16384×16384 lightmap", "--max-memory"],
    );
    let (_, peak) = peak_rss_any(&args);
    assert!(peak < 100 << 20, "peak {peak}");
    assert!(!exr.exists());
}

#[test]
fn outputs_the_user_did_not_name_replace_only_obscurances_own_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let uv = scene("box_uv.obj");
    let mesh = d.join("duck.obj");
    std::fs::copy(&uv, &mesh).expect("copy");
    // The user's own files where the preview and the unwrapped OBJ would go.
    std::fs::write(d.join("duck.png"), b"the user's texture").expect("write");
    let exr = d.join("duck.exr");
    let other = d.join("other.obj");
    std::fs::copy(&uv, &other).expect("copy");
    let bake = |extra: &[&str]| {
        let mut args = vec![
            "bake",
            s(&other),
            "--lightmap",
            "128",
            "--out",
            s(&exr),
            "-q",
        ];
        args.extend(extra);
        run(&args)
    };
    let o = bake(&[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("duck.png: the PNG preview would replace this file"),
        "{err}"
    );
    assert!(err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read(d.join("duck.png")).expect("png"),
        b"the user's texture"
    );
    assert!(!exr.exists());
    // The unwrapped OBJ beside the EXR would replace the user's duck.obj.
    let o = bake(&["--unwrap", "--no-preview"]);
    assert!(
        stderr(&o).contains("duck.obj: the unwrapped OBJ would replace"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(&mesh).expect("obj"),
        std::fs::read(&uv).expect("obj")
    );
    // --force replaces them; a second run replaces what obscurance wrote, without it.
    ok(&[
        "bake",
        s(&other),
        "--lightmap",
        "128",
        "--out",
        s(&exr),
        "--unwrap",
        "--force",
        "-q",
    ]);
    assert_ne!(
        std::fs::read(d.join("duck.png")).expect("png"),
        b"the user's texture"
    );
    assert_ne!(
        std::fs::read(&mesh).expect("obj"),
        std::fs::read(&uv).expect("obj")
    );
    ok(&[
        "bake",
        s(&other),
        "--lightmap",
        "128",
        "--out",
        s(&exr),
        "--unwrap",
        "-q",
    ]);
    // The same for a render's preview.
    std::fs::write(d.join("r.png"), b"mine").expect("write");
    let r = d.join("r.exr");
    let box_obj = scene("box.obj");
    let args = [
        "render",
        box_obj.as_str(),
        "--out",
        s(&r),
        "--width",
        "8",
        "--height",
        "8",
    ];
    refused(&args, &["r.png: the PNG preview would replace"]);
    ok(&[&args[..], &["--no-preview"]].concat());
    assert_eq!(std::fs::read(d.join("r.png")).expect("png"), b"mine");
}

#[test]
fn no_output_is_a_file_the_asset_refers_to() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    // The asset's external buffer is `geom.glb`: a per-vertex GLB of that name would destroy
    // the asset.
    let mut b = square();
    b.node(json!({"mesh": 0}));
    std::fs::write(d.join("geom.glb"), &b.bin).expect("bin");
    let gltf = put(d, "m.gltf", &b.json(BufferAt::File("geom.glb")));
    let before = std::fs::read(d.join("geom.glb")).expect("bin");
    refused(
        &["bake", s(&gltf), "--per-vertex", s(&d.join("geom.glb"))],
        &[
            "--per-vertex and a file the mesh refers to are the same file",
            "geom.glb",
        ],
    );
    assert_eq!(std::fs::read(d.join("geom.glb")).expect("bin"), before);
    // Its texture `tex.png` is where a lightmap's preview `tex.png` would go.
    let gltf = put(
        d,
        "t.gltf",
        &with_image(b.json(BufferAt::File("geom.glb")), "tex.png"),
    );
    std::fs::write(d.join("tex.png"), b"\x89PNG the asset's texture").expect("png");
    refused(
        &[
            "bake",
            s(&gltf),
            "--lightmap",
            "16",
            "--out",
            s(&d.join("tex.exr")),
        ],
        &["tex.png"],
    );
    let glb_out = d.join("tex.glb");
    let o = run(&[
        "bake",
        s(&gltf),
        "--lightmap",
        "16",
        "--out",
        s(&glb_out),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("tex.png")).expect("png"),
        b"\x89PNG the asset's texture"
    );
}

#[test]
fn confinement_refuses_every_path_outside_before_work_starts() {
    let (dir, asset) = asset_folder();
    let d = dir.path();
    let box_obj = scene("box.obj");
    let mesh = asset.join("box.obj");
    std::fs::copy(&box_obj, &mesh).expect("copy");
    let confine = ["--confine", s(&asset)];
    let inside = asset.join("o.ply");
    // Inside: works.
    ok(&cat(
        &["bake", s(&mesh), "--per-vertex", s(&inside), "-q"],
        &confine,
    ));
    // An input outside.
    refused(
        &cat(&["bake", &box_obj, "--per-vertex", s(&inside)], &confine),
        &["lies outside the confinement"],
    );
    // An output outside, through a symlinked folder, or that is a symlink.
    std::os::unix::fs::symlink(d.join("secret"), asset.join("out")).expect("link");
    std::os::unix::fs::symlink(d.join("secret/s.bin"), asset.join("o.csv")).expect("link");
    for out in [d.join("o.ply"), asset.join("out/o.ply")] {
        refused(
            &cat(&["bake", s(&mesh), "--per-vertex", s(&out)], &confine),
            &["lies outside the confinement"],
        );
    }
    let bake = [
        "bake",
        s(&mesh),
        "--per-vertex",
        s(&inside),
        "--csv",
        "/dev/null",
    ];
    refused(&cat(&bake, &confine), &["lies outside the confinement"]);
    refused(
        &cat(
            &[
                "bake",
                s(&mesh),
                "--per-vertex",
                s(&inside),
                "--csv",
                s(&asset.join("o.csv")),
            ],
            &confine,
        ),
        &["is a symlink"],
    );
    // The extra meshes, and the environment variable.
    refused(
        &cat(
            &[
                "bake",
                s(&mesh),
                "--per-vertex",
                s(&inside),
                "--occluders",
                &box_obj,
            ],
            &confine,
        ),
        &["--occluders", "lies outside the confinement"],
    );
    let o = Command::new(BIN)
        .args(["info", &box_obj])
        .env("OBSCURANCE_CONFINE", &asset)
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("lies outside the confinement"),
        "{}",
        stderr(&o)
    );
    assert_eq!(leaked(d), None);
    // A GLB of a glTF whose buffer is inside the asset folder but the asset root is widened
    // past the confinement: refused up front.
    refused(
        &cat(&["info", s(&mesh), "--asset-root", s(d)], &confine),
        &["--asset-root", "outside the confinement"],
    );
    // A sidecar that is a symlink out of the asset's folder is refused even unconfined.
    std::os::unix::fs::symlink(d.join("secret/s.bin"), asset.join("box.toml")).expect("link");
    refused(
        &["info", s(&mesh)],
        &["box.toml", "outside the asset's folder"],
    );
}

#[test]
fn shards_of_different_external_buffers_do_not_merge() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let mut b = square();
    b.node(json!({"mesh": 0}));
    let gltf = b.write_external(d, "m");
    let out = d.join("v.ply");
    let shard = |k: u32| {
        ok(&[
            "bake",
            s(&gltf),
            "--per-vertex",
            s(&out),
            "--shard",
            &format!("{k}/2"),
            "-q",
        ]);
    };
    shard(0);
    // The geometry changes in its .bin alone, between the two shards.
    let bin = d.join("m.bin");
    let mut bytes = std::fs::read(&bin).expect("bin");
    bytes[4..8].copy_from_slice(&0.5f32.to_le_bytes());
    std::fs::write(&bin, &bytes).expect("write");
    shard(1);
    let parts = [d.join("v.ply.shard-0-of-2"), d.join("v.ply.shard-1-of-2")];
    let o = run(&["merge", s(&parts[0]), s(&parts[1]), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("mesh_hash"), "{}", stderr(&o));
    assert!(!out.exists());
    std::fs::remove_file(&parts[0]).expect("rm");
    shard(0);
    ok(&["merge", s(&parts[0]), s(&parts[1]), "--out", s(&out), "-q"]);
    // Editing the .bin after both shards: the merge reads it and refuses.
    bytes[4..8].copy_from_slice(&0.25f32.to_le_bytes());
    std::fs::write(&bin, &bytes).expect("write");
    std::fs::remove_file(&out).expect("rm");
    let o = run(&["merge", s(&parts[0]), s(&parts[1]), "--out", s(&out)]);
    assert!(
        stderr(&o).contains("not the mesh the shards were baked from"),
        "{}",
        stderr(&o)
    );
}

/// `a` then `b`.
fn cat<'a>(a: &[&'a str], b: &[&'a str]) -> Vec<&'a str> {
    [a, b].concat()
}
