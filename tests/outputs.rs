//! Safe outputs: an output that is an input, or two outputs that are one file, are refused
//! before anything is computed; bad output locations are reported at once; output sets are
//! never mixed; long names work; symlinks, FIFOs and devices follow the README's rule.

use std::path::Path;

use crate::util::{ok, run, s, scene, stderr, write};

const FAST: [&str; 5] = ["--samples", "2", "--threads", "2", "-q"];

/// Runs `args` (plus [`FAST`] where the command samples) and checks that it fails with one line containing `needle`.
fn refused(args: &[&str], needle: &str) -> String {
    let mut all: Vec<&str> = args.to_vec();
    match args[0] {
        "merge" => all.push("-q"),
        "study" => all.extend(&FAST[2..]),
        _ => all.extend(FAST),
    }
    let o = run(&all);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(err.contains(needle), "{args:?}: `{err}` lacks `{needle}`");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    err
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let mesh = d.join("m.obj");
    std::fs::copy(scene("box.obj"), &mesh).expect("copy");
    let points = write(d, "p.csv", "0.5,0.5,0.5,0,1,0\n");
    std::os::unix::fs::symlink("m.obj", d.join("link.obj")).expect("symlink");
    std::fs::hard_link(&mesh, d.join("hard.obj")).expect("hard link");
    let (m, p) = (s(&mesh), s(&points));
    let same = |flag: &str, other: &str, spelled: &Path| {
        format!("{flag} and {other} are the same file: {}", s(spelled))
    };
    let pv = d.join("o.ply");
    let o = s(&pv);
    // The mesh as --csv, through another spelling, a symlink and a hard link.
    for name in ["m.obj", "./m.obj", "link.obj", "hard.obj"] {
        let csv = d.join(name);
        let args = ["bake", m, "--per-vertex", o, "--csv", s(&csv)];
        refused(&args, &same("--csv", "the mesh", &csv));
        let args = ["points", m, "--input", p, "--output", s(&csv)];
        refused(&args, &same("--out", "the scene", &csv));
    }
    let again = d.join(".").join("p.csv");
    let args = ["points", m, "--input", p, "--output", s(&again)];
    refused(&args, &same("--out", "--input", &again));
    // The sidecar is an input too.
    let toml = write(d, "m.toml", "dmax = 0.5\n");
    let args = ["bake", m, "--per-vertex", o, "--csv", s(&toml)];
    refused(&args, &same("--csv", "the scene's sidecar", &toml));
    // render: the preview beside --out is the scene.
    let png_scene = d.join("r.png");
    std::fs::copy(&mesh, &png_scene).expect("copy");
    let exr = d.join("r.exr");
    let args = ["render", s(&png_scene), "--out", s(&exr)];
    refused(&args, &same("the PNG preview", "the scene", &png_scene));
    // study: a file it writes into --out is the scene.
    let report = d.join("report.md");
    std::fs::copy(&mesh, &report).expect("copy");
    refused(
        &["study", s(&report), "--out", s(d), "--runs", "2"],
        &same("--out", "the scene", &report),
    );
    std::fs::remove_file(&toml).expect("rm");
    // merge: a shard as --csv.
    ok(&["bake", m, "--per-vertex", o, "--shard", "0/1", "-q"]);
    let shard = d.join("o.ply.shard-0-of-1");
    let out = d.join("merged.ply");
    let args = ["merge", s(&shard), "--out", s(&out), "--csv", s(&shard)];
    refused(&args, &same("--csv", "a shard", &shard));
    let bytes = std::fs::read(&shard).expect("shard");
    assert_eq!(
        std::fs::read(&mesh).expect("mesh"),
        std::fs::read(scene("box.obj")).expect("box")
    );
    assert_eq!(
        std::fs::read(&points).expect("points"),
        b"0.5,0.5,0.5,0,1,0\n"
    );
    assert_eq!(std::fs::read(&shard).expect("shard"), bytes);
    assert!(!out.exists() && !pv.exists() && !exr.exists());
}

#[test]
fn two_outputs_that_are_one_file_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let mesh = scene("box.obj");
    let ply = d.join("o.ply");
    for csv in [d.join("o.ply"), d.join(".").join("o.ply")] {
        let args = ["bake", &mesh, "--per-vertex", s(&ply), "--csv", s(&csv)];
        let err = refused(&args, "--csv and --per-vertex are the same file");
        assert!(err.contains(s(&csv)), "{err}");
        assert!(names(d).is_empty(), "{:?}", names(d));
    }
    // Existing, and through a symlink.
    std::fs::write(&ply, "old").expect("write");
    std::os::unix::fs::symlink(&ply, d.join("l.csv")).expect("symlink");
    let csv = d.join("l.csv");
    let args = ["bake", &mesh, "--per-vertex", s(&ply), "--csv", s(&csv)];
    refused(&args, "--csv and --per-vertex are the same file");
    assert_eq!(std::fs::read(&ply).expect("ply"), b"old");
}

