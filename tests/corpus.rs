//! The third-party corpus (Debian's assimp-testmodels and glmark2-data, fetched by
//! `scripts/corpus`, never committed): every file `tests/corpus.toml` lists loads with the
//! triangle count and world-space bounds Blender's importers give, or is refused with the
//! one-line message the manifest names. The manifest is written by `scripts/corpus-expect`
//! (Blender headless and the Khronos glTF Validator), not by this loader. Skips, saying so,
//! where the corpus is absent; entries of a format whose reader is not built are skipped too.

use std::path::{Path, PathBuf};

use obscurance::scene::{LoadOptions, load_mesh};

#[derive(serde::Deserialize)]
struct Manifest {
    file: Vec<Entry>,
}

#[derive(serde::Deserialize)]
struct Entry {
    /// The file, relative to the corpus's `usr/share`.
    path: String,
    /// Triangles after triangulation (zero-area ones excluded).
    triangles: Option<usize>,
    /// World-space bounds of those triangles.
    min: Option<[f64; 3]>,
    max: Option<[f64; 3]>,
    /// A refusal: a part of the one-line message ("" for any).
    refuse: Option<String>,
}

/// Where the unpacked corpus is: `OBSCURANCE_CORPUS`, else `.corpus/x` in the repository.
fn corpus_root() -> PathBuf {
    match std::env::var_os("OBSCURANCE_CORPUS") {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join(".corpus/x"),
    }
}

/// Files whose outcome is known to differ from the manifest, and how: reported, not asserted.
/// One that starts matching fails the test, so that the list stays true.
const KNOWN: &[(&str, &str)] = &[
    (
        "assimp/models/glTF2/wrongTypes/badExtension.gltf",
        "a KHR_texture_transform that is a string: a schema error to the validator and \
         Blender; the glTF reader ignores material extensions and loads the file",
    ),
    (
        "assimp/models/glTF2/wrongTypes/badString.gltf",
        "a scene name that is a number: a schema error to the validator and Blender; the \
         glTF reader loads the file",
    ),
];

/// The relative tolerance on bounds: Blender computes world positions in single precision
/// through its own matrices.
const BOUNDS_TOLERANCE: f64 = 1e-4;

/// What is wrong with loading `path` against `entry`, if anything; `None` when the format's
/// reader is not built (the placeholder refuses).
fn check(path: &Path, entry: &Entry) -> Option<Result<(), String>> {
    let loaded = load_mesh(path, &LoadOptions::default());
    if let Err(e) = &loaded
        && e.to_string().ends_with("input is not built yet")
    {
        return None;
    }
    Some(match (loaded, &entry.refuse) {
        (Ok(l), Some(want)) => Err(format!(
            "loads ({} triangles), expected a refusal containing {want:?}",
            l.mesh.num_triangles()
        )),
        (Err(e), Some(want)) => {
            let message = format!("{e:#}");
            if message.contains('\n') || !message.contains(want.as_str()) {
                Err(format!("refused with {message:?}, expected {want:?}"))
            } else {
                Ok(())
            }
        }
        (Err(e), None) => Err(format!("refused: {e:#}")),
        (Ok(l), None) => {
            let mesh = &l.mesh;
            let mut problems = Vec::new();
            if Some(mesh.num_triangles()) != entry.triangles {
                problems.push(format!(
                    "{} triangles, expected {:?}",
                    mesh.num_triangles(),
                    entry.triangles
                ));
            }
            if let (Some(min), Some(max)) = (entry.min, entry.max) {
                let b = mesh.bounds();
                let got = [b.min.to_array(), b.max.to_array()].concat();
                let want = [min, max].concat();
                let size = (0..3)
                    .map(|k| (max[k] - min[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let tol = BOUNDS_TOLERANCE * size.max(f64::MIN_POSITIVE);
                if got
                    .iter()
                    .zip(&want)
                    .any(|(&g, &w)| (g as f64 - w).abs() > tol)
                {
                    problems.push(format!("bounds {got:?}, expected {want:?}"));
                }
            }
            if problems.is_empty() {
                Ok(())
            } else {
                Err(problems.join("; "))
            }
        }
    })
}

#[test]
fn corpus_files_load_as_blender_and_the_validator_say() {
    let root = corpus_root();
    let share = root.join("usr/share");
    if !share.join("assimp/models").is_dir() {
        eprintln!(
            "corpus: skipped: no corpus at {} (run scripts/corpus, or set OBSCURANCE_CORPUS)",
            root.display()
        );
        return;
    }
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus.toml"))
            .expect("tests/corpus.toml");
    let manifest: Manifest = toml::from_str(&text).expect("tests/corpus.toml parses");
    let mut failures = Vec::new();
    let mut unasserted = Vec::new();
    let (mut checked, mut unbuilt) = (0, 0);
    for entry in &manifest.file {
        let path = share.join(&entry.path);
        if !path.is_file() {
            failures.push(format!("{}: missing from the corpus", entry.path));
            continue;
        }
        let known = KNOWN
            .iter()
            .find(|(p, _)| *p == entry.path)
            .map(|(_, why)| why);
        match (check(&path, entry), known) {
            (None, _) => unbuilt += 1,
            (Some(Ok(())), None) => checked += 1,
            (Some(Ok(())), Some(_)) => failures.push(format!(
                "{}: as the manifest says now: remove it from KNOWN",
                entry.path
            )),
            (Some(Err(why)), None) => failures.push(format!("{}: {why}", entry.path)),
            (Some(Err(why)), Some(known)) => {
                unasserted.push(format!("{}: {why} (known: {known})", entry.path))
            }
        }
    }
    for line in &unasserted {
        eprintln!("corpus: known difference: {line}");
    }
    eprintln!(
        "corpus: {checked} files as expected, {} not, {} known differences, {unbuilt} skipped \
         (their format's reader is not built)",
        failures.len(),
        unasserted.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
