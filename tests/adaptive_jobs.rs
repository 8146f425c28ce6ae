//! `--adaptive` through the jobs: render, points and both bakes give the same bytes at any
//! thread count and shard split, carry each item's samples (N) and half-width (E) consistent
//! with the schedule, say what happened on the summary line, and refuse what they cannot do.

use std::path::Path;

use obscurance::estimator::{AdaptiveConfig, AdaptiveSchedule};
use obscurance::jobs::adaptive::schedule_for;
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};

use crate::bake_shards::shards_merge_to_the_single_run;
use crate::util::{ok, ply_vertices, property, run, s, scene, stderr, write};

const TARGET: f32 = 0.05;

/// The schedule a command with `--sampler kind --samples count --adaptive TARGET` runs.
fn schedule(kind: SamplerKind, count: SampleCount) -> AdaptiveSchedule {
    let sampler = SamplerConfig {
        kind,
        count,
        seed: 0,
        cp: CpMode::Point,
    };
    schedule_for(&AdaptiveConfig::new(TARGET).expect("config"), sampler).expect("schedule")
}

/// Every estimate's samples are a round's count, and it stopped early only within the target.
fn check_consistent(schedule: &AdaptiveSchedule, samples: &[f32], half_width: &[f32]) {
    let rounds: Vec<f32> = schedule.round_samples().map(|n| n as f32).collect();
    let max = schedule.max_samples() as f32;
    assert!(!samples.is_empty());
    let mut early = 0;
    for (&n, &e) in samples.iter().zip(half_width) {
        assert!(
            rounds.contains(&n),
            "{n} samples is no round's ({rounds:?})"
        );
        assert!(e > 0.0 && e.is_finite(), "half-width {e}");
        if n < max {
            assert!(e <= TARGET, "stopped at {n} samples with half-width {e}");
            early += 1;
        }
    }
    assert!(
        early > 0,
        "some estimate meets the target before the last round"
    );
}

/// The float channel `name` of an EXR, or `None` where it has none.
fn exr_channel(path: &Path, name: &str) -> Option<Vec<f32>> {
    use exr::prelude::*;
    let image = read_all_flat_layers_from_file(path).expect("valid EXR");
    let layer = &image.layer_data[0];
    let c = layer.channel_data.list.iter().find(|c| c.name == *name)?;
    Some(c.sample_data.values_as_f32().collect())
}

/// Runs `args` with `@` replaced by `dir` at one and two threads into two folders, and checks
/// that every file in `outputs` has the same bytes.
fn same_at_any_thread_count(args: &[&str], outputs: &[&str]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    for threads in ["1", "2"] {
        let d = dir.path().join(threads);
        std::fs::create_dir_all(&d).expect("mkdir");
        let mut a: Vec<String> = args.iter().map(|a| a.replace('@', s(&d))).collect();
        a.extend(["--threads".into(), threads.into()]);
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = ok(&refs);
        assert!(
            stderr(&o).contains("adaptive: mean "),
            "summary line: {}",
            stderr(&o)
        );
    }
    for name in outputs {
        let one = std::fs::read(dir.path().join("1").join(name)).expect("output");
        let two = std::fs::read(dir.path().join("2").join(name)).expect("output");
        assert!(one == two, "{name} differs between 1 and 2 threads");
    }
    dir
}

#[test]
fn adaptive_render_is_thread_independent_and_carries_n_and_e() {
    let box_obj = scene("box.obj");
    let common = [
        "render", &box_obj, "--width", "40", "--height", "30", "--out", "@/r.exr",
    ];
    for (kind, samples) in [("halton", "4x4"), ("stratified", "2x2")] {
        let mut args = common.to_vec();
        args.extend(["--sampler", kind, "--samples", samples]);
        args.extend(["--adaptive", "0.05"]);
        let outputs = ["r.exr", "r.png", "r-samples.png"];
        let dir = same_at_any_thread_count(&args, &outputs);
        let exr = dir.path().join("1/r.exr");
        let n = exr_channel(&exr, "N").expect("channel N");
        let e = exr_channel(&exr, "E").expect("channel E");
        let a = exr_channel(&exr, "A").expect("channel A");
        let covered = |v: &[f32]| -> Vec<f32> {
            v.iter()
                .zip(&a)
                .filter(|(_, a)| **a > 0.0)
                .map(|(v, _)| *v)
                .collect()
        };
        let count = SampleCount::grid(2, 2);
        let schedule = match kind {
            "halton" => schedule(SamplerKind::Halton, SampleCount::grid(4, 4)),
            _ => schedule(SamplerKind::Stratified, count),
        };
        check_consistent(&schedule, &covered(&n), &covered(&e));
        assert!(n.iter().zip(&a).all(|(&n, &a)| a > 0.0 || n == 0.0));
    }
    // Without --adaptive: no N, E or samples PNG.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("r.exr");
    let mut args = common.to_vec();
    args[7] = s(&out);
    ok(&args);
    assert!(exr_channel(&out, "N").is_none() && exr_channel(&out, "E").is_none());
    assert!(!dir.path().join("r-samples.png").exists());
}

