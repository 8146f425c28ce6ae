//! `obscurance bake --shard` and `merge` (the bytes of one run, refusals), determinism across
//! threads, bad meshes and flags, and Ctrl-C.

use std::path::Path;
use std::process::Command;

use crate::util::{BIN, ok, run, s, scene, stderr, write};

/// Bakes `kind_args` once whole and once as 3 shards (with different thread counts), merges,
/// and checks the outputs are byte for byte the same.
pub(crate) fn shards_merge_to_the_single_run(
    kind_args: &[&str],
    outputs: &[&str],
    merge_args: &[&str],
) {
    let dir = tempfile::tempdir().expect("tempdir");
    let whole = dir.path().join("whole");
    let parts = dir.path().join("parts");
    std::fs::create_dir_all(&whole).expect("mkdir");
    std::fs::create_dir_all(&parts).expect("mkdir");
    let mesh = scene("box_uv.obj");
    let with = |d: &Path, extra: &[&str], threads: &str| {
        let mut args = vec!["bake".to_owned(), mesh.clone(), "--quiet".into()];
        let mut kind = kind_args.iter();
        while let Some(a) = kind.next() {
            if *a == "--csv" && !extra.is_empty() {
                kind.next(); // a shard writes no CSV: merge does
                continue;
            }
            args.push(a.replace("@", s(d)));
        }
        args.extend(["--threads", threads, "--samples", "8"].map(String::from));
        args.extend(extra.iter().map(|a| a.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = ok(&refs);
        assert_eq!(stderr(&o), "", "--quiet prints nothing");
    };
    with(&whole, &[], "2");
    for k in 0..3 {
        with(
            &parts,
            &["--shard", &format!("{k}/3")],
            if k == 1 { "1" } else { "2" },
        );
    }
    let mut shards: Vec<String> = std::fs::read_dir(&parts)
        .expect("ls")
        .map(|e| s(&e.expect("entry").path()).to_owned())
        .collect();
    shards.sort();
    assert_eq!(shards.len(), 3, "{shards:?}");
    let merged = dir.path().join("merged");
    std::fs::create_dir_all(&merged).expect("mkdir");
    let mut args: Vec<String> = vec!["merge".into(), shards[2].clone(), shards[0].clone()];
    args.push(shards[1].clone());
    args.extend(merge_args.iter().map(|a| a.replace("@", s(&merged))));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&refs);
    for name in outputs {
        if name.ends_with(".glb") {
            crate::util::validate_gltf(&merged.join(name));
        }
        let a = std::fs::read(whole.join(name)).expect("single-run output");
        let b = std::fs::read(merged.join(name)).expect("merged output");
        assert!(
            a == b,
            "{name} differs between the single run and the merge"
        );
    }
    // A missing part, or a part with other settings, is refused.
    let o = run(&[
        "merge",
        &shards[0],
        &shards[1],
        "--out",
        s(&merged.join(outputs[0])),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("shard 2 of 3 is missing"),
        "{}",
        stderr(&o)
    );
    let other = dir.path().join("other");
    std::fs::create_dir_all(&other).expect("mkdir");
    with(&other, &["--shard", "2/3", "--seed", "9"], "2");
    let odd = std::fs::read_dir(&other)
        .expect("ls")
        .next()
        .expect("one")
        .expect("entry");
    let o = run(&[
        "merge",
        &shards[0],
        &shards[1],
        s(&odd.path()),
        "--out",
        s(&other.join(outputs[0])),
    ]);
    assert!(stderr(&o).contains("seed differs"), "{}", stderr(&o));
    assert!(!other.join(outputs[0]).exists());
}

#[test]
fn vertex_shards_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &["--per-vertex", "@/v.ply", "--csv", "@/v.csv"],
        &["v.ply", "v.csv"],
        &["--out", "@/v.ply", "--csv", "@/v.csv"],
    );
}

#[test]
fn lightmap_shards_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &[
            "--lightmap",
            "48",
            "--out",
            "@/lm.exr",
            "--supersample",
            "2",
        ],
        &["lm.exr", "lm.png"],
        &["--out", "@/lm.exr"],
    );
}

#[test]
fn outputs_do_not_depend_on_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.exr"));
        let ply = dir.path().join(format!("t{threads}.ply"));
        let common = ["--threads", threads, "--samples", "8", "--quiet"];
        ok(&[
            &[
                "bake",
                &scene("box_uv.obj"),
                "--lightmap",
                "32",
                "--out",
                s(&out),
            ],
            &common[..],
        ]
        .concat());
        ok(&[
            &["bake", &scene("box.obj"), "--per-vertex", s(&ply)],
            &common[..],
        ]
        .concat());
        bytes.push((
            std::fs::read(&out).expect("exr"),
            std::fs::read(&ply).expect("ply"),
        ));
    }
    assert!(bytes[0] == bytes[1]);
}

