//! `report.md`: the study's efficiency table, chart, maps and crops on one page.

use super::chart::Crop;
use super::report::{SummaryRow, efficiency_table};
use super::timing::{BASELINE_SAMPLER, EQUAL_RMSE_COUNTS};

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
    /// The samples-per-pixel maps of the adaptive entries.
    pub sample_maps: Vec<SampleMapRow>,
}

/// One adaptive image's samples-per-pixel map.
#[derive(Clone, Debug)]
pub struct SampleMapRow {
    /// The sampler.
    pub sampler: String,
    /// The adaptive entry.
    pub entry: String,
    /// The map's file in the study folder.
    pub file: String,
    /// Mean samples per covered pixel.
    pub mean: f64,
    /// The fewest and most samples a covered pixel took.
    pub range: (u32, u32),
    /// The colour scale's ends (the same for every map).
    pub scale: (u32, u32),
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
    md += &adaptive_md(meta, summary);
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

/// The report's section on RMSE, time to equal RMSE and the adaptive entries' coverage.
fn adaptive_md(meta: &ReportMeta, summary: &[SummaryRow]) -> String {
    let mut md = format!(
        "## RMSE against time\n\n![RMSE against time](rmse_vs_time.svg)\n\nTime to equal RMSE: \
         the time each method needs to reach the mean RMSE of fixed {BASELINE_SAMPLER} at {}, \
         read off its own curve of mean RMSE against mean time (interpolated log-log; – where \
         the curve does not reach it), relative to fixed {BASELINE_SAMPLER}'s time there.\n\n",
        EQUAL_RMSE_COUNTS.join(" and ")
    );
    md += &format!(
        "| method | {} |\n|---|{}\n",
        EQUAL_RMSE_COUNTS
            .iter()
            .map(|c| format!("at {BASELINE_SAMPLER} {c}"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(EQUAL_RMSE_COUNTS.len())
    );
    let f = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{v:.2}"));
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for s in summary {
        let method = (s.sampler.as_str(), s.kind);
        if seen.contains(&method) {
            continue;
        }
        seen.push(method);
        let cells: Vec<String> = s.relative_time.iter().map(|&t| f(t)).collect();
        md += &format!("| {} {} | {} |\n", s.sampler, s.kind, cells.join(" | "));
    }
    let adaptive: Vec<&SummaryRow> = summary.iter().filter(|s| s.kind == "adaptive").collect();
    if adaptive.is_empty() {
        return md;
    }
    md += "\n## Adaptive targets\n\nCoverage: the fraction of covered pixels whose error \
           against the reference is within the target ERR (mean over the runs); within \
           half-width: the fraction within their own interval's half-width. Both should be \
           about the confidence level or more.\n\n\
           | sampler | target | mean samples | RMSE | seconds | coverage | within half-width |\n\
           |---|---|---|---|---|---|---|\n";
    let p = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{v:.4}"));
    for s in adaptive {
        md += &format!(
            "| {} | {} | {:.1} | {:.2e} | {:.4} | {} | {} |\n",
            s.sampler,
            s.samples,
            s.mean_samples,
            s.mean_rmse,
            s.mean_seconds,
            p(s.coverage),
            p(s.within_half_width)
        );
    }
    if let Some(first) = meta.sample_maps.first() {
        let (lo, hi) = first.scale;
        md += &format!(
            "\nSamples per pixel of run 0, viridis on a log2 scale from {lo} to {hi} \
             samples (black: background):\n\n| sampler | target | mean | fewest – most | map |\n\
             |---|---|---|---|---|\n"
        );
        for m in &meta.sample_maps {
            md += &format!(
                "| {} | {} | {:.1} | {} – {} | ![]({}) |\n",
                m.sampler, m.entry, m.mean, m.range.0, m.range.1, m.file
            );
        }
    }
    md.push('\n');
    md
}
