//! The command line: outputs, determinism across thread counts, and bad input.

use std::path::Path;

use crate::util::{read_exr, run, s, scene, stderr, write};

#[test]
fn render_writes_an_exr_and_a_preview_for_every_sampler() {
    let dir = tempfile::tempdir().expect("tempdir");
    for sampler in ["random", "halton", "systematic", "stratified", "sobol"] {
        let out = dir.path().join(format!("{sampler}.exr"));
        let o = run(&[
            "render",
            &scene("box.obj"),
            "--out",
            out.to_str().expect("path"),
            "--width",
            "48",
            "--height",
            "36",
            "--sampler",
            sampler,
            "--threads",
            "2",
        ]);
        assert!(o.status.success(), "{sampler}: {}", stderr(&o));
        let (w, h, y, a) = read_exr(&out);
        assert_eq!((w, h), (48, 36));
        // The camera is inside the closed box: every pixel sees a surface.
        assert!(a.iter().all(|&a| a == 1.0), "{sampler}");
        assert!(y.iter().all(|&y| (0.0..=1.0).contains(&y)), "{sampler}");
        let mean = y.iter().sum::<f32>() / y.len() as f32;
        let min = y.iter().copied().fold(1.0, f32::min);
        assert!(
            mean > 0.5 && mean < 0.99 && min < 0.8,
            "{sampler}: mean {mean}, min {min}"
        );
        let png = std::fs::read(out.with_extension("png")).expect("preview");
        assert_eq!(&png[1..4], b"PNG");
    }
}

