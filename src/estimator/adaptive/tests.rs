use super::*;

/// A configuration whose target is loose enough that the unseen-share bound (3/target
/// samples) never decides the first round.
fn config(min: u32, max: u32) -> AdaptiveConfig {
    AdaptiveConfig {
        target: 2.0,
        confidence: 0.95,
        min_samples: min,
        max_samples: max,
    }
}

fn samples(config: &AdaptiveConfig, structure: Structure) -> Vec<u32> {
    AdaptiveSchedule::new(config, structure)
        .expect("schedule")
        .round_samples()
        .collect()
}

#[test]
fn rounds_keep_each_structure() {
    let independent = Structure::Independent;
    assert_eq!(samples(&config(16, 128), independent), [16, 32, 64, 128]);
    assert_eq!(
        samples(&config(10, 100), independent),
        [10, 20, 40, 80, 100]
    );
    assert_eq!(samples(&config(1, 4), independent), [2, 4]);
    // Sequences: 4 replicates; Sobol's prefixes stay powers of two, Halton's may end short.
    let sobol = Structure::Sequence { power_of_two: true };
    assert_eq!(samples(&config(20, 1000), sobol), [32, 64, 128, 256, 512]);
    let halton = Structure::Sequence {
        power_of_two: false,
    };
    assert_eq!(
        samples(&config(24, 1000), halton),
        [24, 48, 96, 192, 384, 768, 1000]
    );
    // Grids: at least 4 whole grids, doubling, ending at the most whole grids within max.
    let grid = Structure::Grid { samples: 9 };
    assert_eq!(samples(&config(16, 300), grid), [36, 72, 144, 288, 297]);
    assert_eq!(samples(&config(50, 300), grid), [54, 108, 216, 297]);
}

/// The first check waits for the count whose unseen-share bound ln(20)/N meets the target:
/// 300 samples at 0.01, rounded to each structure's rounds and held within max.
#[test]
fn the_first_round_waits_for_the_unseen_share_bound() {
    let at = |target, max| AdaptiveConfig {
        target,
        ..config(16, max)
    };
    let first = |c: &AdaptiveConfig, s| samples(c, s)[0];
    let halton = Structure::Sequence {
        power_of_two: false,
    };
    let sobol = Structure::Sequence { power_of_two: true };
    assert_eq!(first(&at(0.01, 1024), Structure::Independent), 300);
    assert_eq!(first(&at(0.01, 1024), halton), 300);
    assert_eq!(first(&at(0.01, 1024), sobol), 512);
    assert_eq!(first(&at(0.01, 1024), Structure::Grid { samples: 16 }), 304);
    assert_eq!(samples(&at(0.01, 1024), sobol), [512, 1024]);
    // Where max is below the bound, every point takes max.
    assert_eq!(samples(&at(0.001, 1024), halton), [1024]);
    assert_eq!(samples(&at(0.001, 1000), sobol), [512]);
    assert_eq!(
        samples(&at(0.001, 100), Structure::Grid { samples: 9 }),
        [99]
    );
    assert_eq!(samples(&at(0.001, 100), Structure::Independent), [100]);
}

#[test]
fn rounds_are_contiguous_replicates() {
    let halton = Structure::Sequence {
        power_of_two: false,
    };
    let s = AdaptiveSchedule::new(&config(16, 64), halton).expect("schedule");
    let spans: Vec<_> = s
        .rounds
        .iter()
        .map(|r| (r.replicates.clone(), r.first, r.take))
        .collect();
    assert_eq!(spans, [(0..4, 0, 4), (0..4, 4, 4), (0..4, 8, 8)]);
    let grid = Structure::Grid { samples: 4 };
    let s = AdaptiveSchedule::new(&config(16, 64), grid).expect("schedule");
    let spans: Vec<_> = s
        .rounds
        .iter()
        .map(|r| (r.replicates.clone(), r.first, r.take))
        .collect();
    assert_eq!(spans, [(0..4, 0, 4), (4..8, 0, 4), (8..16, 0, 4)]);
    // Each round's t is the quantile for its parts.
    assert!((s.rounds[0].t - 3.182_446).abs() < 1e-5);
}

#[test]
fn configurations_out_of_range_are_refused() {
    let grid = Structure::Grid { samples: 16 };
    let err = AdaptiveSchedule::new(&config(16, 32), grid).expect_err("too few");
    assert!(err.to_string().contains("at least 64 samples"), "{err}");
    let seq = Structure::Sequence { power_of_two: true };
    assert!(AdaptiveSchedule::new(&config(1, 3), seq).is_err());
    assert!(AdaptiveSchedule::new(&config(1, 1), Structure::Independent).is_err());
    for bad in [
        AdaptiveConfig {
            target: 0.0,
            ..config(1, 4)
        },
        AdaptiveConfig {
            target: f32::NAN,
            ..config(1, 4)
        },
        AdaptiveConfig {
            confidence: 1.0,
            ..config(1, 4)
        },
        config(0, 4),
        config(8, 4),
        config(1, MAX_SAMPLES_PER_POINT + 1),
    ] {
        assert!(bad.check().is_err(), "{bad:?}");
    }
}

/// The half-width of each structure from its parts, against the formula computed directly.
#[test]
fn half_widths_follow_the_parts_spread() {
    let grid = Structure::Grid { samples: 2 };
    let s = AdaptiveSchedule::new(&config(8, 8), grid).expect("schedule");
    let mut state = PointState::default();
    let grids = [[1.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]];
    for (r, g) in grids.iter().enumerate() {
        state.add(grid, r as u32, 2, g[0] + g[1], 0.0);
    }
    // Grid means 0.5, 1, 0, 0.5: mean 0.5, sample variance 1/6.
    let want = 3.182_446 * (1.0f64 / 6.0 / 4.0).sqrt();
    let got = s.half_width(&state, &s.rounds[0], 1.0);
    assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    // All equal: the unseen-share bound.
    let mut flat = PointState::default();
    for r in 0..4 {
        flat.add(grid, r, 2, 2.0, 0.0);
    }
    let got = s.half_width(&flat, &s.rounds[0], 1.0);
    assert!((got - 20f64.ln() / 8.0).abs() < 1e-6, "{got}");
}
