//! Adaptive sampling: a stopping rule around any sampler. A point takes its samples in
//! rounds that keep its sampler's structure ([`Structure`]), and stops as soon as the
//! confidence interval of its estimate is narrow enough, or at the last round.
//!
//! **Rounds.** Samples come in rounds of the same shape for every point, so the points still
//! active after a round are traced together as one stream:
//! - a sequence sampler (Halton, Sobol) takes [`REPLICATES`] independent randomisations of its
//!   sequence, each a prefix that doubles every round (of a power-of-two length for Sobol);
//! - a grid sampler (systematic, stratified) takes whole grids, each a fresh randomisation, at
//!   least 4, their number doubling every round;
//! - uniform random takes more samples, their number doubling every round.
//!
//! **The interval.** The estimate is the mean of all of a point's samples. Its standard error
//! comes from independent, identically distributed parts of it: the replicates' means for a
//! sequence, the grids' means for a grid, the samples for random. With `k` parts of sample
//! variance s², the half-width is `t(k − 1, C) · s / √k`, Student's t quantile at the
//! confidence C; this assumes the parts' means are close to normal, which holds well for
//! means of many samples and is checked by the coverage tests and the study.
//!
//! **What no sample saw.** A point whose samples all missed a thin occluder has s = 0 and
//! would stop at once, confidently wrong. Every interval is therefore at least
//! `ln(1 / (1 − C)) · range / N` for N samples: the largest share of the weighted hemisphere
//! that N independent directions all miss with probability 1 − C (the "rule of three" at 95%),
//! times the range of one sample's value. It assumes the sampler puts its directions at least
//! as evenly as independent ones, which every sampler here does.
//! For uniform random sampling the bound is added to the Student-t half-width rather than
//! taken as a floor (the form of an empirical Bernstein bound): single samples can be skewed
//! (a few hits of a slit of sky), which shortens the t interval exactly when the mean is off.
//! No point can stop before that bound is within the target (3/ERR samples at 95%), so the
//! first check waits for that count, rounded up to the sampler's rounds.
//!
//! Every decision depends on the point's own samples only, so the bytes are the same at any
//! thread count, tile order and shard split.

mod student;
#[cfg(test)]
mod tests;

use std::ops::Range;

use glam::Vec3;

pub use student::{normal_quantile, t_quantile};

use super::{Estimator, MAX_BATCH_RAYS, SurfacePoint, directions, kernel};
use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::sampling::{HemisphereSampler, MAX_SAMPLES_PER_POINT, Structure};

/// Independent randomisations a sequence sampler's point takes, whose spread gives the error:
/// more make the interval's t factor smaller (3.18 for 4 at 95%, 2.36 for 8), fewer keep each
/// replicate's low-discrepancy prefix longer. The floor decides most stops (see the module
/// docs), so the longer prefixes win: on the kitchen at 0.02, Sobol's RMSE is 0.0030 with 4
/// replicates against 0.0038 with 8 for the same samples (benches/RESULTS.md).
pub const REPLICATES: u32 = 4;

/// Whole grids a grid sampler's point takes before its first check.
pub const MIN_GRIDS: u32 = 4;

/// What adaptive sampling aims for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveConfig {
    /// The half-width of the confidence interval each estimate aims for, in obscurance units.
    pub target: f32,
    /// The confidence level of the interval, in (0, 1).
    pub confidence: f32,
    /// Samples every point takes before its first check (rounded up to the first round).
    pub min_samples: u32,
    /// Samples no point takes more of (the last round is the largest within it).
    pub max_samples: u32,
}

impl AdaptiveConfig {
    /// The default confidence level.
    pub const DEFAULT_CONFIDENCE: f32 = 0.95;
    /// The default minimum sample count.
    pub const DEFAULT_MIN_SAMPLES: u32 = 16;
    /// The default maximum sample count.
    pub const DEFAULT_MAX_SAMPLES: u32 = 1024;

    /// A checked configuration aiming for half-width `target` with the default confidence
    /// and sample counts.
    pub fn new(target: f32) -> Result<Self> {
        let config = AdaptiveConfig {
            target,
            confidence: Self::DEFAULT_CONFIDENCE,
            min_samples: Self::DEFAULT_MIN_SAMPLES,
            max_samples: Self::DEFAULT_MAX_SAMPLES,
        };
        config.check()?;
        Ok(config)
    }

