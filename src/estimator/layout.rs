//! How the estimator hands its rays to a backend: the query mode (one ray at a time, one
//! point's rays at a time, or whole batches) and, for whole batches, the order of the rays in
//! the batch (its layout).
//!
//! Rays are always generated point-major (a point's samples consecutive, in sample order) and
//! their results are always summed in one fixed order, whatever the mode and layout; a layout is a
//! permutation applied for tracing only. So every mode and layout gives the same bytes.

use std::fmt;
use std::str::FromStr;

use crate::geom::RaySlice;
use crate::sampling::SamplerKind;

/// How rays are submitted to the backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum QueryMode {
    /// One scalar query per ray (`rtcIntersect1` / `rtcOccluded1` on Embree).
    Single,
    /// One batch per point: a point's own samples form its packets.
    Packet,
    /// Whole batches (a tile of pixels or a chunk of points) in the sampler's layout.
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

/// The order of a batch's rays when traced as a stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayLayout {
    /// As generated: a point's samples consecutive, so a packet holds one point's directions.
    PointMajor,
    /// Transposed: sample `k` of every point of the batch, then sample `k + 1`, so a packet
    /// holds neighbouring points' rays into the same grid cell (i, j) of the hemisphere.
    SampleMajor,
    /// Grouped by direction octant (a stable sort, so within an octant the rays keep the
    /// batch's spatial order of origins).
    Octant,
}

impl RayLayout {
    /// Every layout.
    pub const ALL: [RayLayout; 3] = [
        RayLayout::PointMajor,
        RayLayout::SampleMajor,
        RayLayout::Octant,
    ];

    /// The layout a stream uses by default for `sampler`: the fastest measured
    /// (`layout_bench`, round-robin, 2 threads, box and kitchen scenes; numbers in the README's
    /// Performance section). Point-major won for every sampler: sample-major ran 0.88–0.96×
    /// of it for systematic and stratified, octant sorting 0.85–0.99× for random and Halton.
    pub fn default_for(sampler: SamplerKind) -> RayLayout {
        match sampler {
            SamplerKind::Random
            | SamplerKind::Halton
            | SamplerKind::Systematic
            | SamplerKind::Stratified => RayLayout::PointMajor,
        }
    }

    /// The layout's name.
    pub fn name(self) -> &'static str {
        match self {
            RayLayout::PointMajor => "point-major",
            RayLayout::SampleMajor => "sample-major",
            RayLayout::Octant => "octant",
        }
    }
}

impl fmt::Display for RayLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Fills `order` with the trace order of a point-major batch of `rays` holding `points` whole
/// points of `spp` samples each: `order[k]` is the point-major index of the `k`-th ray traced.
/// Returns `false` (and leaves `order` empty) where the layout is the identity.
pub(crate) fn trace_order(
    layout: RayLayout,
    rays: RaySlice<'_>,
    points: usize,
    spp: usize,
    order: &mut Vec<u32>,
) -> bool {
    order.clear();
    match layout {
        RayLayout::PointMajor => false,
        RayLayout::SampleMajor => {
            if points < 2 || points * spp != rays.len() {
                return false;
            }
            order.extend((0..spp).flat_map(|k| (0..points).map(move |p| (p * spp + k) as u32)));
            true
        }
        RayLayout::Octant => {
            let octant = |i: usize| {
                usize::from(rays.dx[i] < 0.0)
                    | usize::from(rays.dy[i] < 0.0) << 1
                    | usize::from(rays.dz[i] < 0.0) << 2
            };
            let mut start = [0u32; 9];
            for i in 0..rays.len() {
                start[octant(i) + 1] += 1;
            }
            for i in 1..9 {
                start[i] += start[i - 1];
            }
            order.resize(rays.len(), 0);
            for i in 0..rays.len() {
                let slot = &mut start[octant(i)];
                order[*slot as usize] = i as u32;
                *slot += 1;
            }
            true
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::geom::{Ray, RayStream};

    fn is_permutation(order: &[u32], n: usize) -> bool {
        let mut seen = vec![false; n];
        order.len() == n
            && order
                .iter()
                .all(|&i| !std::mem::replace(&mut seen[i as usize], true))
    }

    fn rays(n: usize) -> RayStream {
        (0..n)
            .map(|i| {
                let a = i as f32 * 2.39996;
                let d = Vec3::new(a.cos(), a.sin(), ((i * 7) % 5) as f32 - 2.0).normalize();
                Ray::new(Vec3::splat(i as f32), d, 1.0)
            })
            .collect()
    }

    #[test]
    fn sample_major_transposes_whole_points() {
        let r = rays(12);
        let mut order = Vec::new();
        assert!(trace_order(
            RayLayout::SampleMajor,
            r.as_slice(),
            3,
            4,
            &mut order
        ));
        assert_eq!(order, [0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11]);
        assert!(!trace_order(
            RayLayout::SampleMajor,
            r.as_slice().sub(0..11),
            3,
            4,
            &mut order
        ));
        assert!(!trace_order(
            RayLayout::PointMajor,
            r.as_slice(),
            3,
            4,
            &mut order
        ));
        assert!(order.is_empty());
    }

    #[test]
    fn octant_order_groups_directions_and_keeps_origin_order_within_a_group() {
        let r = rays(200);
        let mut order = Vec::new();
        assert!(trace_order(
            RayLayout::Octant,
            r.as_slice(),
            50,
            4,
            &mut order
        ));
        assert!(is_permutation(&order, r.len()));
        let key = |i: u32| {
            let d = r.as_slice().ray(i as usize).dir;
            (
                u8::from(d.z < 0.0) << 2 | u8::from(d.y < 0.0) << 1 | u8::from(d.x < 0.0),
                i,
            )
        };
        assert!(order.windows(2).all(|w| key(w[0]) < key(w[1])));
        let octants: std::collections::HashSet<u8> = order.iter().map(|&i| key(i).0).collect();
        assert!(octants.len() >= 4, "the test rays span several octants");
    }

    #[test]
    fn every_mode_and_layout_gives_the_same_bits() {
        use std::sync::Arc;

        use crate::backend::BackendConfig;
        use crate::backend::brute::BruteForceBackend;
        use crate::backend::brute::tests::random_soup;
        use crate::estimator::{Estimator, EstimatorConfig, Rho, SurfacePoint};
        use crate::sampling::{SampleCount, StratifiedSampler};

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
                }
            })
            .collect();
        let sampler = StratifiedSampler::new(SampleCount::grid(3, 4), 1);
        for rho in [Rho::Sqrt, Rho::Step] {
            let base = EstimatorConfig::new(rho, 0.8).unwrap();
            let run = |config: EstimatorConfig| {
                let mut e = Estimator::new(&backend, sampler.clone(), config, mesh.spawn_floor());
                let mut out = vec![0.0; points.len()];
                e.estimate_batch(&points, &mut out);
                out.iter().map(|v| v.to_bits()).collect::<Vec<u32>>()
            };
            let want = run(base.with_queries(QueryMode::Single));
            assert!(want.iter().any(|&v| f32::from_bits(v) < 1.0));
            for mode in QueryMode::ALL {
                for layout in RayLayout::ALL {
                    let config = base.with_queries(mode).with_layout(Some(layout));
                    assert_eq!(run(config), want, "{rho:?} {mode} {layout}");
                }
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
