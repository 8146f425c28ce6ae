//! File names and folders that someone else chose: a mesh whose name holds a newline (an
//! attempt to add `seed=99` to the provenance) or bytes that are not UTF-8 bakes, shards and
//! merges like any other, its provenance one escaped line per key in every format.

use std::ffi::{OsStr, OsString};
use std::os::unix::ffi::{OsStrExt, OsStringExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util::{BIN, read_glb, scene, stderr};

/// Runs the binary with `args` (any bytes) and checks that it succeeded.
fn ok_os(args: &[&OsStr]) -> Output {
    let o = Command::new(BIN).args(args).output().expect("runs");
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// `dir/name` for a name of any bytes.
fn named(dir: &Path, name: &[u8]) -> PathBuf {
    dir.join(OsStr::from_bytes(name))
}

/// `p` joined with `suffix`, as the shards beside an output are named.
fn with_suffix(p: &Path, suffix: &str) -> PathBuf {
    let mut s = p.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The provenance as one run of the binary writes it: the escaped bytes of `p`.
fn escaped(p: &Path) -> String {
    obscurance::output::escape(p.as_os_str().as_bytes())
}

/// The `obscurance` attribute of an EXR, as its bytes.
fn exr_provenance(path: &Path) -> Vec<u8> {
    use exr::meta::attribute::{AttributeValue, Text};
    let meta = exr::meta::MetaData::read_from_file(path, false).expect("EXR header");
    let header = &meta.headers[0];
    match header.own_attributes.other.get(&Text::from("obscurance")) {
        Some(AttributeValue::Text(t)) => t.bytes().to_vec(),
        other => panic!("{}: obscurance attribute {other:?}", path.display()),
    }
}

/// A PNG's text chunks (tEXt and iTXt) as (keyword, text).
fn png_texts(path: &Path) -> Vec<(String, String)> {
    let file = std::fs::File::open(path).expect("PNG");
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("PNG header");
    let info = reader.info();
    let latin1 = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()));
    let utf8 = info
        .utf8_text
        .iter()
        .map(|t| (t.keyword.clone(), t.get_text().expect("iTXt text")));
    latin1.chain(utf8).collect()
}

/// The lines of `text` that start with `key=`.
fn lines_of<'a>(text: &'a str, key: &str) -> Vec<&'a str> {
    let prefix = format!("{key}=");
    text.lines().filter(|l| l.starts_with(&prefix)).collect()
}

/// Checks the provenance of every output a per-vertex bake and a lightmap bake of `mesh`
/// write (EXR, PNG, PLY, GLB): one `seed=` each, and `scene` the escaped name.
fn check_provenance(dir: &Path, mesh: &Path, lm: &Path, ply: &Path) {
    let want = escaped(mesh);
    assert!(!want.contains('\n') && !want.contains('\r'), "{want:?}");
    let exr = String::from_utf8(exr_provenance(lm)).expect("UTF-8 provenance");
    assert_eq!(lines_of(&exr, "seed"), ["seed=1"], "{exr}");
    assert_eq!(lines_of(&exr, "scene"), [format!("scene={want}")], "{exr}");
    assert!(exr.lines().all(|l| l.contains('=')), "{exr}");
    let texts = png_texts(&lm.with_extension("png"));
    let scene: Vec<&String> = texts
        .iter()
        .filter(|(k, _)| k == "obscurance:scene")
        .map(|(_, v)| v)
        .collect();
    assert_eq!(scene, [&want]);
    let seeds = texts.iter().filter(|(k, _)| k == "obscurance:seed").count();
    assert_eq!(seeds, 1, "{texts:?}");
    let bytes = std::fs::read(ply).expect("PLY");
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("header");
    let header = std::str::from_utf8(&bytes[..end]).expect("UTF-8 header");
    let comments: Vec<&str> = header
        .lines()
        .filter_map(|l| l.strip_prefix("comment obscurance "))
        .collect();
    assert_eq!(
        comments.iter().filter(|l| l.starts_with("seed=")).count(),
        1
    );
    assert!(
        comments.contains(&format!("scene={want}").as_str()),
        "{header}"
    );
    assert!(header.lines().all(|l| !l.starts_with("seed=")), "{header}");
    let glb = dir.join("v.glb");
    ok_os(&[
        "bake".as_ref(),
        mesh.as_os_str(),
        "--per-vertex".as_ref(),
        glb.as_os_str(),
        "--seed".as_ref(),
        "1".as_ref(),
        "-q".as_ref(),
    ]);
    let (doc, _) = read_glb(&glb);
    let extras = &doc["asset"]["extras"]["obscurance"];
    assert_eq!(extras["scene"], serde_json::Value::String(want.clone()));
    assert_eq!(extras["seed"], "1");
}