    /// Checks every field's range.
    pub fn check(&self) -> Result<()> {
        if !(self.target.is_finite() && self.target > 0.0) {
            return Err(Error::invalid_field(
                "target",
                self.target,
                "must be finite and greater than 0",
            ));
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(Error::invalid_field(
                "confidence",
                self.confidence,
                "must lie strictly between 0 and 1",
            ));
        }
        if self.min_samples == 0 {
            return Err(Error::invalid_field("min_samples", 0, "must be at least 1"));
        }
        if self.max_samples < self.min_samples || self.max_samples > MAX_SAMPLES_PER_POINT {
            return Err(Error::invalid_field(
                "max_samples",
                self.max_samples,
                format!(
                    "must lie between min_samples ({}) and {MAX_SAMPLES_PER_POINT}",
                    self.min_samples
                ),
            ));
        }
        Ok(())
    }
}

/// One point's adaptive estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptiveEstimate {
    /// The estimate: the mean of the point's samples.
    pub value: f32,
    /// Samples it took.
    pub samples: u32,
    /// The half-width of its confidence interval.
    pub half_width: f32,
}

/// One round: replicates `replicates` of every active point each take samples
/// `first .. first + take`.
#[derive(Clone, Debug, PartialEq)]
struct Round {
    replicates: Range<u32>,
    first: u32,
    take: u32,
    /// A point's samples after the round.
    samples: u32,
    /// Student's t quantile for the parts after the round.
    t: f64,
}

/// The rounds of a configuration for a sampler's [`Structure`]: built once per job, shared by
/// every thread.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveSchedule {
    structure: Structure,
    rounds: Vec<Round>,
    target: f64,
    /// `ln(1 / (1 − C))`: the unseen-share bound's numerator.
    unseen: f64,
}

impl AdaptiveSchedule {
    /// The rounds `config` takes with a sampler of `structure`, or an error where
    /// `config.max_samples` cannot hold the structure's first round.
    pub fn new(config: &AdaptiveConfig, structure: Structure) -> Result<Self> {
        config.check()?;
        let (min, max) = (config.min_samples, config.max_samples);
        let confidence = f64::from(config.confidence);
        let unseen = -(1.0 - confidence).ln();
        // No point can stop before its unseen-share bound is within the target, so the first
        // check waits for that many samples (for values in [0, 1]), or for max.
        let bound = (unseen / f64::from(config.target))
            .ceil()
            .min(f64::from(max)) as u32;
        // Parts (replicates, grids or samples) and samples per part of each round's end.
        let (part, parts_per_round): (u32, Vec<(u32, u32)>) = match structure {
            Structure::Independent => {
                if max < 2 {
                    return Err(too_few(max, 2, "a spread needs two samples"));
                }
                let first = min.max(bound).max(2);
                (1, doubling(first, max, true).map(|n| (n, 1)).collect())
            }
            Structure::Sequence { power_of_two } => {
                let round_up = |n: u32| {
                    let per = n.div_ceil(REPLICATES);
                    if power_of_two {
                        per.next_power_of_two()
                    } else {
                        per
                    }
                };
                let cap = max / REPLICATES;
                let least = round_up(min);
                if least > cap {
                    return Err(too_few(max, least * REPLICATES, "its replicates"));
                }
                let largest = match power_of_two {
                    true => 1 << cap.ilog2(),
                    false => cap,
                };
                let per = round_up(bound).clamp(least, largest.max(least));
                let lengths = doubling(per, cap, !power_of_two);
                (REPLICATES, lengths.map(|n| (REPLICATES, n)).collect())
            }
            Structure::Grid { samples } => {
                let least = min.div_ceil(samples).max(MIN_GRIDS);
                let cap = max / samples;
                if least > cap {
                    return Err(too_few(max, least * samples, "its first grids"));
                }
                let first = bound.div_ceil(samples).clamp(least, cap);
                (
                    samples,
                    doubling(first, cap, true).map(|g| (g, samples)).collect(),
                )
            }
        };
        let mut rounds = Vec::new();
        let mut done = (0u32, 0u32);
        for (parts, per) in parts_per_round {
            let round = match structure {
                Structure::Sequence { .. } => Round {
                    replicates: 0..REPLICATES,
                    first: done.1,
                    take: per - done.1,
                    samples: parts * per,
                    t: t_quantile(parts - 1, confidence),
                },
                Structure::Grid { .. } => Round {
                    replicates: done.0..parts,
                    first: 0,
                    take: part,
                    samples: parts * per,
                    t: t_quantile(parts - 1, confidence),
                },
                Structure::Independent => Round {
                    replicates: 0..1,
                    first: done.0,
                    take: parts - done.0,
                    samples: parts,
                    t: t_quantile(parts - 1, confidence),
                },
            };
            done = (parts, per);
            rounds.push(round);
        }
        Ok(AdaptiveSchedule {
            structure,
            rounds,
            target: f64::from(config.target),
            unseen,
        })
    }