#[test]
fn background_has_zero_coverage_and_no_preview_means_no_png() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("outside.exr");
    // Looking at the closed box from outside, with the box filling only part of the view.
    let o = run(&[
        "render",
        &scene("box.obj"),
        "--out",
        out.to_str().expect("path"),
        "--width",
        "40",
        "--height",
        "30",
        "--eye",
        "0.5,0.5,6",
        "--look-at",
        "0.5,0.5,0.5",
        "--fov",
        "30",
        "--no-preview",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.with_extension("png").exists());
    let (_, _, y, a) = read_exr(&out);
    let covered = a.iter().filter(|&&a| a == 1.0).count();
    assert!(covered > 0 && covered < a.len(), "{covered}");
    for (y, a) in y.iter().zip(&a) {
        assert!(*a == 0.0 || *a == 1.0);
        if *a == 0.0 {
            assert_eq!(*y, 0.0);
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_whatever_the_thread_count() {
    let dir = tempfile::tempdir().expect("tempdir");
    let box_obj = scene("box.obj");
    for sampler in ["halton", "stratified", "sobol"] {
        let mut outputs = Vec::new();
        for threads in ["1", "2", "3"] {
            let out = dir.path().join(format!("{sampler}-{threads}.exr"));
            // Tall enough for many EXR blocks, whose order must not depend on the compressor's
            // threads.
            let o = run(&[
                "render",
                &box_obj,
                "--out",
                out.to_str().expect("path"),
                "--width",
                "37",
                "--height",
                "290",
                "--sampler",
                sampler,
                "--seed",
                "5",
                "--threads",
                threads,
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            outputs.push(std::fs::read(&out).expect("exr"));
        }
        assert!(outputs.windows(2).all(|w| w[0] == w[1]), "{sampler}");
    }
    // A different seed changes the image.
    let out = dir.path().join("seed6.exr");
    let o = run(&[
        "render",
        &box_obj,
        "--out",
        out.to_str().expect("path"),
        "--width",
        "37",
        "--height",
        "290",
        "--sampler",
        "stratified",
        "--seed",
        "6",
    ]);
    assert!(o.status.success());
    assert_ne!(
        std::fs::read(&out).expect("exr"),
        std::fs::read(dir.path().join("stratified-1.exr")).expect("exr")
    );
}

#[test]
fn points_keep_input_order_and_match_across_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut text = String::from("# a comment\nx,y,z,nx,ny,nz\n");
    for i in 0..600 {
        let t = i as f32 / 600.0;
        // Points on the floor (normal up) and on the back wall (normal +z).
        if i % 2 == 0 {
            text.push_str(&format!("{},0,{},0,1,0\n", 0.05 + 0.9 * t, 0.1 + 0.8 * t));
        } else {
            text.push_str(&format!("{},{},0,0,0,2\n", 0.1 + 0.8 * t, 0.05 + 0.9 * t));
        }
    }
    let input = write(dir.path(), "in.csv", &text);
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("out{threads}.csv"));
        let o = run(&[
            "points",
            &scene("box.obj"),
            "--input",
            input.to_str().expect("path"),
            "--output",
            out.to_str().expect("path"),
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push(std::fs::read_to_string(&out).expect("csv"));
    }
    assert_eq!(outputs[0], outputs[1]);
    let lines: Vec<&str> = outputs[0].lines().collect();
    assert_eq!(lines[0], "x,y,z,nx,ny,nz,obscurance");
    assert_eq!(lines.len(), 601);
    let data: Vec<&str> = text.lines().skip(2).collect();
    for (row, input) in lines[1..].iter().zip(data) {
        let (prefix, value) = row.rsplit_once(',').expect("7 columns");
        assert_eq!(prefix, input);
        let v: f32 = value.parse().expect("number");
        assert!((0.0..=1.0).contains(&v));
        assert_eq!(v.to_string(), value, "shortest round-trip form");
    }
}

#[test]
fn info_reports_the_scene_and_backend() {
    let o = run(&["info", &scene("box.obj"), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["triangles"], 9792);
    assert_eq!(v["skipped_degenerate"], 0);
    assert_eq!(v["default_dmax"], 0.5);
    assert_eq!(v["asset"]["format"], "obj");
    assert_eq!(v["asset"]["uv_sets"], 0);
    assert_eq!(v["asset"]["lines_ignored"], 0);
    // A build of 9792 triangles takes measurable time: a zero would mean it was not timed.
    assert!(v["backend"]["build_secs"].as_f64().expect("secs") > 0.0);
    let o = run(&["info", &scene("box.obj")]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("triangles           9792"), "{text}");
    assert!(text.contains("format              OBJ"), "{text}");
}

/// Runs a failing command and checks: the exit code, one line on stderr containing
/// `needle`, and no file left in `dir` beyond `keep`.
fn assert_fails(args: &[&str], code: i32, needle: &str, dir: &Path, keep: usize) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    if code == 1 {
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
        // Each cause once: no part of the `a: b: c` chain repeats the one before it.
        let parts: Vec<&str> = err.trim_end().split(": ").collect();
        assert!(
            parts.windows(2).all(|w| w[0] != w[1]),
            "{args:?}: a cause is printed twice: {err:?}"
        );
    }
    let left = std::fs::read_dir(dir).expect("ls").count();
    assert_eq!(left, keep, "{args:?} left files behind");
}

/// A lightmap option given to a per-vertex bake, or --csv to a lightmap bake, is refused
/// naming the flag, where it used to be ignored with exit 0.
#[test]
fn options_of_the_other_kind_of_bake_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let ply = d.join("a.ply");
    let exr = d.join("a.exr");
    let box_uv = scene("box_uv.obj");
    let vertex = ["bake", &box_uv, "--per-vertex", s(&ply)];
    for (extra, flag) in [
        (vec!["--out", s(&exr)], "--out"),
        (vec!["--padding", "3"], "--padding"),
        (vec!["--supersample", "2"], "--supersample"),
        (vec!["--skip-degenerate-uvs"], "--skip-degenerate-uvs"),
        (vec!["--no-preview"], "--no-preview"),
    ] {
        let args: Vec<&str> = vertex.iter().copied().chain(extra).collect();
        assert_fails(&args, 1, &format!("{flag} is a lightmap option"), d, 0);
    }
    let csv = d.join("a.csv");
    let args = [
        "bake",
        &box_uv,
        "--lightmap",
        "16",
        "--out",
        s(&exr),
        "--csv",
        s(&csv),
    ];
    assert_fails(&args, 1, "--csv is a per-vertex option", d, 0);
}

#[test]
fn bad_input_fails_with_one_clear_line_and_no_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let write = |name: &str, text: &str| s(&write(d, name, text)).to_owned();
    let malformed = write("malformed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n");
    let empty = write("empty.obj", "v 0 0 0\nv 1 0 0\n");
    let nan = write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n");
    let flat = write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let points = write("points.csv", "1,2,3,0,0,1\n1,2,3,0,0\n");
    let zero = write("zero.csv", "x,y,z,nx,ny,nz\n1,2,3,0,0,1\n1,2,3,0,0,0\n");
    let files = 6;
    let out = d.join("out.exr");
    let out = out.to_str().expect("path");
    let box_obj = scene("box.obj");
    let box_obj = box_obj.as_str();
    let render = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["render", box_obj, "--out", out]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for flag in ["--width", "--height"] {
            if !extra.contains(&flag) {
                v.extend([flag.to_string(), "8".to_string()]);
            }
        }
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let cases: Vec<(Vec<String>, i32, &str)> = vec![
        (
            vec![
                "render".into(),
                d.join("missing.obj").display().to_string(),
                "--out".into(),
                out.into(),
            ],
            1,
            "missing.obj: No such file",
        ),
        (
            vec!["info".into(), malformed.clone()],
            1,
            "malformed.obj:3: malformed OBJ",
        ),
        (
            vec!["info".into(), empty.clone()],
            1,
            "empty.obj: no usable triangles",
        ),
        (
            vec!["info".into(), nan.clone()],
            1,
            "nan.obj:3: vertex coordinate is not a finite number",
        ),
        (
            vec!["info".into(), flat.clone()],
            1,
            "no usable triangles (1 degenerate skipped)",
        ),
        (render(&["--samples", "0"]), 2, "must be at least 1"),
        (render(&["--samples", "5000x5000"]), 2, "the most allowed"),
        (
            render(&["--sampler", "systematic", "--samples", "12"]),
            1,
            "not a perfect square",
        ),
        (
            render(&["--dmax", "0"]),
            1,
            "--dmax 0: must be finite and greater than 0",
        ),
        (render(&["--dmax", "-1"]), 1, "--dmax -1"),
        (render(&["--dmax", "nan"]), 1, "--dmax NaN"),
        (render(&["--dmax", "inf"]), 1, "--dmax inf"),
        (render(&["--sampler", "sobolx"]), 2, "unknown sampler"),
        (render(&["--rho", "cubic"]), 2, "unknown rho"),
        (
            render(&["--threads", "0"]),
            1,
            "--threads 0: must be between 1 and",
        ),
        // Past 4 threads per core: refused at once instead of starting them (a count near
        // 2^32 hung, thousands panicked).
        (
            render(&["--threads", "10000"]),
            1,
            "--threads 10000: must be between 1",
        ),
        (
            render(&["--threads", "4294967296"]),
            1,
            "--threads 4294967296",
        ),
        (render(&["--height", "0"]), 1, "--height 0"),
        (render(&["--width", "40000"]), 1, "--width 40000"),
        (
            render(&["--eye", "0.5,0.3,0.2", "--look-at", "0.5,0.3,0.2"]),
            1,
            "must differ",
        ),
        (
            vec![
                "render".into(),
                box_obj.into(),
                "--out".into(),
                d.join("no/dir/x.exr").display().to_string(),
                "--width".into(),
                "8".into(),
                "--height".into(),
                "8".into(),
            ],
            1,
            "x.exr: the folder",
        ),
        (
            vec![
                "points".into(),
                box_obj.into(),
                "--input".into(),
                points.clone(),
                "--output".into(),
                d.join("o.csv").display().to_string(),
            ],
            1,
            "points.csv:2: expected 6 fields",
        ),
        (
            vec![
                "points".into(),
                box_obj.into(),
                "--input".into(),
                zero.clone(),
                "--output".into(),
                d.join("o.csv").display().to_string(),
            ],
            1,
            "zero.csv:3: the normal is zero",
        ),
    ];
    for (args, code, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_fails(&args, code, needle, d, files);
    }
}
