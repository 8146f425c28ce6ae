//! The image being rendered: obscurance `Y` and coverage `A` per pixel.

/// Largest image edge a render accepts, in pixels.
pub const MAX_IMAGE_EDGE: u32 = 32768;

/// A `width × height` image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Obscurance per pixel (0 on background).
    pub y: Vec<f32>,
    /// 1 where a surface was hit, 0 on background.
    pub a: Vec<f32>,
    /// What adaptive sampling did per pixel, where the image was sampled adaptively.
    pub adaptive: Option<AdaptiveMaps>,
}

/// Per pixel of an adaptively sampled image: the samples taken and the estimated half-width
/// of the confidence interval (both 0 on background).
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveMaps {
    /// Samples each pixel took.
    pub samples: Vec<u32>,
    /// The half-width of each pixel's confidence interval.
    pub half_width: Vec<f32>,
}

impl Film {
    /// A black, empty film.
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Film {
            width,
            height,
            y: vec![0.0; n],
            a: vec![0.0; n],
            adaptive: None,
        }
    }

    /// A black, empty film with empty adaptive maps.
    pub fn new_adaptive(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Film {
            adaptive: Some(AdaptiveMaps {
                samples: vec![0; n],
                half_width: vec![0.0; n],
            }),
            ..Film::new(width, height)
        }
    }

    /// Index of pixel (x, y).
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Mean obscurance over covered pixels (`None` if none is covered).
    pub fn mean_covered(&self) -> Option<f64> {
        let (sum, n) = self
            .y
            .iter()
            .zip(&self.a)
            .filter(|(_, a)| **a > 0.0)
            .fold((0.0f64, 0usize), |(s, n), (y, _)| {
                (s + f64::from(*y), n + 1)
            });
        (n > 0).then(|| sum / n as f64)
    }
}