    /// Samples every point takes before its first check: the configuration's minimum, raised
    /// to the count whose unseen-share bound is within the target where that is more.
    pub fn min_samples(&self) -> u32 {
        self.rounds[0].samples
    }

    /// Samples a point takes that never meets the target.
    pub fn max_samples(&self) -> u32 {
        self.rounds[self.rounds.len() - 1].samples
    }

    /// The sample count after each round.
    pub fn round_samples(&self) -> impl Iterator<Item = u32> + '_ {
        self.rounds.iter().map(|r| r.samples)
    }

    /// The half-width of a point's interval after `round`, for sample values in `[0, range]`.
    fn half_width(&self, state: &PointState, round: &Round, range: f64) -> f64 {
        let n = f64::from(state.samples);
        let mean = state.sum / n;
        let var_of_mean = match self.structure {
            Structure::Independent => (state.sq - n * mean * mean) / (n - 1.0) / n,
            Structure::Grid { samples } => {
                let k = n / f64::from(samples);
                (state.sq - k * mean * mean) / (k - 1.0) / k
            }
            Structure::Sequence { .. } => {
                let k = f64::from(REPLICATES);
                let per = n / k;
                let ss: f64 = state.rep.iter().map(|&s| (s / per - mean).powi(2)).sum();
                ss / (k - 1.0) / k
            }
        };
        let (spread, unseen) = (
            round.t * var_of_mean.max(0.0).sqrt(),
            self.unseen * range / n,
        );
        match self.structure {
            // Single samples of a [0, range] value can be skewed (a few hits of a slit of
            // sky), which shortens the Student-t interval exactly when the mean is off: the
            // unseen-share term is added, as in an empirical Bernstein bound.
            Structure::Independent => spread + unseen,
            _ => spread.max(unseen),
        }
    }
}

/// `first, 2·first, 4·first, …` up to `cap`, ending with `cap` itself where `to_cap` and the
/// doubling does not reach it exactly.
fn doubling(first: u32, cap: u32, to_cap: bool) -> impl Iterator<Item = u32> {
    let mut v: Vec<u32> = std::iter::successors(Some(first), |&n| n.checked_mul(2))
        .take_while(|&n| n <= cap)
        .collect();
    if to_cap && v.last().is_some_and(|&n| n < cap) {
        v.push(cap);
    }
    v.into_iter()
}

fn too_few(max: u32, needed: u32, what: &str) -> Error {
    Error::invalid_field(
        "max_samples",
        max,
        format!("the sampler takes at least {needed} samples per point ({what})"),
    )
}

/// What a point's samples so far add up to.
#[derive(Clone, Copy, Debug, Default)]
struct PointState {
    samples: u32,
    /// Sum of every sample's value.
    sum: f64,
    /// Sum of the squared parts: the samples (independent) or the grids' means (grid).
    sq: f64,
    /// Sum of each replicate's samples (sequence).
    rep: [f64; REPLICATES as usize],
}

