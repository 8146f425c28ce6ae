//! The study's map analysis: per-pixel MSE and variance maps on one colour scale per kind,
//! each sampler's error structure, and the crops beside the reference.

use std::path::Path;

use super::chart::{self, Crop};
use super::markdown::StructureRow;
use super::metrics::{lag1_autocorrelation, spread};
use super::{StudySampler, Sweep};
use crate::error::Result;
use crate::film::Film;

/// What the maps found, for the report.
#[derive(Clone, Debug)]
pub struct MapAnalysis {
    /// Upper ends of the MSE-map and variance-map colour scales.
    pub scales: (f64, f64),
    /// Each sampler's error structure at the map count.
    pub structure: Vec<StructureRow>,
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
    })
}
