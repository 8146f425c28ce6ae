//! The study's tables: `runs.csv` (one row per image), `summary.csv` (means and efficiency per
//! sampler and count), computed from the rows read back from `runs.csv`.

use std::io::Write;
use std::path::Path;

use super::timing::{BASELINE_SAMPLER, EQUAL_RMSE_COUNTS, time_at_rmse};
use super::{RunRow, SeriesEntry};
use crate::error::{Error, Result};
use crate::output::write_atomically;

/// The columns of `runs.csv`.
pub const RUNS_HEADER: &str = "scene,sampler,samples,spp,run,seed,seconds,mse,backend,threads,\
rmse,mean_samples,coverage,within_half_width";

/// An optional number as a CSV field: empty where absent.
pub(super) fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// What every row of `runs.csv` shares.
#[derive(Clone, Debug)]
pub struct RunContext {
    /// Scene name (the OBJ's file stem).
    pub scene: String,
    /// Backend name.
    pub backend: String,
    /// Worker threads.
    pub threads: usize,
}

/// Writes `runs.csv`.
pub fn write_runs(path: &Path, ctx: &RunContext, rows: &[RunRow]) -> Result<()> {
    write_atomically(path, |w| {
        let io = |e| Error::io(path, e);
        writeln!(w, "{RUNS_HEADER}").map_err(io)?;
        for r in rows {
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                ctx.scene,
                r.sampler,
                r.samples,
                spp(r),
                r.run,
                r.seed,
                r.seconds,
                r.mse,
                ctx.backend,
                ctx.threads,
                r.rmse(),
                r.mean_samples,
                opt(r.coverage),
                opt(r.within_half_width),
            )
            .map_err(io)?;
        }
        Ok(())
    })
}

/// The `spp` column: the count of a fixed entry, the rounded mean of an adaptive one.
fn spp(r: &RunRow) -> u32 {
    r.samples
        .fixed()
        .map_or(r.mean_samples.round() as u32, |c| c.total())
}

/// Reads `runs.csv` back: the scene name and the rows.
pub fn read_runs(path: &Path) -> Result<(String, Vec<RunRow>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines().enumerate();
    let bad = |line: usize, what: String| Error::Parse {
        path: path.to_owned(),
        line,
        message: what,
    };
    let header: Vec<&str> = match lines.next() {
        Some((_, h)) => h.split(',').collect(),
        None => return Err(bad(1, "empty file".into())),
    };
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| bad(1, format!("no `{name}` column")))
    };
    let (c_scene, c_sampler, c_samples) = (col("scene")?, col("sampler")?, col("samples")?);
    let (c_run, c_seed, c_seconds, c_mse) =
        (col("run")?, col("seed")?, col("seconds")?, col("mse")?);
    // Columns a table from before adaptive series lacks.
    let c_mean_samples = col("mean_samples").ok();
    let (c_coverage, c_within) = (col("coverage").ok(), col("within_half_width").ok());
    let mut scene = String::new();
    let mut rows = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |c: usize| {
            f.get(c)
                .copied()
                .ok_or_else(|| bad(i + 1, format!("expected {} fields", header.len())))
        };
        let num = |c: usize| -> Result<f64> {
            let s = get(c)?;
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(i + 1, format!("`{s}` is not a finite number")))
        };
        let int = |c: usize| -> Result<u64> {
            let s = get(c)?;
            s.parse::<u64>()
                .map_err(|_| bad(i + 1, format!("`{s}` is not a whole number")))
        };
        let optional = |c: Option<usize>| -> Result<Option<f64>> {
            match c {
                Some(c) if !get(c)?.is_empty() => num(c).map(Some),
                _ => Ok(None),
            }
        };
        scene = get(c_scene)?.to_owned();
        let samples: SeriesEntry = get(c_samples)?.parse().map_err(|e| bad(i + 1, e))?;
        let mean_samples = match optional(c_mean_samples)? {
            Some(m) => m,
            None => f64::from(samples.fixed().map_or(0, |c| c.total())),
        };
        rows.push(RunRow {
            sampler: get(c_sampler)?.to_owned(),
            samples,
            run: u32::try_from(int(c_run)?).map_err(|_| bad(i + 1, "run too large".into()))?,
            seed: int(c_seed)?,
            seconds: num(c_seconds)?,
            mse: num(c_mse)?,
            mean_samples,
            coverage: optional(c_coverage)?,
            within_half_width: optional(c_within)?,
        });
    }
    Ok((scene, rows))
}