/// Bakes `mesh` per vertex and as a lightmap, whole and as 2 shards merged: the merge finds
/// the mesh the shards record, whatever its bytes, and writes the bytes of the whole run.
fn bake_shard_and_merge(dir: &Path, mesh: &Path) {
    let m = mesh.as_os_str();
    let (lm, ply) = (dir.join("lm.exr"), dir.join("v.ply"));
    let base: [&OsStr; 5] = [
        "bake".as_ref(),
        m,
        "--seed".as_ref(),
        "1".as_ref(),
        "-q".as_ref(),
    ];
    let lightmap = |out: &Path, extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend([
            "--lightmap".as_ref(),
            "32".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        args.extend(extra.iter().map(|a| OsStr::new(*a)));
        ok_os(&args);
    };
    let vertex = |out: &Path, extra: &[&str]| {
        let mut args = base.to_vec();
        args.extend(["--per-vertex".as_ref(), out.as_os_str()]);
        args.extend(extra.iter().map(|a| OsStr::new(*a)));
        ok_os(&args);
    };
    lightmap(&lm, &[]);
    vertex(&ply, &[]);
    check_provenance(dir, mesh, &lm, &ply);
    let parts = dir.join("parts");
    std::fs::create_dir(&parts).expect("mkdir");
    let (lm_part, ply_part) = (parts.join("lm.exr"), parts.join("v.ply"));
    for k in ["0/2", "1/2"] {
        lightmap(&lm_part, &["--shard", k]);
        vertex(&ply_part, &["--shard", k]);
    }
    for (part, whole) in [(&lm_part, &lm), (&ply_part, &ply)] {
        let merged = dir.join(format!(
            "merged.{}",
            whole.extension().and_then(OsStr::to_str).expect("ext")
        ));
        let shards = [
            with_suffix(part, ".shard-0-of-2"),
            with_suffix(part, ".shard-1-of-2"),
        ];
        ok_os(&[
            "merge".as_ref(),
            shards[0].as_os_str(),
            shards[1].as_os_str(),
            "--out".as_ref(),
            merged.as_os_str(),
            "--no-preview".as_ref(),
        ]);
        let (a, b) = (
            std::fs::read(&merged).expect("merged"),
            std::fs::read(whole).expect("whole"),
        );
        assert!(
            a == b,
            "{}: the merge differs from one run",
            merged.display()
        );
    }
}

/// A copy of `scenes/box_uv.obj` at `dir/name`.
fn box_named(dir: &Path, name: &[u8]) -> PathBuf {
    let mesh = named(dir, name);
    std::fs::copy(scene("box_uv.obj"), &mesh).expect("copy");
    mesh
}

#[test]
fn a_newline_in_the_mesh_name_adds_no_provenance_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = box_named(dir.path(), b"x\nseed=99\n\r.obj");
    bake_shard_and_merge(dir.path(), &mesh);
}

#[test]
fn a_mesh_name_that_is_not_utf8_bakes_shards_and_merges() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = box_named(dir.path(), b"caf\xe9 \\ \xff\x1b[31m.obj");
    bake_shard_and_merge(dir.path(), &mesh);
    // A name of printable UTF-8 beyond Latin-1 is kept as it is.
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = box_named(dir.path(), "\u{65e5}\u{672c}.obj".as_bytes());
    assert!(escaped(&mesh).ends_with("\u{65e5}\u{672c}.obj"));
    bake_shard_and_merge(dir.path(), &mesh);
}

/// Shards record the mesh's path exactly: two spellings of one non-UTF-8 file (a relative
/// path from another folder and the absolute one) merge, and the merge reads that file.
#[test]
fn shards_of_a_non_utf8_mesh_merge_from_two_spellings() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let name = b"m\xe9sh\n.obj";
    let mesh = box_named(d, name);
    let sub = d.join("sub");
    std::fs::create_dir(&sub).expect("mkdir");
    let mut relative = b"../".to_vec();
    relative.extend_from_slice(name);
    let relative = PathBuf::from(OsString::from_vec(relative));
    let out = d.join("v.ply");
    for (k, (cwd, spelling)) in [(d, mesh.clone()), (&sub, relative)]
        .into_iter()
        .enumerate()
    {
        let o = Command::new(BIN)
            .current_dir(cwd)
            .arg("bake")
            .arg(&spelling)
            .args(["--per-vertex".as_ref(), out.as_os_str()])
            .args(["--shard", &format!("{k}/2"), "-q"])
            .output()
            .expect("runs");
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Merged from `sub`, where the relative spelling names the mesh too.
    let merged = d.join("merged.ply");
    let o = Command::new(BIN)
        .current_dir(&sub)
        .arg("merge")
        .arg(with_suffix(&out, ".shard-0-of-2"))
        .arg(with_suffix(&out, ".shard-1-of-2"))
        .arg("--out")
        .arg(&merged)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = d.join("whole.ply");
    ok_os(&[
        "bake".as_ref(),
        mesh.as_os_str(),
        "--per-vertex".as_ref(),
        whole.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(std::fs::read(&merged).expect("merged") == std::fs::read(&whole).expect("whole"));
}
