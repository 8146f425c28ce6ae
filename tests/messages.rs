//! Inputs that were silent or unclear: each now gives one line naming the file, line, key or
//! flag, or is accepted as documented.

use std::path::Path;
use std::process::{Command, Output};

use crate::util::{BIN, last_column, ok, read_exr, run, s, scene, stderr, write};

/// Runs `args`, expects exit 1 with one line on stderr containing `needle`, and returns it.
fn fails(args: &[&str], needle: &str) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    err
}

/// `v` as arguments.
fn args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Copies `scenes/NAME` into `dir` under `to` and returns the copy's path.
fn copy_scene(dir: &Path, name: &str, to: &str) -> String {
    let dest = dir.join(to);
    std::fs::copy(scene(name), &dest).expect("copy");
    s(&dest).to_owned()
}

#[test]
fn points_files_with_other_separators_a_bom_or_huge_normals() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let box_obj = scene("box.obj");
    let out = d.join("o.csv");
    let points = |input: &Path| -> Vec<String> {
        ["points", &box_obj, "--input", s(input), "--out", s(&out)]
            .map(str::to_owned)
            .to_vec()
    };
    // One row separated by `;` or tabs was taken for a header: 0 points, exit 0.
    for (name, text, needle) in [
        ("semi.csv", "0.5,0.3,0.5,0,1,0\n", ""),
        (
            "semi.csv",
            "0.5;0.3;0.5;0;1;0\n",
            "semi.csv:1: fields separated by `;`",
        ),
        (
            "tab.csv",
            "0.5\t0.3\t0.5\t0\t1\t0\n",
            "tab.csv:1: fields separated by tabs",
        ),
        ("head.csv", "x,y,z,nx,ny,nz\n", "head.csv: no rows"),
    ] {
        let input = write(d, name, text);
        if needle.is_empty() {
            ok(&args(&points(&input)));
        } else {
            let _ = std::fs::remove_file(&out);
            fails(&args(&points(&input)), needle);
            assert!(!out.exists(), "{name}: no output");
        }
    }
    // A byte-order mark before the first row, and a normal whose squared length overflows
    // f32: the same value as the plain row with the unit normal.
    let plain = write(d, "plain.csv", "0.5,0.3,0.5,0,1,0\n0.2,0.1,0.4,1,0,0\n");
    ok(&args(&points(&plain)));
    let want = last_column(&out);
    let odd = write(
        d,
        "odd.csv",
        "\u{feff}0.5,0.3,0.5,0,1e30,0\n0.2,0.1,0.4,1e-30,0,0\n",
    );
    ok(&args(&points(&odd)));
    assert_eq!(last_column(&out), want);
    let zero = write(d, "zero.csv", "0.5,0.3,0.5,0,0,0\n");
    fails(&args(&points(&zero)), "zero.csv:1: the normal is zero");
}

#[test]
fn far_cameras_are_accepted_and_overflow_is_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("r.exr");
    let box_obj = scene("box.obj");
    let render = |eye: &str, look_at: &str| -> Output {
        let args = [
            "render",
            &box_obj,
            "--out",
            s(&out),
            "--width",
            "4",
            "--height",
            "4",
        ];
        Command::new(BIN)
            .args(args)
            .args(["--eye", eye, "--look-at", look_at, "--samples", "1"])
            .output()
            .expect("runs")
    };
    // |look_at − eye|² overflows f32 but the direction is well defined.
    let o = render("1e30,0.5,0.5", "0.5,0.5,0.5");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = render("0.5,0.5,0.5", "0.5,0.5,0.5");
    assert!(stderr(&o).contains("camera: eye and look_at must differ"));
    let o = render("3e38,0,0", "-3e38,0,0");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("their difference overflows"), "{err}");
}

#[test]
fn sidecar_errors_name_the_file_line_and_key() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let obj = copy_scene(d, "box.obj", "s.obj");
    let out = d.join("r.exr");
    let render = ["render", &obj, "--out", s(&out)];
    for (toml, needle) in [
        (
            "dmax = -1\n",
            "s.toml:1: dmax = -1: must be finite and greater than 0",
        ),
        (
            "dmax = 0.5\n[image]\nwidth = 0\nheight = 8\n",
            "s.toml:3: image.width = 0: must be between 1 and 32768",
        ),
        (
            "[camera]\neye = [0, 1, 2]\n\nfov = 200.0\n",
            "s.toml:4: camera.fov = 200: must be in (0, 180) degrees",
        ),
        (
            "[camera]\neye = [1, 1, 1]\nlook_at = [1, 1, 1]\n",
            "s.toml:3: camera: eye and look_at must differ",
        ),
        (
            "[camera]\nup = [0, 0, 0]\n",
            "s.toml:2: camera.up: must not be zero",
        ),
    ] {
        write(d, "s.toml", toml);
        let err = fails(&render, needle);
        assert!(!err.contains("--"), "names a flag: {err}");
        assert!(!out.exists());
    }
    // A directory where the sidecar goes was skipped silently.
    std::fs::remove_file(d.join("s.toml")).expect("rm");
    std::fs::create_dir(d.join("s.toml")).expect("mkdir");
    fails(
        &["info", &obj],
        "s.toml: a directory where the scene's TOML sidecar",
    );
}

