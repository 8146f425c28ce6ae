//! The sampler conformance suite: one set of checks run against every sampler kind.

use std::collections::HashSet;

use glam::Vec2;

use super::*;

const SEED: u64 = 7;

fn each_sampler(
    count: SampleCount,
    mut f: impl FnMut(SamplerKind, &mut dyn FnMut(PointId, u32) -> Vec2),
) {
    for kind in SamplerKind::ALL {
        let config = SamplerConfig {
            kind,
            count,
            seed: SEED,
            cp: CpMode::Point,
        };
        with_sampler!(config, |s| {
            let mut s = s;
            f(kind, &mut |point, index| {
                s.start_point(point, index);
                s.next_2d()
            })
        });
    }
}

#[test]
fn values_lie_in_the_unit_square() {
    each_sampler(SampleCount::grid(7, 5), |kind, sample| {
        for point in 0..200 {
            for k in 0..35 {
                let u = sample(point, k);
                assert!(
                    u.x >= 0.0 && u.x < 1.0 && u.y >= 0.0 && u.y < 1.0,
                    "{kind}: {u}"
                );
            }
        }
    });
}

#[test]
fn revisits_in_reverse_order_reproduce_values() {
    each_sampler(SampleCount::grid(4, 4), |kind, sample| {
        let forward: Vec<Vec2> = (0..50u64)
            .flat_map(|p| (0..16).map(move |k| (p, k)))
            .map(|(p, k)| sample(p, k))
            .collect();
        for p in (0..50u64).rev() {
            for k in (0..16).rev() {
                assert_eq!(
                    sample(p, k),
                    forward[p as usize * 16 + k as usize],
                    "{kind}"
                );
            }
        }
    });
}

#[test]
fn fill_2d_matches_next_2d() {
    for kind in SamplerKind::ALL {
        let config = SamplerConfig {
            kind,
            count: SampleCount::grid(3, 5),
            seed: SEED,
            cp: CpMode::Point,
        };
        with_sampler!(config, |s| {
            let mut a = s.clone();
            let mut b = s;
            let mut out = [Vec2::ZERO; 15];
            a.fill_2d(11, 0, &mut out);
            for (k, u) in out.iter().enumerate() {
                b.start_point(11, k as u32);
                assert_eq!(*u, b.next_2d(), "{kind} sample {k}");
            }
            // Across the end of Halton's base-3 table (6561 entries).
            let mut out = [Vec2::ZERO; 40];
            a.fill_2d(12, 6540, &mut out);
            for (k, u) in (6540..).zip(&out) {
                b.start_point(12, k);
                assert_eq!(*u, b.next_2d(), "{kind} sample {k}");
            }
        });
    }
}

#[test]
fn histograms_are_uniform() {
    // χ² over a 10×10 histogram of 16 samples for each of 4000 points; 99 degrees of freedom,
    // so χ² > 150 has probability below 0.1%.
    each_sampler(SampleCount::grid(4, 4), |kind, sample| {
        let mut bins = [0u32; 100];
        let n = 4000u64;
        for p in 0..n {
            for k in 0..16 {
                let u = sample(p, k);
                bins[(u.x * 10.0) as usize + 10 * (u.y * 10.0) as usize] += 1;
            }
        }
        let expected = (n * 16) as f64 / 100.0;
        let chi2: f64 = bins
            .iter()
            .map(|&b| (f64::from(b) - expected).powi(2) / expected)
            .sum();
        assert!(chi2 < 150.0, "{kind}: chi2 = {chi2}");
    });
}

#[test]
fn grid_samplers_put_one_sample_in_each_stratum() {
    for kind in [SamplerKind::Systematic, SamplerKind::Stratified] {
        let (n1, n2) = (6u32, 5u32);
        each_sampler(SampleCount::grid(n1, n2), |k, sample| {
            if k != kind {
                return;
            }
            for p in 0..100 {
                let cells: HashSet<(u32, u32)> = (0..n1 * n2)
                    .map(|i| {
                        let u = sample(p, i);
                        ((u.x * n1 as f32) as u32, (u.y * n2 as f32) as u32)
                    })
                    .collect();
                assert_eq!(cells.len(), (n1 * n2) as usize, "{kind} point {p}");
            }
        });
    }
}

#[test]
fn systematic_grid_spacing_is_exact() {
    let (n1, n2) = (5u32, 3u32);
    let mut s = SystematicSampler::new(SampleCount::grid(n1, n2), SEED);
    for p in 0..100 {
        let xi = s.offset(p);
        for k in 0..n1 * n2 {
            s.start_point(p, k);
            let u = s.next_2d();
            let (i, j) = (k % n1, k / n1);
            // The paper's φ_i = t1(ξ1 + i), sin²θ_j = t2(ξ2 + j).
            assert!((u.x - (xi.x + i as f32) / n1 as f32).abs() <= 1e-7, "{u}");
            assert!((u.y - (xi.y + j as f32) / n2 as f32).abs() <= 1e-7, "{u}");
        }
        // Neighbouring cells are exactly one period apart.
        s.start_point(p, 0);
        let a = s.next_2d();
        s.start_point(p, 1);
        let b = s.next_2d();
        s.start_point(p, n1);
        let c = s.next_2d();
        assert!((b.x - a.x - 1.0 / n1 as f32).abs() < 1e-6);
        assert!((c.y - a.y - 1.0 / n2 as f32).abs() < 1e-6);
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
fn halton_fills_elementary_intervals() {
    // The first 2^a·3^b points put one point in each box of size 2^-a × 3^-b.
    for (a, b) in [(2u32, 1u32), (3, 2), (1, 3), (4, 2)] {
        let (x, y) = (1u32 << a, 3u32.pow(b));
        let n = x * y;
        let boxes: HashSet<(u32, u32)> = (0..n)
            .map(|k| {
                let u = (radical_inverse(2, k), radical_inverse(3, k));
                ((u.0 * x as f32) as u32, (u.1 * y as f32) as u32)
            })
            .collect();
        assert_eq!(boxes.len(), n as usize, "2^{a} x 3^{b}");
    }
}

#[test]
fn halton_gives_each_point_its_own_offset() {
    let s = HaltonSampler::new(16, SEED, CpMode::Point);
    let offsets: HashSet<u32> = (0..1000).map(|p| s.offset(p, 0).to_bits()).collect();
    assert!(offsets.len() > 990);
    let g = HaltonSampler::new(16, SEED, CpMode::Global);
    assert_eq!(g.offset(1, 0), g.offset(999, 0));
    assert_ne!(g.offset(1, 0), g.offset(1, 1));
}

#[test]
fn halton_points_are_rotated_radical_inverses() {
    let mut s = HaltonSampler::new(16, SEED, CpMode::Point);
    for k in 0..16 {
        s.start_point(42, k);
        let u = s.next_2d();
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

#[test]
fn different_seeds_give_different_samples() {
    let mut a = RandomSampler::new(4, 1);
    let mut b = RandomSampler::new(4, 2);
    a.start_point(0, 0);
    b.start_point(0, 0);
    assert_ne!(a.next_2d(), b.next_2d());
}
