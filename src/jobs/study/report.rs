//! The study's tables: `runs.csv` (one row per image), `summary.csv` (means and efficiency per
//! sampler and count), computed from the rows read back from `runs.csv`.

use std::io::Write;
use std::path::Path;

use super::RunRow;
use crate::error::{Error, Result};
use crate::output::write_atomically;

/// The columns of `runs.csv`.
pub const RUNS_HEADER: &str = "scene,sampler,samples,spp,run,seed,seconds,mse,backend,threads";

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
                "{},{},{},{},{},{},{},{},{},{}",
                ctx.scene,
                r.sampler,
                r.samples,
                r.samples.total(),
                r.run,
                r.seed,
                r.seconds,
                r.mse,
                ctx.backend,
                ctx.threads
            )
            .map_err(io)?;
        }
        Ok(())
    })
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
        scene = get(c_scene)?.to_owned();
        rows.push(RunRow {
            sampler: get(c_sampler)?.to_owned(),
            samples: get(c_samples)?.parse().map_err(|e| bad(i + 1, e))?,
            run: u32::try_from(int(c_run)?).map_err(|_| bad(i + 1, "run too large".into()))?,
            seed: int(c_seed)?,
            seconds: num(c_seconds)?,
            mse: num(c_mse)?,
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
}

/// Means per (sampler, count), in the order they first appear in `rows`.
pub fn summarise(rows: &[RunRow]) -> Vec<SummaryRow> {
    let mut keys: Vec<(String, String, u32)> = Vec::new();
    for r in rows {
        let k = (r.sampler.clone(), r.samples.to_string(), r.samples.total());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut out: Vec<SummaryRow> = keys
        .into_iter()
        .map(|(sampler, samples, spp)| {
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
            SummaryRow {
                sampler,
                samples,
                spp,
                runs: group.len(),
                mean_seconds,
                mean_mse,
                efficiency: 1.0 / (mean_mse * mean_seconds),
                efficiency_vs_random: None,
                median_seconds,
            }
        })
        .collect();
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

/// Writes `summary.csv`.
pub fn write_summary(path: &Path, scene: &str, summary: &[SummaryRow]) -> Result<()> {
    write_atomically(path, |w| {
        let io = |e| Error::io(path, e);
        writeln!(
            w,
            "scene,sampler,samples,spp,runs,mean_seconds,mean_mse,efficiency,efficiency_vs_random,median_seconds"
        )
        .map_err(io)?;
        for s in summary {
            writeln!(
                w,
                "{scene},{},{},{},{},{},{},{},{},{}",
                s.sampler,
                s.samples,
                s.spp,
                s.runs,
                s.mean_seconds,
                s.mean_mse,
                s.efficiency,
                s.efficiency_vs_random
                    .map_or(String::new(), |v| v.to_string()),
                s.median_seconds
            )
            .map_err(io)?;
        }
        Ok(())
    })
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
