//! The direction options and bent normals on the command line: refusals in one line naming
//! the flag, provenance only away from the defaults, and bent-normal lightmaps (channels,
//! unit vectors, shards merging to the bytes of one run).

use std::path::Path;

use crate::bake_shards::shards_merge_to_the_single_run;
use crate::util::{ok, run, s, scene, stderr};

/// Runs `args`, expects exit 1 with one line on stderr equal to `error: {want}`.
fn fails_with(args: &[&str], want: &str) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    assert_eq!(err.trim_end(), format!("error: {want}"), "{args:?}");
}

/// The `obscurance` provenance text of an EXR (an uncompressed header attribute).
fn exr_has(path: &Path, needle: &str) -> bool {
    let bytes = std::fs::read(path).expect("exr");
    bytes.windows(needle.len()).any(|w| w == needle.as_bytes())
}

#[test]
fn bad_direction_options_are_refused_in_one_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("r.exr");
    let base = [
        "render",
        &scene("box.obj"),
        "--out",
        s(&out),
        "--width",
        "8",
        "--height",
        "8",
        "--dmax",
        "1",
    ];
    let with = |extra: &[&'static str]| -> Vec<String> {
        base.iter().chain(extra).map(|a| a.to_string()).collect()
    };
    for (extra, want) in [
        (
            &["--spread", "0"][..],
            "--spread 0: must be in (0, 90] degrees",
        ),
        (
            &["--spread", "91"],
            "--spread 91: must be in (0, 90] degrees",
        ),
        (
            &["--spread", "nan"],
            "--spread NaN: must be in (0, 90] degrees",
        ),
        (
            &["--min-distance", "-0.5"],
            "--min-distance -0.5: must be finite, at least 0 and less than dmax (1)",
        ),
        (
            &["--min-distance", "1"],
            "--min-distance 1: must be finite, at least 0 and less than dmax (1)",
        ),
        (
            &["--min-distance", "inf"],
            "--min-distance inf: must be finite, at least 0 and less than dmax (1)",
        ),
        (
            &["--weight", "none", "--distribution", "cosine"],
            "--weight none needs --distribution uniform (cosine-distributed directions weighted by 1/cos θ have unbounded variance)",
        ),
    ] {
        let args = with(extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&refs, want);
        assert!(!out.exists(), "{extra:?}: no partial output");
    }
}

#[test]
fn direction_options_are_recorded_only_away_from_their_defaults() {
    let dir = tempfile::tempdir().expect("tempdir");
    let render = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "render",
            &scene("box.obj"),
            "--width",
            "16",
            "--height",
            "16",
            "--out",
            s(&out),
            "--no-preview",
        ]
        .into_iter()
        .map(str::to_owned)
        .collect::<Vec<String>>();
        args.extend(extra.iter().map(|a| a.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(&refs);
        out
    };
    let plain = render("plain.exr", &[]);
    let same = render(
        "same.exr",
        &[
            "--distribution",
            "cosine",
            "--weight",
            "cosine",
            "--spread",
            "90",
            "--min-distance",
            "0",
        ],
    );
    assert_eq!(
        std::fs::read(&plain).expect("a"),
        std::fs::read(&same).expect("b")
    );
    for key in ["distribution=", "weight=", "spread=", "min_distance="] {
        assert!(!exr_has(&plain, key), "{key} recorded at its default");
    }
    let other = render(
        "other.exr",
        &[
            "--weight",
            "none",
            "--spread",
            "45",
            "--min-distance",
            "0.01",
        ],
    );
    for key in [
        "distribution=uniform",
        "weight=none",
        "spread=45",
        "min_distance=0.01",
    ] {
        assert!(exr_has(&other, key), "{key} not recorded");
    }
    let (_, _, a, _) = crate::util::read_exr(&plain);
    let (_, _, b, _) = crate::util::read_exr(&other);
    assert_ne!(a, b, "the options change the values");
}