/// One sampler at one count, over its runs.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    /// The sampler.
    pub sampler: String,
    /// Samples per pixel as given.
    pub samples: String,
    /// Samples per pixel.
    pub spp: u32,
    /// Runs averaged.
    pub runs: usize,
    /// Mean wall time of an image.
    pub mean_seconds: f64,
    /// Mean MSE.
    pub mean_mse: f64,
    /// 1 / (mean_mse · mean_seconds).
    pub efficiency: f64,
    /// `efficiency` over random's at the same count (`None` without a random row).
    pub efficiency_vs_random: Option<f64>,
    /// Median wall time of an image: a check on `mean_seconds` on a busy machine.
    pub median_seconds: f64,
    /// `fixed` or `adaptive`.
    pub kind: &'static str,
    /// Mean RMSE (the mean over runs of each image's root MSE).
    pub mean_rmse: f64,
    /// Mean samples per covered pixel.
    pub mean_samples: f64,
    /// Adaptive rows: the mean fraction of pixels within the target of the reference.
    pub coverage: Option<f64>,
    /// Adaptive rows: the mean fraction of pixels within their own half-width of it.
    pub within_half_width: Option<f64>,
    /// The time this row's method (sampler × kind) takes to reach fixed Halton's RMSE at each
    /// of [`EQUAL_RMSE_COUNTS`], relative to fixed Halton's time there.
    pub relative_time: Vec<Option<f64>>,
}

