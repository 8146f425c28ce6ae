//! Error measures of the study: MSE against a reference, per-pixel statistics over runs, and
//! the lag-1 spatial autocorrelation of an error map.

use crate::film::Film;

/// Mean squared difference between `film` and `reference` over the reference's covered
/// pixels (`None` if it covers none).
pub fn mse(film: &Film, reference: &Film) -> Option<f64> {
    let (sum, n) = film
        .y
        .iter()
        .zip(&reference.y)
        .zip(&reference.a)
        .filter(|(_, a)| **a > 0.0)
        .fold((0.0f64, 0usize), |(s, n), ((y, r), _)| {
            let e = f64::from(*y) - f64::from(*r);
            (s + e * e, n + 1)
        });
    (n > 0).then(|| sum / n as f64)
}

/// What an image's pixels did against the reference, over the reference's covered pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageStats {
    /// Mean squared difference from the reference.
    pub mse: f64,
    /// Mean samples per pixel (the fixed count where the image was not adaptive).
    pub mean_samples: f64,
    /// Where the image was adaptive with target `ERR`: the fraction of pixels within `ERR`
    /// of the reference.
    pub coverage: Option<f64>,
    /// Where the image was adaptive: the fraction of pixels within their own interval's
    /// half-width of the reference.
    pub within_half_width: Option<f64>,
}

/// The statistics of `film` against `reference`: `fixed_samples` is the count of a fixed
/// image, `target` the target of an adaptive one (whose film carries its maps). `None` where
/// the reference covers no pixel.
pub fn image_stats(
    film: &Film,
    reference: &Film,
    fixed_samples: u32,
    target: Option<f32>,
) -> Option<ImageStats> {
    let covered: Vec<usize> = (0..reference.a.len())
        .filter(|&i| reference.a[i] > 0.0)
        .collect();
    let n = covered.len() as f64;
    let mse = mse(film, reference)?;
    let err = |i: usize| (f64::from(film.y[i]) - f64::from(reference.y[i])).abs();
    let fraction =
        |within: &dyn Fn(usize) -> bool| covered.iter().filter(|&&i| within(i)).count() as f64 / n;
    let Some(maps) = film.adaptive.as_ref() else {
        return Some(ImageStats {
            mse,
            mean_samples: f64::from(fixed_samples),
            coverage: None,
            within_half_width: None,
        });
    };
    let mean_samples = covered
        .iter()
        .map(|&i| f64::from(maps.samples[i]))
        .sum::<f64>()
        / n;
    Some(ImageStats {
        mse,
        mean_samples,
        coverage: target.map(|t| fraction(&|i| err(i) <= f64::from(t))),
        within_half_width: Some(fraction(&|i| err(i) <= f64::from(maps.half_width[i]))),
    })
}

/// Per-pixel running sums over the runs of one sampler at one sample count.
#[derive(Clone, Debug)]
pub struct PixelStats {
    runs: u32,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    sq_err: Vec<f64>,
}

impl PixelStats {
    /// Empty statistics over `pixels` pixels.
    pub fn new(pixels: usize) -> Self {
        PixelStats {
            runs: 0,
            sum: vec![0.0; pixels],
            sum_sq: vec![0.0; pixels],
            sq_err: vec![0.0; pixels],
        }
    }

    /// Adds one run's image.
    pub fn add(&mut self, film: &Film, reference: &Film) {
        self.runs += 1;
        for (i, (&y, &r)) in film.y.iter().zip(&reference.y).enumerate() {
            let (y, r) = (f64::from(y), f64::from(r));
            self.sum[i] += y;
            self.sum_sq[i] += y * y;
            self.sq_err[i] += (y - r) * (y - r);
        }
    }

    /// Runs added so far.
    pub fn runs(&self) -> u32 {
        self.runs
    }

    /// Per-pixel mean squared error against the reference over the runs.
    pub fn mse_map(&self) -> Vec<f64> {
        let inv = 1.0 / f64::from(self.runs.max(1));
        self.sq_err.iter().map(|s| s * inv).collect()
    }

    /// Per-pixel sample variance over the runs (denominator runs − 1; 0 with fewer than two).
    pub fn variance_map(&self) -> Vec<f64> {
        if self.runs < 2 {
            return vec![0.0; self.sum.len()];
        }
        let n = f64::from(self.runs);
        self.sum
            .iter()
            .zip(&self.sum_sq)
            .map(|(s, q)| ((q - s * s / n) / (n - 1.0)).max(0.0))
            .collect()
    }
}

