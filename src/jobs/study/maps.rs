//! The study's map analysis: per-pixel MSE and variance maps on one colour scale per kind,
//! each sampler's error structure, and the crops beside the reference.

use std::path::Path;

use super::chart::{self, Crop};
use super::markdown::{SampleMapRow, StructureRow};
use super::metrics::{lag1_autocorrelation, spread};
use super::{StudySampler, Sweep, samples_map_name};
use crate::error::Result;
use crate::film::Film;

/// What the maps found, for the report.
#[derive(Clone, Debug)]
pub struct MapAnalysis {
    /// Upper ends of the MSE-map and variance-map colour scales.
    pub scales: (f64, f64),
    /// Each sampler's error structure at the map count.
    pub structure: Vec<StructureRow>,
    /// The samples-per-pixel maps of the adaptive entries.
    pub sample_maps: Vec<SampleMapRow>,
}

/// Writes `mse_map_S.png`, `variance_map_S.png` for each sampler and `crops.png` into `out`,
/// and measures each sampler's error structure against `reference`.
pub fn write_maps(
    out: &Path,
    samplers: &[StudySampler],
    sweep: &Sweep,
    reference: &Film,
    crop: Crop,
) -> Result<MapAnalysis> {
    let (width, height) = (reference.width, reference.height);
    let mask: Vec<bool> = reference.a.iter().map(|&a| a > 0.0).collect();
    let mse_maps: Vec<Vec<f64>> = sweep.map_stats.iter().map(|s| s.mse_map()).collect();
    let var_maps: Vec<Vec<f64>> = sweep.map_stats.iter().map(|s| s.variance_map()).collect();
    // One scale for every sampler's map, so the maps compare: the 99th percentile over all.
    let scale = |maps: &[Vec<f64>]| {
        maps.iter()
            .map(|m| chart::quantile(m, &mask, 0.99))
            .fold(0.0f64, f64::max)
    };
    let (mse_max, var_max) = (scale(&mse_maps), scale(&var_maps));
    let mut structure = Vec::new();
    for (k, s) in samplers.iter().enumerate() {
        let size = (width, height);
        let mse_path = out.join(format!("mse_map_{s}.png"));
        chart::heat_map(&mse_path, &mse_maps[k], &mask, size, mse_max)?;
        let var_path = out.join(format!("variance_map_{s}.png"));
        chart::heat_map(&var_path, &var_maps[k], &mask, size, var_max)?;
        let err: Vec<f64> = sweep.map_images[k]
            .y
            .iter()
            .zip(&reference.y)
            .map(|(y, r)| f64::from(*y) - f64::from(*r))
            .collect();
        structure.push(StructureRow {
            sampler: s.name(),
            error_lag1: lag1_autocorrelation(&err, &mask, width as usize),
            mse_spread: spread(&mse_maps[k], &mask),
        });
    }
    let films: Vec<(String, &Film)> = samplers
        .iter()
        .zip(&sweep.map_images)
        .map(|(s, f)| (s.name(), f))
        .chain([("reference".to_owned(), reference)])
        .collect();
    chart::crops(&out.join("crops.png"), &films, crop, 3)?;
    Ok(MapAnalysis {
        scales: (mse_max, var_max),
        structure,
        sample_maps: write_sample_maps(out, sweep, &mask, (width, height))?,
    })
}

/// Writes each adaptive image's samples per pixel (run 0) as a viridis map of log2 N, on one
/// scale for every map: from the fewest to the most samples any covered pixel took.
fn write_sample_maps(
    out: &Path,
    sweep: &Sweep,
    mask: &[bool],
    size: (u32, u32),
) -> Result<Vec<SampleMapRow>> {
    let covered = |m: &[u32]| -> Vec<u32> {
        m.iter()
            .zip(mask)
            .filter(|(_, c)| **c)
            .map(|(n, _)| (*n).max(1))
            .collect()
    };
    let all: Vec<u32> = sweep
        .sample_maps
        .iter()
        .flat_map(|m| covered(&m.samples))
        .collect();
    let (lo, hi) = (
        all.iter().copied().min().unwrap_or(1),
        all.iter().copied().max().unwrap_or(1),
    );
    let (l0, l1) = (f64::from(lo).log2(), f64::from(hi).log2());
    let mut rows = Vec::new();
    for m in &sweep.sample_maps {
        let file = samples_map_name(m.sampler, m.entry);
        // heat_map draws √(v / vmax); squaring the log's position keeps it linear in log2 N.
        let values: Vec<f64> = m
            .samples
            .iter()
            .map(|&n| {
                let t = if l1 > l0 {
                    (f64::from(n.max(1)).log2() - l0) / (l1 - l0)
                } else {
                    0.0
                };
                t * t
            })
            .collect();
        chart::heat_map(&out.join(&file), &values, mask, size, 1.0)?;
        let c = covered(&m.samples);
        rows.push(SampleMapRow {
            sampler: m.sampler.name(),
            entry: m.entry.to_string(),
            file,
            mean: c.iter().map(|&n| f64::from(n)).sum::<f64>() / c.len().max(1) as f64,
            range: (
                c.iter().copied().min().unwrap_or(0),
                c.iter().copied().max().unwrap_or(0),
            ),
            scale: (lo, hi),
        });
    }
    Ok(rows)
}