#[test]
fn adaptive_points_are_thread_independent_and_carry_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut rows = String::from("x,y,z,nx,ny,nz\n");
    for i in 0..40 {
        let t = f64::from(i) / 40.0;
        rows.push_str(&format!(
            "{},0.001,{},0,1,0\n",
            0.05 + 0.9 * t,
            0.5 - 0.4 * t
        ));
    }
    let input = write(dir.path(), "in.csv", &rows);
    let box_obj = scene("box.obj");
    let args = [
        "points",
        &box_obj,
        "--input",
        s(&input),
        "--out",
        "@/p.csv",
        "--adaptive",
        "0.05",
    ];
    let out = same_at_any_thread_count(&args, &["p.csv"]);
    let text = std::fs::read_to_string(out.path().join("1/p.csv")).expect("read");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("x,y,z,nx,ny,nz,obscurance,samples,half_width")
    );
    let (mut n, mut e) = (Vec::new(), Vec::new());
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 9, "{line}");
        n.push(f[7].parse::<f32>().expect("samples"));
        e.push(f[8].parse::<f32>().expect("half-width"));
    }
    assert_eq!(n.len(), 40);
    let schedule = schedule(SamplerKind::Halton, SampleCount::grid(4, 4));
    check_consistent(&schedule, &n, &e);
}

#[test]
fn adaptive_vertex_bake_is_thread_and_shard_independent() {
    let box_obj = scene("box.obj");
    let args = [
        "bake",
        &box_obj,
        "--per-vertex",
        "@/v.ply",
        "--csv",
        "@/v.csv",
        "--adaptive",
        "0.05",
    ];
    let dir = same_at_any_thread_count(&args, &["v.ply", "v.csv"]);
    let props = ply_vertices(&dir.path().join("1/v.ply"));
    let n = property(&props, "samples");
    let e = property(&props, "half_width");
    let schedule = schedule(SamplerKind::Halton, SampleCount::grid(4, 4));
    check_consistent(&schedule, n, e);
    let csv = std::fs::read_to_string(dir.path().join("1/v.csv")).expect("read");
    assert!(csv.starts_with("vertex,x,y,z,nx,ny,nz,obscurance,samples,half_width\n"));
    // The other geometry that shares the chunk driver: occluders, self-occlusion by object.
    let floor = scene("box_uv.obj");
    for extra in [
        ["--occluders", floor.as_str()],
        ["--self-occlusion", "object"],
    ] {
        let mut with = args.to_vec();
        with.extend(extra);
        let dir = same_at_any_thread_count(&with, &["v.ply", "v.csv"]);
        let props = ply_vertices(&dir.path().join("2/v.ply"));
        check_consistent(
            &schedule,
            property(&props, "samples"),
            property(&props, "half_width"),
        );
    }
    shards_merge_to_the_single_run(
        &[
            "--per-vertex",
            "@/v.ply",
            "--csv",
            "@/v.csv",
            "--adaptive",
            "0.05",
        ],
        &["v.ply", "v.csv"],
        &["--out", "@/v.ply", "--csv", "@/v.csv"],
    );
}

#[test]
fn adaptive_lightmap_is_thread_and_shard_independent() {
    let box_uv = scene("box_uv.obj");
    let args = [
        "bake",
        &box_uv,
        "--lightmap",
        "48",
        "--out",
        "@/l.exr",
        "--adaptive",
        "0.05",
    ];
    let outputs = ["l.exr", "l.png", "l-samples.png"];
    let dir = same_at_any_thread_count(&args, &outputs);
    let exr = dir.path().join("1/l.exr");
    let [n, e, a] = ["N", "E", "A"].map(|c| exr_channel(&exr, c).expect(c));
    let covered = |v: &[f32]| -> Vec<f32> {
        v.iter()
            .zip(&a)
            .filter(|(_, a)| **a > 0.0)
            .map(|(v, _)| *v)
            .collect()
    };
    let schedule = schedule(SamplerKind::Halton, SampleCount::grid(4, 4));
    check_consistent(&schedule, &covered(&n), &covered(&e));
    shards_merge_to_the_single_run(
        &["--lightmap", "48", "--out", "@/l.exr", "--adaptive", "0.05"],
        &outputs,
        &["--out", "@/l.exr"],
    );
}

