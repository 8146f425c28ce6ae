//! The sampler conformance suite: one set of checks run against every sampler kind, then the
//! checks of one sampler's own structure.

use std::collections::HashSet;

use glam::Vec2;

use super::halton::TABLED;
use super::*;

const SEED: u64 = 7;

/// Every sampler kind with `count` samples per point (Halton with a fresh offset per point).
fn samplers(count: SampleCount) -> Vec<(SamplerKind, Box<dyn HemisphereSampler>)> {
    SamplerKind::ALL
        .into_iter()
        .map(|kind| {
            let config = SamplerConfig {
                kind,
                count,
                seed: SEED,
                cp: CpMode::Point,
            };
            let s: Box<dyn HemisphereSampler> = with_sampler!(config, |s| Box::new(s));
            (kind, s)
        })
        .collect()
}

/// Samples `first .. first + n` of `point`.
fn fill(s: &dyn HemisphereSampler, point: PointId, first: u32, n: usize) -> Vec<Vec2> {
    let mut out = vec![Vec2::ZERO; n];
    s.fill(point, first, &mut out);
    out
}

/// The bits of each value, so that comparisons are exact (and -0.0 differs from 0.0).
fn bits(u: &[Vec2]) -> Vec<[u32; 2]> {
    u.iter().map(|u| [u.x.to_bits(), u.y.to_bits()]).collect()
}

/// Asserts that `points` put exactly one point in each of the `nx × ny` boxes of the unit
/// square (the elementary intervals of a net), a point counting in the box above it where it
/// lies within `slack` below the box's edge.
fn assert_one_per_box(points: &[Vec2], (nx, ny): (u32, u32), slack: f64, what: &str) {
    assert_eq!(points.len(), (nx * ny) as usize, "{what}");
    let index = |v: f32, n: u32| ((f64::from(v) + slack) * f64::from(n)) as u32;
    let boxes: HashSet<(u32, u32)> = points
        .iter()
        .map(|u| (index(u.x, nx), index(u.y, ny)))
        .collect();
    assert_eq!(boxes.len(), points.len(), "{what}: {nx}x{ny} boxes");
}

#[test]
fn values_lie_in_the_unit_square() {
    for (kind, s) in samplers(SampleCount::grid(7, 5)) {
        let ranges = (0..200).map(|p| (p, 0, 35)).chain([
            (u64::MAX, 0, 35),
            (3, TABLED - 10, 20),
            (4, u32::MAX - 64, 16),
        ]);
        for (point, first, n) in ranges {
            for u in fill(&*s, point, first, n) {
                assert!(
                    (0.0..1.0).contains(&u.x) && (0.0..1.0).contains(&u.y),
                    "{kind}: point {point}: {u}"
                );
            }
        }
    }
}

#[test]
fn revisits_in_reverse_order_reproduce_values() {
    for (kind, s) in samplers(SampleCount::grid(4, 4)) {
        let forward: Vec<Vec<Vec2>> = (0..50).map(|p| fill(&*s, p, 0, 16)).collect();
        for p in (0..50u64).rev() {
            for k in (0..16u32).rev() {
                let one = fill(&*s, p, k, 1);
                assert_eq!(
                    bits(&one),
                    bits(&forward[p as usize][k as usize..][..1]),
                    "{kind}"
                );
            }
            // Any sub-range of a point's samples is the same values.
            let part = fill(&*s, p, 5, 7);
            assert_eq!(bits(&part), bits(&forward[p as usize][5..12]), "{kind}");
        }
    }
}

