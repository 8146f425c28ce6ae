//! Time to equal error: how long each method (sampler × fixed or adaptive) takes to reach the
//! RMSE of fixed-count Halton at a given count, read off its own curve of mean RMSE against
//! mean time.

use super::report::SummaryRow;

/// The counts of fixed Halton whose RMSE the other methods are timed to.
pub const EQUAL_RMSE_COUNTS: [&str; 2] = ["4x4", "16x16"];

/// The sampler the times are relative to (Halton with one offset per pixel, fixed counts).
pub const BASELINE_SAMPLER: &str = "halton";

/// The time at which the curve `points` (mean seconds, mean RMSE) reaches `rmse`,
/// interpolated linearly in log time and log RMSE between the two points around it, taken in
/// order of time; the first crossing where the curve crosses more than once. `None` where
/// the curve does not reach `rmse` within its points.
pub fn time_at_rmse(points: &[(f64, f64)], rmse: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(t, r)| t > 0.0 && r > 0.0)
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    if rmse <= 0.0 {
        return None;
    }
    if let Some(&(t, _)) = p.iter().find(|&&(_, r)| r == rmse) {
        return Some(t);
    }
    p.windows(2).find_map(|w| {
        let ((t0, r0), (t1, r1)) = (w[0], w[1]);
        let between = (r0 - rmse) * (r1 - rmse) < 0.0;
        between.then(|| {
            let f = (rmse.ln() - r0.ln()) / (r1.ln() - r0.ln());
            (t0.ln() + f * (t1.ln() - t0.ln())).exp()
        })
    })
}

/// Fills every row's `relative_time`: per count of [`EQUAL_RMSE_COUNTS`], the time its
/// method needs to reach fixed Halton's mean RMSE at that count, over fixed Halton's mean
/// time there (`None` without such a Halton row or where the method's curve does not reach
/// it).
pub fn fill_relative_times(summary: &mut [SummaryRow]) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_log_log_and_refuses_outside_the_curve() {
        // RMSE ∝ t^-1/2: 0.1 at 1 s, 0.05 at 4 s; 0.07071 lies at 2 s.
        let curve = [(4.0, 0.05), (1.0, 0.1)];
        let t = time_at_rmse(&curve, 0.1 / 2f64.sqrt()).expect("inside");
        assert!((t - 2.0).abs() < 1e-9, "{t}");
        assert_eq!(time_at_rmse(&curve, 0.1), Some(1.0));
        assert_eq!(time_at_rmse(&curve, 0.2), None);
        assert_eq!(time_at_rmse(&curve, 0.01), None);
        assert_eq!(time_at_rmse(&[(1.0, 0.1)], 0.05), None);
    }
}
