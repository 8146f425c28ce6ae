//! How the estimator hands its rays to a backend: one ray at a time, one point's rays at a
//! time, or whole batches.
//!
//! Rays are generated point-major (a point's samples consecutive, in sample order) and traced
//! in that order; their results are summed in one fixed order whatever the mode, so every mode
//! gives the same bytes.

use std::fmt;
use std::str::FromStr;

/// How rays are submitted to the backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum QueryMode {
    /// One scalar query per ray (`rtcIntersect1` / `rtcOccluded1` on Embree).
    Single,
    /// One batch per point: a point's own samples form its packets.
    Packet,
    /// Whole batches (a tile of pixels or a chunk of points), point-major.
    #[default]
    Stream,
}

impl QueryMode {
    /// Every mode, in the CLI's order.
    pub const ALL: [QueryMode; 3] = [QueryMode::Single, QueryMode::Packet, QueryMode::Stream];

    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            QueryMode::Single => "single",
            QueryMode::Packet => "packet",
            QueryMode::Stream => "stream",
        }
    }
}

impl fmt::Display for QueryMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for QueryMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        QueryMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown query mode `{s}` (expected single, packet or stream)"))
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::backend::BackendConfig;
    use crate::backend::brute::BruteForceBackend;
    use crate::estimator::{Estimator, EstimatorConfig, Rho, SurfacePoint};
    use crate::internals::testing::random_soup;
    use crate::sampling::{SampleCount, StratifiedSampler};

    #[test]
    fn every_mode_gives_the_same_bits() {
        let mesh = Arc::new(random_soup(120, 5, 1.0));
        let backend = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
        let points: Vec<SurfacePoint> = (0..40)
            .map(|i| {
                let t = (i * 31 % mesh.num_triangles()) as u32;
                let [a, b, c] = mesh.triangle(t);
                let ng = mesh.face_normal(t);
                let p = (a + b + c) / 3.0;
                SurfacePoint {
                    id: i as u64,
                    p,
                    n: ng,
                    leave_dir: ng,
                    own: Default::default(),
                }
            })
            .collect();
        let sampler = StratifiedSampler::new(SampleCount::grid(3, 4), 1);
        for rho in [Rho::Sqrt, Rho::Step] {
            let base = EstimatorConfig::new(rho, 0.8).unwrap();
            let run = |config: EstimatorConfig| {
                let mut e = Estimator::new(&backend, &sampler, config, mesh.spawn_rule());
                let mut out = vec![0.0; points.len()];
                e.estimate_batch(&points, &mut out);
                out.iter().map(|v| v.to_bits()).collect::<Vec<u32>>()
            };
            let want = run(base.with_queries(QueryMode::Single));
            assert!(want.iter().any(|&v| f32::from_bits(v) < 1.0));
            for mode in QueryMode::ALL {
                assert_eq!(run(base.with_queries(mode)), want, "{rho:?} {mode}");
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for m in QueryMode::ALL {
            assert_eq!(m.name().parse::<QueryMode>(), Ok(m));
        }
        assert!("bundle".parse::<QueryMode>().is_err());
        assert_eq!(QueryMode::default(), QueryMode::Stream);
    }
}
