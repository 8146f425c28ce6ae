//! Time to equal error: how long each method (sampler × fixed or adaptive) takes to reach the
//! RMSE of fixed-count Halton at a given count, read off its own curve of mean RMSE against
//! mean time.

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