#[test]
fn histograms_are_uniform() {
    // χ² over a 10×10 histogram of 16 samples for each of 4000 points: 99 degrees of freedom
    // (mean 99, standard deviation 14), so χ² > 150 has probability below 0.1% for uniform
    // samples, while a sampler missing a strip of 1/10 of either axis gives χ² > 6000.
    for (kind, s) in samplers(SampleCount::grid(4, 4)) {
        let mut bins = [0u32; 100];
        let n = 4000u64;
        for p in 0..n {
            for u in fill(&*s, p, 0, 16) {
                bins[(u.x * 10.0) as usize + 10 * (u.y * 10.0) as usize] += 1;
            }
        }
        let expected = (n * 16) as f64 / 100.0;
        let chi2: f64 = bins
            .iter()
            .map(|&b| (f64::from(b) - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < 150.0, "{kind}: chi2 = {chi2}");
    }
}

#[test]
fn every_sampler_keeps_its_elementary_intervals() {
    let (n1, n2) = (6u32, 5u32);
    for (kind, s) in samplers(SampleCount::grid(n1, n2)) {
        match kind {
            // Independent samples have no structure to keep; `histograms_are_uniform` covers
            // them.
            SamplerKind::Random => {}
            // One sample in each of the n1×n2 strata, for every point.
            SamplerKind::Systematic | SamplerKind::Stratified => {
                for p in 0..100 {
                    let points = fill(&*s, p, 0, (n1 * n2) as usize);
                    assert_one_per_box(&points, (n1, n2), 0.0, &format!("{kind} point {p}"));
                }
            }
            // Each run of 2^a·3^b samples starting at a multiple of its length puts one
            // sample in each box of size 2^-a × 3^-b. The offset shifts the boxes, so the
            // unrotated points are checked, through the sampler's table and past its end.
            // A radical inverse is rounded to the nearest f32, so a point on a box's lower
            // edge may lie up to 2^-25 below it: the slack of 1e-6 covers that and stays
            // below the spacing of these points (3^-10 in base 3, 2^-16 in base 2).
            SamplerKind::Halton => {
                let h = HaltonSampler::new(1 << 16, SEED, CpMode::None);
                for (a, b) in [(2u32, 1u32), (3, 2), (1, 3), (4, 2), (0, 4), (5, 0)] {
                    let boxes = (1u32 << a, 3u32.pow(b));
                    let n = boxes.0 * boxes.1;
                    for first in [0, n, TABLED / n * n, 3 * TABLED / n * n] {
                        let points = fill(&h, 0, first, n as usize);
                        let what = format!("halton from {first}");
                        assert_one_per_box(&points, boxes, 1e-6, &what);
                    }
                }
            }
            // Every power-of-two prefix is a (0,m,2)-net: one sample in each box of area 2^-m,
            // of every shape (the sampler's own tests go to 2^12 and past the prefixes).
            SamplerKind::Sobol => {
                for (p, m) in (0..100).flat_map(|p| (0..5).map(move |m| (p, m))) {
                    let points = fill(&*s, p, 0, 1 << m);
                    for a in 0..=m {
                        let what = format!("sobol point {p}");
                        assert_one_per_box(&points, (1 << a, 1 << (m - a)), 0.0, &what);
                    }
                }
            }
        }
    }
}

#[test]
fn different_points_get_different_shifts() {
    for (kind, s) in samplers(SampleCount::grid(4, 4)) {
        let firsts: HashSet<[u32; 2]> = (0..1000).map(|p| bits(&fill(&*s, p, 0, 1))[0]).collect();
        assert!(firsts.len() > 990, "{kind}: {} distinct", firsts.len());
    }
    let s = HaltonSampler::new(16, SEED, CpMode::Point);
    for dim in [0, 1] {
        let offsets: HashSet<u32> = (0..1000).map(|p| s.offset(p, dim).to_bits()).collect();
        assert!(offsets.len() > 990);
    }
    let s = SystematicSampler::new(SampleCount::grid(4, 4), SEED);
    let offsets: HashSet<u32> = (0..1000).map(|p| s.offset(p).x.to_bits()).collect();
    assert!(offsets.len() > 990);
    let g = HaltonSampler::new(16, SEED, CpMode::Global);
    assert_eq!(g.offset(1, 0), g.offset(999, 0));
    assert_ne!(g.offset(1, 0), g.offset(1, 1));
    assert_eq!(bits(&fill(&g, 1, 0, 16)), bits(&fill(&g, 999, 0, 16)));
}

/// Replicate 0 is `fill`; other replicates are fresh randomisations: no two replicates of a
/// point are the same, and their values are uncorrelated.
#[test]
fn replicates_are_independent_randomisations() {
    for (kind, s) in samplers(SampleCount::grid(4, 4)) {
        let replicate = |p: PointId, r: u32| {
            let mut out = vec![Vec2::ZERO; 16];
            s.fill_replicate(p, r, 0, &mut out);
            out
        };
        assert_eq!(bits(&replicate(5, 0)), bits(&fill(&*s, 5, 0, 16)), "{kind}");
        let distinct: HashSet<Vec<[u32; 2]>> = (0..64).map(|r| bits(&replicate(5, r))).collect();
        assert_eq!(distinct.len(), 64, "{kind}");
        // The first sample's x of replicates r and r + 1 over many points: correlation ≈ 0.
        let pairs: Vec<(f64, f64)> = (0..4000)
            .map(|p| {
                (
                    f64::from(replicate(p, 1)[0].x),
                    f64::from(replicate(p, 2)[0].x),
                )
            })
            .collect();
        let n = pairs.len() as f64;
        let (ma, mb) = pairs
            .iter()
            .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
        let cov = pairs.iter().map(|&(x, y)| (x - ma) * (y - mb)).sum::<f64>() / n;
        // Each value has variance 1/12; 4000 pairs give a correlation error of about 0.016.
        assert!(
            (cov * 12.0).abs() < 0.07,
            "{kind}: correlation {}",
            cov * 12.0
        );
    }
}

#[test]
fn different_seeds_give_different_samples() {
    let count = SampleCount::grid(4, 4);
    for kind in SamplerKind::ALL {
        let config = |seed| SamplerConfig {
            kind,
            count,
            seed,
            cp: CpMode::Point,
        };
        let a = with_sampler!(config(1), |s| fill(&s, 0, 0, 16));
        let b = with_sampler!(config(2), |s| fill(&s, 0, 0, 16));
        assert_ne!(bits(&a), bits(&b), "{kind}");
    }
}

/// The digest of every sampler's values on a few ranges (the ends of the Halton and cell
/// tables included). They are the bits every estimate depends on: a change here must bump
/// `estimator::NUMERICS_REVISION` and come with a reason.
#[test]
fn values_are_pinned() {
    fn digest(s: &dyn HemisphereSampler) -> u64 {
        let ranges = [
            (0u64, 0u32, 16usize),
            (1, 0, 16),
            (12345, 3, 40),
            (u64::MAX - 3, 0, 256),
            (77, 16_370, 30),
            (78, 100_000, 20),
            (79, 0, 1),
        ];
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for (point, first, n) in ranges {
            for v in bits(&fill(s, point, first, n)).into_iter().flatten() {
                for b in v.to_le_bytes() {
                    h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
        h
    }
    let halton = [
        (CpMode::Point, 0xabeb_bad0_3146_c91d),
        (CpMode::Global, 0x4ed7_66db_a18e_0e55),
        (CpMode::None, 0x0185_e9d2_26fb_b88f),
    ];
    let grids = [
        ((4, 4), 0x62b2_d2ae_801b_40a4, 0x5276_184a_c595_3fc8),
        ((160, 128), 0xf56a_4d36_2b30_dadf, 0x5dba_f0b0_f59a_05bc),
        ((7, 3), 0x7d7e_09f3_5d22_5a00, 0x4d2a_1b57_0d98_c5e6),
    ];
    for ((n1, n2), systematic, stratified) in grids {
        let count = SampleCount::grid(n1, n2);
        let seed = 99;
        let random = RandomSampler::new(count.total(), seed);
        assert_eq!(digest(&random), 0x3b47_a945_00a3_337a, "random {count}");
        for (cp, want) in halton {
            let s = HaltonSampler::new(count.total(), seed, cp);
            assert_eq!(digest(&s), want, "halton {cp:?} {count}");
        }
        let s = SystematicSampler::new(count, seed);
        assert_eq!(digest(&s), systematic, "systematic {count}");
        let s = StratifiedSampler::new(count, seed);
        assert_eq!(digest(&s), stratified, "stratified {count}");
        let s = SobolSampler::new(count.total(), seed);
        assert_eq!(digest(&s), 0x108e_c09d_7ab2_7cd1, "sobol {count}");
    }
}

#[test]
fn halton_past_its_table_is_the_direct_computation_bit_for_bit() {
    let direct = |s: &HaltonSampler, point: PointId, k: u32| {
        let rotate = |v: f32, offset: f32| {
            let v = v + offset;
            let v = if v >= 1.0 { v - 1.0 } else { v };
            v.clamp(0.0, ONE_MINUS_EPSILON)
        };
        Vec2::new(
            rotate(radical_inverse(2, k), s.offset(point, 0)),
            rotate(radical_inverse(3, k), s.offset(point, 1)),
        )
    };
    let around_the_end = TABLED - 2..TABLED + 3;
    let far_past = [1 << 20, (1 << 20) + 1, 3_000_017, u32::MAX - 64];
    for cp in [CpMode::None, CpMode::Point, CpMode::Global] {
        // A table covering every sample, and one of a single entry.
        for samples in [MAX_SAMPLES_PER_POINT, 1] {
            let s = HaltonSampler::new(samples, SEED, cp);
            for k in around_the_end.clone().chain(far_past) {
                let want = bits(&[direct(&s, 42, k)]);
                assert_eq!(
                    bits(&fill(&s, 42, k, 1)),
                    want,
                    "{cp:?} {samples} sample {k}"
                );
            }
            // One fill across the end.
            let run = fill(&s, 42, TABLED - 2, 5);
            let want: Vec<Vec2> = around_the_end.clone().map(|k| direct(&s, 42, k)).collect();
            assert_eq!(bits(&run), bits(&want), "{cp:?} {samples}");
        }
    }
}

#[test]
fn systematic_grid_spacing_is_exact() {
    let (n1, n2) = (5u32, 3u32);
    let s = SystematicSampler::new(SampleCount::grid(n1, n2), SEED);
    for p in 0..100 {
        let xi = s.offset(p);
        let u = fill(&s, p, 0, (n1 * n2) as usize);
        for (k, u) in (0..).zip(&u) {
            let (i, j) = (k % n1, k / n1);
            // The paper's φ_i = t1(ξ1 + i), sin²θ_j = t2(ξ2 + j).
            assert!((u.x - (xi.x + i as f32) / n1 as f32).abs() <= 1e-7, "{u}");
            assert!((u.y - (xi.y + j as f32) / n2 as f32).abs() <= 1e-7, "{u}");
        }
        // Neighbouring cells are exactly one period apart.
        assert!((u[1].x - u[0].x - 1.0 / n1 as f32).abs() < 1e-6);
        assert!((u[n1 as usize].y - u[0].y - 1.0 / n2 as f32).abs() < 1e-6);
    }
}

#[test]
fn base_2_radical_inverse_matches_the_digit_loop() {
    let digit_loop = |mut index: u32| {
        let (mut reversed, mut scale) = (0u64, 1.0f64);
        while index > 0 {
            reversed = reversed * 2 + u64::from(index & 1);
            scale *= 0.5;
            index >>= 1;
        }
        ((reversed as f64 * scale) as f32).min(ONE_MINUS_EPSILON)
    };
    for k in (0..70_000).chain([u32::MAX - 1, u32::MAX, 1 << 31, (1 << 31) + 1]) {
        assert_eq!(
            radical_inverse(2, k).to_bits(),
            digit_loop(k).to_bits(),
            "{k}"
        );
    }
}

#[test]
fn halton_radical_inverses() {
    assert_eq!(radical_inverse(2, 0), 0.0);
    assert_eq!(radical_inverse(2, 1), 0.5);
    assert_eq!(radical_inverse(2, 2), 0.25);
    assert_eq!(radical_inverse(2, 3), 0.75);
    assert_eq!(radical_inverse(2, 6), 0.375);
    assert_eq!(radical_inverse(3, 1), 1.0 / 3.0);
    assert_eq!(radical_inverse(3, 2), 2.0 / 3.0);
    assert!((radical_inverse(3, 5) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-7);
}

#[test]
fn halton_points_are_rotated_radical_inverses() {
    let s = HaltonSampler::new(16, SEED, CpMode::Point);
    for (k, u) in (0..).zip(fill(&s, 42, 0, 16)) {
        let expect = |base: u32, dim: u32| {
            let v = radical_inverse(base, k) + s.offset(42, dim);
            if v >= 1.0 { v - 1.0 } else { v }
        };
        assert!((u.x - expect(2, 0)).abs() < 1e-6);
        assert!((u.y - expect(3, 1)).abs() < 1e-6);
    }
}

#[test]
fn sample_counts_parse_and_check_grids() {
    assert_eq!(
        "4x4".parse::<SampleCount>().unwrap(),
        SampleCount::grid(4, 4)
    );
    let sixteen: SampleCount = "16".parse().unwrap();
    assert_eq!(sixteen.total(), 16);
    assert_eq!(
        sixteen.for_sampler(SamplerKind::Systematic).unwrap(),
        SampleCount::grid(4, 4)
    );
    let twelve: SampleCount = "12".parse().unwrap();
    assert!(twelve.for_sampler(SamplerKind::Stratified).is_err());
    assert_eq!(twelve.for_sampler(SamplerKind::Halton).unwrap().total(), 12);
    for bad in ["0", "0x4", "abc", "4x", "-3", "5000x5000"] {
        assert!(bad.parse::<SampleCount>().is_err(), "{bad}");
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

    /// A count prints and parses back to itself, grid or plain, exactly when its total is
    /// between 1 and the most allowed; any other total is refused.
    #[test]
    fn sample_counts_round_trip(n1 in 0u32..3000, n2 in 0u32..3000, grid: bool) {
        let count = if grid {
            SampleCount::grid(n1, n2)
        } else {
            SampleCount { n1: n1 * n2, n2: 1, is_grid: false }
        };
        let total = u64::from(n1) * u64::from(n2);
        let parsed = count.to_string().parse::<SampleCount>();
        if (1..=u64::from(MAX_SAMPLES_PER_POINT)).contains(&total) {
            proptest::prop_assert_eq!(parsed, Ok(count));
        } else {
            proptest::prop_assert!(parsed.is_err(), "{count} parsed");
        }
    }
}