/// Lag-1 spatial autocorrelation of `values` on a `width`-wide grid, over the pairs of
/// horizontally or vertically adjacent pixels that are both in `mask`:
/// Σ (e_i − ē)(e_j − ē) / pairs ÷ Σ (e_i − ē)² / pixels. About 0 for independent errors, near
/// 1 for errors shared by neighbours. `None` with fewer than two masked pixels or no spread.
pub fn lag1_autocorrelation(values: &[f64], mask: &[bool], width: usize) -> Option<f64> {
    let n = mask.iter().filter(|&&m| m).count();
    if n < 2 || width == 0 {
        return None;
    }
    let mean = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| v)
        .sum::<f64>()
        / n as f64;
    let var = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| (v - mean) * (v - mean))
        .sum::<f64>()
        / n as f64;
    if var <= 0.0 {
        return None;
    }
    let (mut cov, mut pairs) = (0.0f64, 0usize);
    for i in 0..values.len() {
        if !mask[i] {
            continue;
        }
        let right = (i % width + 1 < width).then_some(i + 1);
        let down = (i + width < values.len()).then_some(i + width);
        for j in [right, down].into_iter().flatten() {
            if mask[j] {
                cov += (values[i] - mean) * (values[j] - mean);
                pairs += 1;
            }
        }
    }
    (pairs > 0).then(|| cov / pairs as f64 / var)
}

/// Standard deviation over mean of the masked values (`None` if none or the mean is 0).
pub fn spread(values: &[f64], mask: &[bool]) -> Option<f64> {
    let v: Vec<f64> = values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| *v)
        .collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (!v.is_empty() && mean != 0.0).then(|| var.sqrt() / mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn autocorrelation_tells_smooth_from_alternating() {
        let width = 16;
        let mask = vec![true; width * width];
        let smooth: Vec<f64> = (0..width * width)
            .map(|i| ((i % width) as f64 * 0.3).sin())
            .collect();
        let checker: Vec<f64> = (0..width * width)
            .map(|i| {
                if (i % width + i / width) % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        assert!(lag1_autocorrelation(&smooth, &mask, width).expect("spread") > 0.4);
        let c = lag1_autocorrelation(&checker, &mask, width).expect("spread");
        assert!((c + 1.0).abs() < 1e-9, "checkerboard gives -1, got {c}");
        assert_eq!(lag1_autocorrelation(&[1.0; 4], &[true; 4], 2), None);
        assert_eq!(spread(&[1.0, 3.0, 9.0], &[true, true, false]), Some(0.5));
        assert_eq!(spread(&[1.0], &[false]), None);
    }

    #[test]
    fn mse_and_pixel_statistics() {
        let mut reference = Film::new(2, 1);
        reference.y = vec![0.5, 0.0];
        reference.a = vec![1.0, 0.0];
        let mut a = reference.clone();
        a.y = vec![0.7, 9.0];
        let mut b = reference.clone();
        b.y = vec![0.3, 9.0];
        assert!((mse(&a, &reference).expect("covered") - 0.04).abs() < 1e-6);
        let mut stats = PixelStats::new(2);
        stats.add(&a, &reference);
        stats.add(&b, &reference);
        assert_eq!(stats.runs(), 2);
        assert!((stats.mse_map()[0] - 0.04).abs() < 1e-6);
        assert!((stats.variance_map()[0] - 0.08).abs() < 1e-6);
        let fixed = image_stats(&a, &reference, 16, None).expect("covered");
        assert_eq!((fixed.mean_samples, fixed.coverage), (16.0, None));
    }

    #[test]
    fn coverage_counts_covered_pixels_within_the_target_and_their_interval() {
        let mut reference = Film::new(4, 1);
        reference.y = vec![0.5, 0.5, 0.5, 0.5];
        reference.a = vec![1.0, 1.0, 1.0, 0.0];
        let mut film = Film::new_adaptive(4, 1);
        film.y = vec![0.51, 0.58, 0.45, 0.0];
        if let Some(maps) = &mut film.adaptive {
            maps.samples = vec![16, 64, 32, 0];
            maps.half_width = vec![0.02, 0.1, 0.01, 0.0];
        }
        let s = image_stats(&film, &reference, 0, Some(0.06)).expect("covered");
        assert!((s.mean_samples - 112.0 / 3.0).abs() < 1e-12);
        assert!((s.coverage.expect("adaptive") - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.within_half_width.expect("adaptive") - 2.0 / 3.0).abs() < 1e-12);
    }
}