#[test]
fn adaptive_refusals_name_the_flag() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (box_obj, box_uv) = (scene("box.obj"), scene("box_uv.obj"));
    let exr = dir.path().join("r.exr");
    let render = ["render", &box_obj, "--out", s(&exr), "--width", "8"];
    let cases: [(&[&str], &str); 10] = [
        (
            &["--confidence", "0.9"],
            "--confidence is an adaptive-sampling option",
        ),
        (
            &["--min-samples", "8"],
            "--min-samples is an adaptive-sampling option",
        ),
        (
            &["--max-samples", "64"],
            "--max-samples is an adaptive-sampling option",
        ),
        (&["--adaptive", "0"], "--adaptive 0: must be finite"),
        (&["--adaptive", "-0.1"], "--adaptive -0.1: must be finite"),
        (
            &["--adaptive", "0.1", "--confidence", "1"],
            "--confidence 1: must lie",
        ),
        (
            &["--adaptive", "0.1", "--min-samples", "0"],
            "--min-samples 0:",
        ),
        (
            &[
                "--adaptive",
                "0.1",
                "--min-samples",
                "64",
                "--max-samples",
                "32",
            ],
            "--max-samples 32: must lie between --min-samples (64)",
        ),
        (
            &[
                "--adaptive",
                "0.1",
                "--min-samples",
                "3",
                "--max-samples",
                "3",
            ],
            "--max-samples 3: the sampler takes at least 4",
        ),
        (
            &[
                "--adaptive",
                "0.1",
                "--sampler",
                "systematic",
                "--samples",
                "8x8",
                "--max-samples",
                "128",
            ],
            "--max-samples 128: the sampler takes at least 256",
        ),
    ];
    for (extra, message) in cases {
        let mut args = render.to_vec();
        args.extend(extra);
        let o = run(&args);
        let err = stderr(&o);
        assert!(
            !o.status.success() && err.contains(message),
            "{extra:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!exr.exists());
    }
    let lightmap = dir.path().join("l.exr");
    let bent = dir.path().join("b.exr");
    let ply = dir.path().join("v.ply");
    let bakes: [(Vec<&str>, &str); 3] = [
        (
            vec![
                "--lightmap",
                "16",
                "--out",
                s(&lightmap),
                "--bent-normals",
                s(&bent),
            ],
            "--bent-normals cannot be combined with --adaptive",
        ),
        (
            vec!["--per-vertex", s(&ply), "--from", &box_obj],
            "--from cannot be combined with --adaptive",
        ),
        (
            vec!["--per-vertex", s(&ply), "--max-samples", "2"],
            "--max-samples 2:",
        ),
    ];
    for (extra, message) in bakes {
        let mut args = vec!["bake", &box_uv, "--adaptive", "0.1"];
        args.extend(&extra);
        let o = run(&args);
        assert!(
            !o.status.success() && stderr(&o).contains(message),
            "{extra:?}: {}",
            stderr(&o)
        );
        assert!(!ply.exists() && !lightmap.exists());
    }
    let input = write(dir.path(), "in.csv", "0.5,0.01,0.5,0,1,0\n");
    let out = dir.path().join("p.csv");
    let o = run(&[
        "points",
        &box_obj,
        "--input",
        s(&input),
        "--out",
        s(&out),
        "--min-samples",
        "4",
    ]);
    assert!(stderr(&o).contains("--min-samples is an adaptive-sampling option"));
    // Shards of an adaptive and a fixed bake do not merge.
    let shard = |k: &str, adaptive: bool| {
        let mut args = vec![
            "bake",
            &box_obj,
            "--per-vertex",
            s(&ply),
            "--shard",
            k,
            "-q",
        ];
        if adaptive {
            args.extend(["--adaptive", "0.1"]);
        }
        ok(&args);
        format!("{}.shard-{}-of-2", s(&ply), &k[..1])
    };
    let (a, b) = (shard("0/2", true), shard("1/2", false));
    let merged = dir.path().join("m.ply");
    let o = run(&["merge", &a, &b, "--out", s(&merged)]);
    assert!(
        !o.status.success() && stderr(&o).contains("differs"),
        "{}",
        stderr(&o)
    );
    assert!(!merged.exists());
}