#[test]
fn bad_output_locations_are_reported_before_anything_is_computed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let file = write(d, "file.txt", "x");
    let under = file.join("out.ply");
    let kitchen = scene("kitchen.obj");
    // The bake prints "baking ..." when it starts work: these fail before, without -q.
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec![
                "bake".into(),
                kitchen.clone(),
                "--per-vertex".into(),
                s(&under).into(),
            ],
            format!("--per-vertex {}: {} is not a folder", s(&under), s(&file)),
        ),
        (
            vec![
                "bake".into(),
                kitchen.clone(),
                "--per-vertex".into(),
                s(&d.join("no/o.ply")).into(),
            ],
            "does not exist".into(),
        ),
        (
            vec![
                "bake".into(),
                kitchen.clone(),
                "--per-vertex".into(),
                s(&d.join("o.ply")).into(),
                "--csv".into(),
                s(d).into(),
            ],
            format!("--csv {}: is a folder", s(d)),
        ),
        // A missing scene is not read first: the output is refused.
        (
            vec![
                "render".into(),
                "missing.obj".into(),
                "--out".into(),
                s(&file.join("r.exr")).into(),
            ],
            "--out".into(),
        ),
        (
            vec![
                "points".into(),
                "missing.obj".into(),
                "--input".into(),
                "p.csv".into(),
                "--out".into(),
                s(d).into(),
            ],
            "is a folder".into(),
        ),
        (
            vec![
                "study".into(),
                "missing.obj".into(),
                "--out".into(),
                s(&under).into(),
            ],
            "is not a folder".into(),
        ),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(&needle), "{args:?}: `{err}` lacks `{needle}`");
        assert!(
            !err.contains("baking") && !err.contains("missing.obj"),
            "{err}"
        );
    }
    // A folder without write permission; root writes there anyway, so then nothing is
    // refused and there is nothing to test.
    let ro = d.join("ro");
    std::fs::create_dir(&ro).expect("mkdir");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).expect("chmod");
    if std::fs::write(ro.join("probe"), "").is_err() {
        let out = ro.join("o.ply");
        let args = ["bake", &kitchen, "--per-vertex", s(&out)];
        let o = run(&args);
        let err = stderr(&o);
        assert!(
            err.contains("cannot write in the folder") && !err.contains("baking"),
            "{err}"
        );
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}

#[test]
fn an_output_set_is_written_whole_or_not_at_all() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    // render: the PNG preview's place is a folder.
    let exr = write(d, "r.exr", "old exr");
    std::fs::create_dir(d.join("r.png")).expect("mkdir");
    let args = [
        "render",
        &scene("box.obj"),
        "--out",
        s(&exr),
        "--width",
        "8",
        "--height",
        "8",
    ];
    refused(&args, "the PNG preview");
    // lightmap: the same.
    let lm = write(d, "lm.exr", "old lightmap");
    std::fs::create_dir(d.join("lm.png")).expect("mkdir");
    let args = [
        "bake",
        &scene("box_uv.obj"),
        "--lightmap",
        "16",
        "--out",
        s(&lm),
    ];
    refused(&args, "the PNG preview");
    // per-vertex: the CSV's place is a folder.
    let ply = write(d, "v.ply", "old ply");
    std::fs::create_dir(d.join("v.csv")).expect("mkdir");
    let csv = d.join("v.csv");
    let args = [
        "bake",
        &scene("box.obj"),
        "--per-vertex",
        s(&ply),
        "--csv",
        s(&csv),
    ];
    refused(&args, "is a folder");
    assert_eq!(std::fs::read(&exr).expect("exr"), b"old exr");
    assert_eq!(std::fs::read(&lm).expect("lm"), b"old lightmap");
    assert_eq!(std::fs::read(&ply).expect("ply"), b"old ply");
    assert_eq!(
        names(d),
        ["lm.exr", "lm.png", "r.exr", "r.png", "v.csv", "v.ply"]
    );
}

#[test]
fn a_250_character_output_name_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let points = write(dir.path(), "p.csv", "0.5,0.5,0.5,0,1,0\n");
    let out = dir.path().join(format!("{}.csv", "a".repeat(246)));
    let box_obj = scene("box.obj");
    let mut args = vec!["points", &box_obj, "--input", s(&points), "--out", s(&out)];
    args.extend(FAST);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&out)
            .expect("out")
            .ends_with(",1\n")
    );
    assert_eq!(names(dir.path()).len(), 2);
}

/// Whether this process may give files away (root, or CAP_CHOWN): tried on a file in `dir`.
fn can_chown(dir: &Path) -> bool {
    let probe = write(dir, "probe", "");
    let given = std::os::unix::fs::chown(&probe, Some(1234), None).is_ok();
    std::fs::remove_file(&probe).expect("rm");
    given
}

/// A replaced output keeps the permission bits of the file it replaces (the set-id bits
/// dropped) and, where this process may give it, its owner and group; a new output gets
/// 0666 less the umask.
#[test]
fn a_replaced_output_keeps_its_mode_and_owner() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (exr, png) = (d.join("r.exr"), d.join("r.png"));
    let render = || {
        let args = [
            "render",
            &scene("box.obj"),
            "--out",
            s(&exr),
            "--width",
            "8",
        ];
        ok(&[&args[..], &["--height", "8", "--samples", "1", "-q"]].concat());
    };
    render();
    let fresh = std::fs::metadata(&exr).expect("stat").mode() & 0o7777;
    let plain = write(d, "plain", "");
    assert_eq!(
        fresh,
        std::fs::metadata(&plain).expect("stat").mode() & 0o7777
    );
    let chown = can_chown(d);
    for (path, mode) in [(&exr, 0o600), (&png, 0o4640)] {
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).expect("chmod");
        if chown {
            std::os::unix::fs::chown(path, Some(1234), Some(1235)).expect("chown");
        }
    }
    render();
    for (path, mode) in [(&exr, 0o600), (&png, 0o640)] {
        let meta = std::fs::metadata(path).expect("stat");
        assert_eq!(meta.mode() & 0o7777, mode, "{}", path.display());
        if chown {
            assert_eq!((meta.uid(), meta.gid()), (1234, 1235), "{}", path.display());
        } else {
            println!("owner not checked: this process cannot chown");
        }
    }
}