impl PointState {
    /// Adds one replicate's `take` samples of this round, summing to `sum` and their squares
    /// to `sq`.
    fn add(&mut self, structure: Structure, replicate: u32, take: u32, sum: f64, sq: f64) {
        self.samples += take;
        self.sum += sum;
        match structure {
            Structure::Independent => self.sq += sq,
            Structure::Grid { samples } => {
                let m = sum / f64::from(samples);
                self.sq += m * m;
            }
            Structure::Sequence { .. } => self.rep[replicate as usize] += sum,
        }
    }
}

impl<B: RayBackend, S: HemisphereSampler> Estimator<'_, B, S> {
    /// The adaptive estimate of each point, written to `out` (same length): each point takes
    /// `schedule`'s rounds until its interval is within the target or the rounds run out. The
    /// active points' rays of a round are traced together in batches of whole replicates, and
    /// every sum is taken in one fixed order, so each point's result depends on its own samples
    /// only.
    pub fn estimate_batch_adaptive(
        &mut self,
        points: &[SurfacePoint],
        schedule: &AdaptiveSchedule,
        out: &mut [AdaptiveEstimate],
    ) {
        debug_assert_eq!(points.len(), out.len());
        debug_assert_eq!(schedule.structure, self.sampler.structure());
        let range = match self.warp {
            directions::Warp::UniformCosine { scale, .. } => f64::from(scale),
            _ => 1.0,
        };
        let origins: Vec<Vec3> = points.iter().map(|p| self.origin(p)).collect();
        let mut states = vec![PointState::default(); points.len()];
        let mut active: Vec<usize> = (0..points.len()).collect();
        let last = schedule.rounds.len() - 1;
        for (k, round) in schedule.rounds.iter().enumerate() {
            self.trace_round(
                points,
                &origins,
                &active,
                round,
                schedule.structure,
                &mut states,
            );
            active.retain(|&i| {
                let state = &states[i];
                let half_width = schedule.half_width(state, round, range);
                let done = half_width <= schedule.target || k == last;
                if done {
                    out[i] = AdaptiveEstimate {
                        value: (state.sum / f64::from(state.samples)) as f32,
                        samples: state.samples,
                        half_width: half_width as f32,
                    };
                }
                !done
            });
            if active.is_empty() {
                break;
            }
        }
    }

    /// Traces one round for the `active` points and adds each replicate's sums to its point's
    /// state.
    fn trace_round(
        &mut self,
        points: &[SurfacePoint],
        origins: &[Vec3],
        active: &[usize],
        round: &Round,
        structure: Structure,
        states: &mut [PointState],
    ) {
        let take = round.take as usize;
        let squares = structure == Structure::Independent;
        // One entry per (active point, replicate), point-major.
        let mut owners = Vec::with_capacity(active.len() * round.replicates.len());
        for &i in active {
            owners.extend(round.replicates.clone().map(|r| (i, r)));
        }
        let pieces = take.div_ceil(MAX_BATCH_RAYS).max(1);
        let piece = take.div_ceil(pieces);
        let group = (MAX_BATCH_RAYS / piece).max(1);
        let mut batch_points = Vec::with_capacity(group);
        let mut batch_origins = Vec::with_capacity(group);
        let mut batch_replicates = Vec::with_capacity(group);
        for chunk in owners.chunks(group) {
            let mut sums = vec![(0.0f64, 0.0f64); chunk.len()];
            for start in (0..take).step_by(piece) {
                let n = piece.min(take - start);
                batch_points.clear();
                batch_origins.clear();
                batch_replicates.clear();
                for &(i, r) in chunk {
                    batch_points.push(points[i]);
                    batch_origins.push(origins[i]);
                    batch_replicates.push(r);
                }
                self.generate_with(
                    &batch_points,
                    &batch_origins,
                    &batch_replicates,
                    round.first as usize + start,
                    n,
                );
                self.trace(n);
                for (j, s) in sums.iter_mut().enumerate() {
                    let values = &self.distances[j * n..(j + 1) * n];
                    s.0 += kernel::sum(values);
                    if squares {
                        s.1 += values
                            .iter()
                            .map(|&v| f64::from(v) * f64::from(v))
                            .sum::<f64>();
                    }
                }
            }
            for (&(i, r), &(sum, sq)) in chunk.iter().zip(&sums) {
                states[i].add(structure, r, round.take, sum, sq);
            }
        }
    }
}