/// The sidecar is found by name, not given: it may be a link to a file the user cannot read
/// otherwise. Its errors name the sidecar, the line and the key or problem, and quote none of
/// its text (the toml crate's messages quote keys and values, its `Display` the line).
#[test]
fn sidecar_errors_quote_none_of_its_text() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let obj = copy_scene(d, "box.obj", "s.obj");
    let secret = d.join("secret");
    std::os::unix::fs::symlink(&secret, d.join("s.toml")).expect("link");
    for (text, needle) in [
        (
            "root:$6$SECRET:19000:0:99999:7:::\n",
            "s.toml:1: not valid TOML (column 34)",
        ),
        (
            "\n\nSECRET = 1\n",
            "s.toml:3: unknown key (the sidecar's keys are dmax, camera, image)",
        ),
        ("[SECRET]\nx = 1\n", "s.toml:1: unknown key"),
        (
            "[camera]\nSECRET = 1\n",
            "s.toml:2: unknown key (in [camera] the keys are eye, look_at, up, fov)",
        ),
        ("dmax = \"SECRET\"\n", "s.toml:1: dmax: must be a number"),
        (
            "[camera]\neye = [1, 2, \"SECRET\"]\n",
            "s.toml:2: camera.eye: must be an array of 3 numbers",
        ),
        (
            "[image]\nwidth = \"SECRET\"\n",
            "s.toml:2: image.width: must be a whole number between 1 and 32768",
        ),
        (
            "[image]\nheight = -5\n",
            "s.toml:2: image.height = -5: must be between 1 and 32768",
        ),
        ("camera = \"SECRET\"\n", "s.toml:1: camera: must be a table"),
        (
            "dmax = 1\nSECRET = \"SECRET\"\ndmax = 2\n",
            "s.toml:3: not valid TOML",
        ),
    ] {
        std::fs::write(&secret, text).expect("write");
        let err = fails(&["info", &obj], needle);
        assert!(!err.contains("SECRET"), "{text:?}: {err}");
    }
}

#[test]
fn a_camera_with_only_some_keys_takes_the_rest_from_the_default() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let with = copy_scene(d, "box.obj", "with.obj");
    let without = copy_scene(d, "box.obj", "without.obj");
    write(
        d,
        "with.toml",
        "[camera]\nfov = 30.0\n[image]\nwidth = 12\n",
    );
    let (a, b) = (d.join("a.exr"), d.join("b.exr"));
    ok(&["render", &with, "--out", s(&a), "--height", "8"]);
    let flags = ["--fov", "30", "--width", "12", "--height", "8"];
    let mut args = vec!["render", without.as_str(), "--out", s(&b)];
    args.extend(flags);
    ok(&args);
    let (wa, ha, ya, _) = read_exr(&a);
    let (wb, hb, yb, _) = read_exr(&b);
    assert_eq!((wa, ha), (12, 8));
    assert_eq!((wa, ha, ya), (wb, hb, yb));
}

/// Runs the binary in `cwd` with `args` and checks that it succeeded.
fn ok_in(cwd: &Path, args: &[&str]) -> Output {
    let o = Command::new(BIN)
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

#[test]
fn merges_name_the_parameter_that_differs_and_resolve_the_mesh_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    copy_scene(d, "box.obj", "x.obj");
    let sub = d.join("sub");
    std::fs::create_dir(&sub).expect("mkdir");
    let bake = |mesh: &str, k: u32, extra: &[&str]| {
        let shard = format!("{k}/2");
        let mut args = vec!["bake", mesh, "--per-vertex", "v.ply", "--shard", &shard];
        args.extend(["--samples", "4", "-q"]);
        args.extend(extra);
        ok_in(&sub, &args);
    };
    let parts = ["v.ply.shard-0-of-2", "v.ply.shard-1-of-2"];
    // The same mesh spelled two ways from the same folder: one file, merged.
    bake("./../x.obj", 0, &[]);
    bake("../x.obj", 1, &[]);
    ok_in(&sub, &["merge", parts[0], parts[1], "--out", "m.ply", "-q"]);
    ok_in(
        &sub,
        &[
            "bake",
            "./../x.obj",
            "--per-vertex",
            "one.ply",
            "--samples",
            "4",
            "-q",
        ],
    );
    let read = |name: &str| std::fs::read(sub.join(name)).expect("read");
    assert_eq!(read("m.ply"), read("one.ply"));
    // From another folder the recorded paths name no file: refused with the way out.
    let shard = |k: usize| s(&sub.join(parts[k])).to_owned();
    let out = s(&d.join("m2.ply")).to_owned();
    let merge = ["merge", &shard(0), &shard(1), "--out", &out];
    fails(
        &merge,
        "which is not the same file here; if both are the mesh, give it with --mesh",
    );
    let mesh = s(&d.join("x.obj")).to_owned();
    let mut with_mesh = merge.to_vec();
    with_mesh.extend(["--mesh", &mesh, "-q"]);
    ok(&with_mesh);
    // Parts baked with and without --robust (Embree's flag, recorded only where it is on).
    if cfg!(feature = "embree") {
        bake("../x.obj", 0, &["--robust", "--backend", "embree"]);
        bake("../x.obj", 1, &["--backend", "embree"]);
        let merge = ["merge", &shard(0), &shard(1), "--out", &out];
        fails(&merge, "v.ply.shard-1-of-2: robust differs from");
        fails(&merge, "'s (not set vs true)");
    }
}