/// Means per (sampler, count), in the order they first appear in `rows`.
pub fn summarise(rows: &[RunRow]) -> Vec<SummaryRow> {
    let mut keys: Vec<(String, SeriesEntry)> = Vec::new();
    for r in rows {
        let k = (r.sampler.clone(), r.samples);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out: Vec<SummaryRow> = keys
        .into_iter()
        .map(|(sampler, entry)| {
            let samples = entry.to_string();
            let group: Vec<&RunRow> = rows
                .iter()
                .filter(|r| r.sampler == sampler && r.samples.to_string() == samples)
                .collect();
            let n = group.len() as f64;
            let mean_seconds = group.iter().map(|r| r.seconds).sum::<f64>() / n;
            let mean_mse = group.iter().map(|r| r.mse).sum::<f64>() / n;
            let mut secs: Vec<f64> = group.iter().map(|r| r.seconds).collect();
            secs.sort_by(f64::total_cmp);
            let median_seconds = 0.5 * (secs[(secs.len() - 1) / 2] + secs[secs.len() / 2]);
            let mean = |f: fn(&RunRow) -> Option<f64>| {
                let v: Vec<f64> = group.iter().filter_map(|r| f(r)).collect();
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            };
            let mean_samples = mean(|r| Some(r.mean_samples)).unwrap_or(0.0);
            SummaryRow {
                sampler,
                samples,
                spp: entry
                    .fixed()
                    .map_or(mean_samples.round() as u32, |c| c.total()),
                runs: group.len(),
                mean_seconds,
                mean_mse,
                efficiency: 1.0 / (mean_mse * mean_seconds),
                efficiency_vs_random: None,
                median_seconds,
                kind: entry.kind(),
                mean_rmse: mean(|r| Some(r.rmse())).unwrap_or(0.0),
                mean_samples,
                coverage: mean(|r| r.coverage),
                within_half_width: mean(|r| r.within_half_width),
                relative_time: Vec::new(),
            }
        })
        .collect();
    fill_relative_times(&mut out);
    let random: Vec<(String, f64)> = out
        .iter()
        .filter(|s| s.sampler == "random")
        .map(|s| (s.samples.clone(), s.efficiency))
        .collect();
    for s in &mut out {
        s.efficiency_vs_random = random
            .iter()
            .find(|(samples, _)| *samples == s.samples)
            .map(|(_, e)| s.efficiency / e);
    }
    out
}

/// Writes `summary.csv`; `reference_rmse` is the reference's own estimated RMS error, where
/// it was measured.
pub fn write_summary(
    path: &Path,
    scene: &str,
    summary: &[SummaryRow],
    reference_rmse: Option<f64>,
) -> Result<()> {
    write_atomically(path, |w| {
        let io = |e| Error::io(path, e);
        let times: String = EQUAL_RMSE_COUNTS
            .iter()
            .map(|c| format!(",time_at_halton_{c}_rmse"))
            .collect();
        writeln!(
            w,
            "scene,sampler,samples,spp,runs,mean_seconds,mean_mse,efficiency,efficiency_vs_random,median_seconds,\
kind,mean_rmse,mean_samples,coverage,within_half_width{times},reference_rmse"
        )
        .map_err(io)?;
        for s in summary {
            let times: String = s
                .relative_time
                .iter()
                .map(|t| format!(",{}", opt(*t)))
                .collect();
            writeln!(
                w,
                "{scene},{},{},{},{},{},{},{},{},{},{},{},{},{},{}{times},{}",
                s.sampler,
                s.samples,
                s.spp,
                s.runs,
                s.mean_seconds,
                s.mean_mse,
                s.efficiency,
                opt(s.efficiency_vs_random),
                s.median_seconds,
                s.kind,
                s.mean_rmse,
                s.mean_samples,
                opt(s.coverage),
                opt(s.within_half_width),
                opt(reference_rmse),
            )
            .map_err(io)?;
        }
        Ok(())
    })
}

/// Fills every row's `relative_time`: per count of [`EQUAL_RMSE_COUNTS`], the time its
/// method needs to reach fixed Halton's mean RMSE at that count, over fixed Halton's mean
/// time there (`None` without such a Halton row or where the method's curve does not reach
/// it).
fn fill_relative_times(summary: &mut [SummaryRow]) {
    let baselines: Vec<Option<(f64, f64)>> = EQUAL_RMSE_COUNTS
        .iter()
        .map(|count| {
            summary
                .iter()
                .find(|s| s.sampler == BASELINE_SAMPLER && s.kind == "fixed" && s.samples == *count)
                .map(|s| (s.mean_rmse, s.mean_seconds))
        })
        .collect();
    let curves: Vec<Vec<(f64, f64)>> = summary
        .iter()
        .map(|s| {
            summary
                .iter()
                .filter(|t| t.sampler == s.sampler && t.kind == s.kind)
                .map(|t| (t.mean_seconds, t.mean_rmse))
                .collect()
        })
        .collect();
    for (s, curve) in summary.iter_mut().zip(curves) {
        s.relative_time = baselines
            .iter()
            .map(|b| {
                let (rmse, secs) = (*b)?;
                time_at_rmse(&curve, rmse).map(|t| t / secs)
            })
            .collect();
    }
}

/// Per sampler, the geometric mean of `efficiency_vs_random` over the counts.
pub fn mean_efficiency_vs_random(summary: &[SummaryRow]) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::new();
    for s in summary {
        if out.iter().any(|(name, _)| *name == s.sampler) {
            continue;
        }
        let logs: Vec<f64> = summary
            .iter()
            .filter(|t| t.sampler == s.sampler)
            .filter_map(|t| t.efficiency_vs_random)
            .map(f64::ln)
            .collect();
        if !logs.is_empty() {
            out.push((
                s.sampler.clone(),
                (logs.iter().sum::<f64>() / logs.len() as f64).exp(),
            ));
        }
    }
    out
}

/// The efficiency table as Markdown: one row per count, one column per sampler, each cell
/// `mean_mse · mean_seconds`'s reciprocal relative to random.
pub fn efficiency_table(summary: &[SummaryRow]) -> String {
    let mut samplers: Vec<&str> = Vec::new();
    let mut counts: Vec<&str> = Vec::new();
    for s in summary {
        if !samplers.contains(&s.sampler.as_str()) {
            samplers.push(&s.sampler);
        }
        if !counts.contains(&s.samples.as_str()) {
            counts.push(&s.samples);
        }
    }
    let mut t = format!("| samples | {} |\n", samplers.join(" | "));
    t += &format!("|---|{}\n", "---|".repeat(samplers.len()));
    for c in &counts {
        t += &format!("| {c} |");
        for name in &samplers {
            let cell = summary
                .iter()
                .find(|s| s.sampler == *name && s.samples == *c)
                .map_or("–".to_owned(), |s| {
                    format!(
                        " {:.2} ({:.2e} · {:.4} s)",
                        s.efficiency_vs_random.unwrap_or(f64::NAN),
                        s.mean_mse,
                        s.mean_seconds
                    )
                });
            t += &format!("{cell} |");
        }
        t.push('\n');
    }
    t += "| geometric mean |";
    for (_, g) in mean_efficiency_vs_random(summary) {
        t += &format!(" **{g:.2}** |");
    }
    t.push('\n');
    t
}