#[test]
fn bad_meshes_and_flags_give_one_clear_line_and_no_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o.exr");
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases = [
        (
            "nouv.obj",
            format!("{tri}f 1 2 3\n"),
            "has no texture coordinates",
        ),
        (
            "flat.obj",
            format!("{tri}vt 0 0\nvt 0.5 0.5\nvt 1 1\nf 1/1 2/2 3/3\n"),
            "degenerate texture coordinates",
        ),
        (
            "nan.obj",
            format!("{tri}vt 0 0\nvt nan 0\nvt 1 1\nf 1/1 2/2 3/3\n"),
            ":5: texture coordinate is not a finite number",
        ),
        (
            "nanv.obj",
            "v 0 0 0\nv NaN 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n".to_owned(),
            ":2: vertex coordinate",
        ),
    ];
    for (name, text, message) in cases {
        let mesh = write(dir.path(), name, &text);
        let o = run(&["bake", s(&mesh), "--lightmap", "8", "--out", s(&out)]);
        assert_eq!(o.status.code(), Some(1), "{name}");
        let err = stderr(&o);
        assert!(err.contains(message) && err.contains(name), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let ply = dir.path().join("o.ply");
    let o = run(&[
        "bake",
        &scene("box.obj"),
        "--per-vertex",
        s(&ply),
        "--shard",
        "3/3",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = run(&["bake", &scene("box.obj"), "--per-vertex", s(&out)]);
    assert!(
        stderr(&o).contains("must be a .ply or .glb file"),
        "{}",
        stderr(&o)
    );
    // Checked before the mesh is read: the bad output is named, not the missing mesh.
    let missing = dir.path().join("missing.obj");
    let o = run(&["bake", s(&missing), "--per-vertex", s(&out)]);
    assert!(
        stderr(&o).contains("must be a .ply or .glb file"),
        "{}",
        stderr(&o)
    );
    let csv = dir.path().join("o.csv");
    let args = [
        "bake",
        &scene("box.obj"),
        "--per-vertex",
        s(&ply),
        "--csv",
        s(&csv),
    ];
    let o = run(&[&args[..], &["--shard", "0/2"]].concat());
    assert!(
        stderr(&o).contains("give --csv to `obscurance merge`"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "merge",
        s(&write(dir.path(), "junk", "junk")),
        "--out",
        s(&ply),
    ]);
    assert!(
        stderr(&o).contains("junk: not an obscurance shard file"),
        "{}",
        stderr(&o)
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("ls")
        .map(|e| e.expect("e").file_name())
        .collect();
    assert_eq!(names.len(), 5, "only the inputs remain: {names:?}");
}

#[test]
fn a_bake_says_when_its_work_starts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ply = dir.path().join("o.ply");
    let mesh = scene("box_uv.obj");
    let args = ["bake", &mesh, "--per-vertex", s(&ply), "--samples", "1"];
    let first_line = |extra: &[&str]| {
        let err = stderr(&ok(&[&args[..], extra].concat()));
        err.lines().next().unwrap_or_default().to_owned()
    };
    let line = first_line(&[]);
    assert!(line.starts_with("baking ") && line.ends_with(&format!(" vertices of {mesh}")));
    let line = first_line(&["--shard", "1/3"]);
    assert!(
        line.ends_with(&format!(" vertices of {mesh} (shard 1/3)")),
        "{line}"
    );
}

#[test]
fn ctrl_c_stops_the_bake_and_leaves_nothing() {
    use std::io::{BufRead, BufReader, Read};
    let dir = tempfile::tempdir().expect("tempdir");
    let ply = dir.path().join("big.ply");
    // 65536 samples per vertex on one thread: the bake runs for minutes unless stopped.
    let mut child = Command::new(BIN)
        .args([
            "bake",
            &scene("box.obj"),
            "--per-vertex",
            s(&ply),
            "--threads",
            "1",
        ])
        .args(["--samples", "65536", "--sampler", "random"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawns");
    // The bake's start line comes once the work begins (the signal handler is set before the
    // mesh is read).
    let mut err = BufReader::new(child.stderr.take().expect("stderr"));
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        let read = err.read_line(&mut line).expect("reads stderr");
        seen.push_str(&line);
        assert!(read > 0, "the bake ended before it started: {seen}");
        if line.starts_with("baking ") {
            break;
        }
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(kill.expect("kill runs").success());
    err.read_to_string(&mut seen).expect("reads stderr");
    let status = child.wait().expect("waits");
    assert_eq!(status.code(), Some(130), "{seen}");
    assert!(seen.contains("interrupted by SIGINT"), "{seen}");
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("ls").count(),
        0,
        "no output, no temp file"
    );
}