#[test]
fn bent_normal_lightmaps_are_unit_vectors_with_the_lightmaps_coverage() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().expect("tempdir");
    let (lm, bent) = (dir.path().join("lm.exr"), dir.path().join("bent.exr"));
    let mesh = scene("box_uv.obj");
    let args = [
        "bake",
        &mesh,
        "--quiet",
        "--lightmap",
        "32",
        "--out",
        s(&lm),
        "--bent-normals",
        s(&bent),
        "--samples",
        "16",
    ];
    ok(&args);
    let image = read_all_flat_layers_from_file(&bent).expect("valid EXR");
    let layer = &image.layer_data[0];
    let channel = |name: &str| -> Vec<f32> {
        let c = layer.channel_data.list.iter().find(|c| c.name == *name);
        let c = c.unwrap_or_else(|| panic!("channel {name}"));
        c.sample_data.values_as_f32().collect()
    };
    let (r, g, b, a) = (channel("R"), channel("G"), channel("B"), channel("A"));
    let (_, _, _, lm_a) = crate::util::read_exr(&lm);
    assert_eq!(a, lm_a, "the bent map's coverage is the lightmap's");
    let covered = a.iter().filter(|&&v| v == 1.0).count();
    assert!(covered > 100, "{covered}");
    for i in (0..a.len()).filter(|&i| a[i] == 1.0) {
        let len = (r[i] * r[i] + g[i] * g[i] + b[i] * b[i]).sqrt();
        assert!((len - 1.0).abs() < 1e-5, "texel {i}: |bent| = {len}");
    }
    assert!(
        r.iter().chain(&g).chain(&b).any(|&v| v < -0.5),
        "signed values, no bias"
    );
    assert!(exr_has(&bent, "bent_normals=object") && exr_has(&lm, "bent_normals=object"));
    // Without bent normals the lightmap is what it always was.
    let plain = dir.path().join("plain.exr");
    ok(&[
        "bake",
        &mesh,
        "--quiet",
        "--lightmap",
        "32",
        "--out",
        s(&plain),
        "--samples",
        "16",
    ]);
    let (_, _, y0, _) = crate::util::read_exr(&plain);
    let (_, _, y1, _) = crate::util::read_exr(&lm);
    assert_eq!(y0, y1, "bent normals do not change the obscurance");
}

#[test]
fn bent_normal_shards_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &[
            "--lightmap",
            "40",
            "--out",
            "@/lm.exr",
            "--supersample",
            "2",
            "--bent-normals",
            "@/bent.exr",
            "--distribution",
            "uniform",
        ],
        &["lm.exr", "lm.png", "bent.exr"],
        &["--out", "@/lm.exr", "--bent-normals", "@/bent.exr"],
    );
}

#[test]
fn bent_normal_flags_that_do_not_apply_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = |n: &str| s(&dir.path().join(n)).to_owned();
    let mesh = scene("box_uv.obj");
    fails_with(
        &[
            "bake",
            &mesh,
            "--per-vertex",
            &d("v.ply"),
            "--bent-normals",
            &d("b.exr"),
        ],
        "--bent-normals is a lightmap option (with --lightmap); a per-vertex bake does not use it",
    );
    let lm = ["bake", &mesh, "--lightmap", "16", "--out", &d("lm.exr")];
    fails_with(
        &[
            &lm[..],
            &["--bent-normals", &d("b.exr"), "--bent-space", "tangent"],
        ]
        .concat(),
        "--bent-space tangent: is not supported (bakes build no per-texel tangent frames); use object",
    );
    fails_with(
        &[&lm[..], &["--bent-normals", &d("b.png")]].concat(),
        &format!(
            "--bent-normals {}: the bent normals must be an .exr file",
            d("b.png")
        ),
    );
    fails_with(
        &[&lm[..], &["--bent-normals", &d("lm.exr")]].concat(),
        &format!(
            "--out and --bent-normals are the same file: {}",
            d("lm.exr")
        ),
    );
    assert!(!dir.path().join("lm.exr").exists());
    // Shards with and without bent normals, merged with the wrong flags.
    let shard = |extra: &[&str]| {
        ok(&[&lm[..], &["--shard", "0/1", "--quiet"], extra].concat());
        d("lm.exr.shard-0-of-1")
    };
    let plain = shard(&[]);
    fails_with(
        &[
            "merge",
            &plain,
            "--out",
            &d("m.exr"),
            "--bent-normals",
            &d("mb.exr"),
        ],
        &format!(
            "--bent-normals {}: the shards hold no bent normals (bake them with --bent-normals)",
            d("mb.exr")
        ),
    );
    let bent = shard(&["--bent-normals", &d("b.exr")]);
    fails_with(
        &["merge", &bent, "--out", &d("m.exr")],
        "--bent-normals missing: the shards hold bent normals; give the file to write them to",
    );
    assert!(!dir.path().join("m.exr").exists());
    ok(&[
        "merge",
        &bent,
        "--out",
        &d("m.exr"),
        "--bent-normals",
        &d("mb.exr"),
        "--quiet",
    ]);
    assert!(dir.path().join("mb.exr").exists());
}
