//! `obscurance study` end to end on a tiny setting: every output, the cached reference, the
//! summary recomputed from runs.csv, and bad input leaving no output.

use std::path::Path;
use std::process::{Command, Output};

use crate::util::{BIN, scene};

fn box_scene() -> String {
    scene("box.obj")
}

fn study(out: &Path, cache: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("study")
        .arg(box_scene())
        .arg("--out")
        .arg(out)
        .arg("--cache")
        .arg(cache)
        .args(["--width", "32", "--height", "24"])
        .args(if extra.contains(&"--runs") {
            &[][..]
        } else {
            &["--runs", "3"][..]
        })
        .args(["--series", "1x1,2x2", "--reference-samples", "8x8"])
        .args(extra)
        .output()
        .expect("runs")
}

const OUTPUTS: [&str; 18] = [
    "runs.csv",
    "summary.csv",
    "mse_vs_time.svg",
    "mse_vs_time.png",
    "rmse_vs_time.svg",
    "rmse_vs_time.png",
    "crops.png",
    "report.md",
    "mse_map_random.png",
    "mse_map_systematic.png",
    "mse_map_stratified.png",
    "mse_map_halton.png",
    "mse_map_sobol.png",
    "variance_map_random.png",
    "variance_map_systematic.png",
    "variance_map_stratified.png",
    "variance_map_halton.png",
    "variance_map_sobol.png",
];

#[test]
fn study_writes_every_output_and_reuses_its_reference() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let o = study(&out, &cache, &[]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(err.contains("rendered in"), "{err}");
    for name in OUTPUTS {
        let len = std::fs::metadata(out.join(name))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 0, "{name} missing or empty");
    }
    let runs = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    let rows: Vec<&str> = runs.lines().skip(1).collect();
    assert_eq!(rows.len(), 5 * 2 * 3, "samplers x counts x runs");
    assert!(rows.iter().all(|r| r.starts_with("box,")));
    // The summary's mean MSE of random 2x2 is the mean of its three rows.
    let mse: Vec<f64> = rows
        .iter()
        .filter(|r| r.contains(",random,2x2,"))
        .map(|r| r.split(',').nth(7).expect("mse").parse().expect("number"))
        .collect();
    let summary = std::fs::read_to_string(out.join("summary.csv")).expect("summary.csv");
    let line = summary
        .lines()
        .find(|l| l.starts_with("box,random,2x2,"))
        .expect("random 2x2 row");
    let f: Vec<&str> = line.split(',').collect();
    let mean_mse: f64 = f[6].parse().expect("number");
    assert!((mean_mse - mse.iter().sum::<f64>() / 3.0).abs() < 1e-12 * mean_mse.max(1.0));
    assert_eq!(f[8], "1", "random's efficiency relative to itself");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("| geometric mean |"), "{report}");
    // A second run finds the cached reference; a different dmax does not.
    let o = study(&out, &cache, &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("cached in"));
    let o = study(&out, &cache, &["--dmax", "0.3"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("rendered in"));
    assert_eq!(std::fs::read_dir(&cache).expect("cache").count(), 2);
    // Damaged references (8 flipped bytes in the middle of the image) are found, rendered
    // again with a warning, and give the same MSE column as the intact one.
    let mse_column = |runs: &str| -> Vec<String> {
        runs.lines()
            .skip(1)
            .map(|r| r.split(',').nth(7).expect("mse").to_owned())
            .collect()
    };
    for entry in std::fs::read_dir(&cache).expect("cache") {
        let path = entry.expect("entry").path();
        let mut bytes = std::fs::read(&path).expect("read");
        let mid = bytes.len() / 2;
        for b in &mut bytes[mid..mid + 8] {
            *b ^= 0xff;
        }
        std::fs::write(&path, bytes).expect("write");
    }
    let o = study(&out, &cache, &[]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(err.contains("damaged reference cache entry"), "{err}");
    assert!(err.contains("rendered in"), "{err}");
    let again = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    assert_eq!(mse_column(&again), mse_column(&runs));
}

#[test]
fn study_rejects_bad_input_without_writing_anything() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    for (extra, code, needle) in [
        (&["--samplers", "random,bogus"][..], 2, "bogus"),
        (&["--series", "2x2,5"][..], 1, "--series 5"),
        (&["--map-samples", "7x7"][..], 1, "--map-samples 7x7"),
        (&["--runs", "1"][..], 1, "--runs 1"),
        (&["--dmax", "-1"][..], 1, "--dmax"),
        (&["--crop", "30,0,10,10"][..], 1, "--crop"),
        (&["--series", "2x2,adaptive:x"][..], 2, "adaptive:x"),
        (
            &["--series", "2x2,adaptive:0.02", "--max-samples", "8"][..],
            1,
            "--max-samples 8",
        ),
        (
            &["--series", "2x2,adaptive:0.02", "--confidence", "1"][..],
            1,
            "--confidence 1",
        ),
        (
            &["--series", "2x2,adaptive:0.02", "--adaptive-grid", "5"][..],
            1,
            "--adaptive-grid 5",
        ),
    ] {
        let o = study(&out, &cache, extra);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(code), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(!out.exists() && !cache.exists(), "{extra:?} left output");
    }
}

/// Adaptive entries beside fixed counts: their rows carry coverage and mean samples, the
/// summary the time to equal RMSE, the reference's own error and a samples map per entry.
#[test]
fn study_with_adaptive_entries() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let o = Command::new(BIN)
        .arg("study")
        .arg(box_scene())
        .arg("--out")
        .arg(&out)
        .arg("--cache")
        .arg(&cache)
        .args(["--width", "24", "--height", "18", "--runs", "2"])
        .args([
            "--samplers",
            "halton,stratified",
            "--reference-samples",
            "16x16",
        ])
        .args(["--series", "2x2,4x4,adaptive:0.2,adaptive:0.1", "-q"])
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Two references: the second measures the first one's error.
    assert_eq!(std::fs::read_dir(&cache).expect("cache").count(), 2);
    let runs = std::fs::read_to_string(out.join("runs.csv")).expect("runs.csv");
    let header: Vec<&str> = runs.lines().next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (c_cov, c_mean, c_samples) = (col("coverage"), col("mean_samples"), col("samples"));
    for line in runs.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let mean: f64 = f[c_mean].parse().expect("mean samples");
        if f[c_samples].starts_with("adaptive:") {
            let cov: f64 = f[c_cov].parse().expect("coverage");
            assert!((0.0..=1.0).contains(&cov) && mean >= 16.0, "{line}");
        } else {
            assert!(f[c_cov].is_empty(), "{line}");
            assert_eq!(mean, f64::from(f[3].parse::<u32>().expect("spp")), "{line}");
        }
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).expect("summary.csv");
    let header: Vec<&str> = summary.lines().next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let halton_4x4 = summary
        .lines()
        .find(|l| l.starts_with("box,halton,4x4,"))
        .expect("halton 4x4")
        .split(',')
        .collect::<Vec<_>>();
    assert_eq!(halton_4x4[col("time_at_halton_4x4_rmse")], "1");
    assert!(halton_4x4[col("time_at_halton_16x16_rmse")].is_empty());
    let e: f64 = halton_4x4[col("reference_rmse")]
        .parse()
        .expect("reference error");
    assert!(e > 0.0 && e < 0.05, "{e}");
    for s in ["halton", "stratified"] {
        for t in ["0.2", "0.1"] {
            let name = format!("samples_map_{s}_adaptive_{t}.png");
            assert!(out.join(&name).exists(), "{name}");
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("## Adaptive targets"), "{report}");
}
