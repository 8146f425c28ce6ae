//! `report.md`: the study's efficiency table, chart, maps and crops on one page.

use super::chart::Crop;
use super::report::{SummaryRow, efficiency_table};

/// What the report says about the run besides the tables.
#[derive(Clone, Debug)]
pub struct ReportMeta {
    /// Scene name.
    pub title: String,
    /// The command that reproduces the study.
    pub command: String,
    /// One line on image size, ρ, backend, threads, reference and time.
    pub setup: String,
    /// The sample count the maps and crops show.
    pub map_count: String,
    /// Upper ends of the MSE-map and variance-map colour scales.
    pub scales: (f64, f64),
    /// The crop shown in `crops.png`.
    pub crop: Crop,
}

/// One sampler's error structure at the map count.
#[derive(Clone, Debug)]
pub struct StructureRow {
    /// The sampler.
    pub sampler: String,
    /// Lag-1 spatial autocorrelation of run 0's signed error map.
    pub error_lag1: Option<f64>,
    /// Standard deviation over mean of the per-pixel MSE map.
    pub mse_spread: Option<f64>,
}

/// The report's Markdown.
pub fn report_md(meta: &ReportMeta, summary: &[SummaryRow], structure: &[StructureRow]) -> String {
    let mut md = format!(
        "# Sampler study: {}\n\n```sh\n{}\n```\n\n{}\n\n",
        meta.title, meta.command, meta.setup
    );
    md += "## Efficiency relative to random\n\nEach cell: efficiency ÷ random's at the same \
           count, where efficiency = 1 / (mean MSE · mean seconds per image); in brackets mean \
           MSE · mean seconds. The last row is the geometric mean over the counts. Source: \
           `summary.csv`, computed from `runs.csv`.\n\n";
    md += &efficiency_table(summary);
    md += "\n![MSE against time](mse_vs_time.svg)\n\n";
    let (mse_max, var_max) = meta.scales;
    let c = meta.crop;
    md += &format!(
        "## Maps and crops at {}\n\nPer-pixel MSE over the runs (`mse_map_*.png`) and \
         per-pixel sample variance over the runs (`variance_map_*.png`), viridis on a \
         square-root scale from 0 to {mse_max:.3e} and {var_max:.3e} respectively, one scale \
         for every sampler (the largest 99th percentile). `crops.png`: run 0's pixels \
         ({}, {}) to ({}, {}), three times magnified, beside the reference.\n\n",
        meta.map_count,
        c.x,
        c.y,
        c.x + c.width,
        c.y + c.height
    );
    md += "Error structure: the lag-1 autocorrelation of run 0's signed error (about 0 when \
           neighbouring pixels' errors are independent, near 1 for a pattern) and the spread \
           (standard deviation ÷ mean) of the MSE map (larger when the error concentrates on \
           some geometry).\n\n";
    md += "| sampler | error lag-1 autocorrelation | MSE-map spread | MSE map | variance map |\n\
           |---|---|---|---|---|\n";
    let f = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{v:.3}"));
    for r in structure {
        md += &format!(
            "| {0} | {1} | {2} | ![](mse_map_{0}.png) | ![](variance_map_{0}.png) |\n",
            r.sampler,
            f(r.error_lag1),
            f(r.mse_spread)
        );
    }
    md += "\n![crops](crops.png)\n";
    md
}
