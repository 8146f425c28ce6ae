//! The golden outputs: `scripts/golden`'s fixed set (renders for every sampler, points, vertex
//! and lightmap bakes, merged shards, the study's MSE column, on each backend the binary has),
//! written by the binary under test and compared byte for byte, by SHA-256, with the sums
//! committed in `tests/golden/SHA256SUMS`. A change of any output byte fails here unless the
//! same commit updates the sums (`scripts/golden-update`) and says why.
//!
//! Embree's kernels for each ISA round differently, so its set is named by its version and ISA
//! (`embree-4.4.0-AVX2`) and checked where the committed file has that set; obvhs's set and
//! the generated inputs are checked everywhere.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use crate::util::BIN;

/// `NAME -> digest` from a `sha256sum` listing (`#` lines are comments).
fn sums(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (digest, name) = l.split_once("  ").expect("DIGEST  NAME");
            (name.to_owned(), digest.to_owned())
        })
        .collect()
}

/// The set a listed name belongs to: its first path component, or "" for the shared inputs.
fn set_of(name: &str) -> &str {
    name.split_once('/').map_or("", |(set, _)| set)
}

#[test]
fn every_golden_output_has_its_committed_bytes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("golden");
    let o = Command::new("bash")
        .arg(root.join("scripts/golden"))
        .arg(BIN)
        .arg(&out)
        .output()
        .expect("scripts/golden runs");
    assert!(
        o.status.success(),
        "scripts/golden: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let written = sums(&std::fs::read_to_string(out.join("SHA256SUMS")).expect("SHA256SUMS"));
    let committed = sums(
        &std::fs::read_to_string(root.join("tests/golden/SHA256SUMS")).expect("committed sums"),
    );
    let written_sets: Vec<&str> = {
        let mut v: Vec<&str> = written.keys().map(|n| set_of(n)).collect();
        v.dedup();
        v
    };
    assert!(
        written_sets.contains(&"obvhs") || written_sets.iter().any(|s| s.starts_with("embree-")),
        "no backend's set was written: {written_sets:?}"
    );
    let mut checked = Vec::new();
    let mut differences = Vec::new();
    for set in written_sets {
        let theirs: BTreeMap<_, _> = committed.iter().filter(|(n, _)| set_of(n) == set).collect();
        if theirs.is_empty() && set.starts_with("embree-") {
            println!("no committed sums for {set}: its bytes are not checked on this machine");
            continue;
        }
        assert!(
            !theirs.is_empty(),
            "tests/golden/SHA256SUMS has no {set:?} set"
        );
        checked.push(set.to_owned());
        for (name, digest) in written.iter().filter(|(n, _)| set_of(n) == set) {
            match theirs.get(name) {
                Some(&d) if d == digest => {}
                Some(_) => differences.push(format!("changed: {name}")),
                None => differences.push(format!("not in the committed sums: {name}")),
            }
        }
        for name in theirs.keys() {
            if !written.contains_key(*name) {
                differences.push(format!("not written: {name}"));
            }
        }
    }
    assert!(
        differences.is_empty(),
        "golden outputs differ from tests/golden/SHA256SUMS ({} checked):\n  {}\n\
         Where the change is meant, run scripts/golden-update and say in the commit which \
         bytes changed and why.",
        checked.join(", "),
        differences.join("\n  ")
    );
}
