//! The files a study writes, checked before the scene is read.

use std::path::Path;

use super::{SeriesEntry, StudySampler};
use crate::error::Result;
use crate::files::FilePolicy;

/// The files a study writes into its folder.
pub fn output_names(samplers: &[StudySampler], series: &[SeriesEntry]) -> Vec<String> {
    let fixed = [
        "runs.csv",
        "summary.csv",
        "mse_vs_time.svg",
        "mse_vs_time.png",
        "rmse_vs_time.svg",
        "rmse_vs_time.png",
    ];
    let maps = samplers
        .iter()
        .flat_map(|s| [format!("mse_map_{s}.png"), format!("variance_map_{s}.png")]);
    let samples = samplers.iter().flat_map(|s| {
        series
            .iter()
            .filter(|e| e.target().is_some())
            .map(move |e| samples_map_name(*s, *e))
    });
    let last = ["crops.png", "report.md"];
    fixed
        .into_iter()
        .map(str::to_owned)
        .chain(maps)
        .chain(samples)
        .chain(last.into_iter().map(str::to_owned))
        .collect()
}

/// The file of `sampler`'s samples-per-pixel map at the adaptive `entry`.
pub fn samples_map_name(sampler: StudySampler, entry: SeriesEntry) -> String {
    format!("samples_map_{sampler}_{}.png", entry.file_tag())
}

/// Checks a study's files before the scene is read: the folder `out` is one (or can be
/// created), `files` lets the study read the scene and write there, and none of the files written into it is the scene or its sidecar (see
/// [`crate::output::check_folder`]).
pub fn check_paths(
    scene: &Path,
    out: &Path,
    (samplers, series): (&[StudySampler], &[SeriesEntry]),
    files: &FilePolicy,
) -> Result<()> {
    let inputs = crate::output::PathCheck::new()
        .policy(files)
        .scene("scene", scene);
    crate::output::check_folder("out", out, &output_names(samplers, series), inputs)
}
