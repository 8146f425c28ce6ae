//! The one PNG writer: 8-bit images, optionally with provenance as text chunks.

use std::path::Path;

use super::{PendingFile, Provenance};
use crate::error::{Error, Result};

/// The channels of an 8-bit PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PngColor {
    /// Grey and alpha, two bytes a pixel.
    GreyAlpha,
    /// Red, green and blue, three bytes a pixel.
    Rgb,
}

/// Writes `data` (rows top to bottom, `color`'s bytes per pixel) to a temporary file for
/// `path`, with each provenance pair as a text chunk `obscurance:KEY`. Returns the pending
/// file for the caller to commit.
pub fn write_png(
    path: &Path,
    (width, height): (u32, u32),
    color: PngColor,
    data: &[u8],
    provenance: &Provenance,
) -> Result<PendingFile> {
    PendingFile::write(path, |w| {
        let png_error = |e: ::png::EncodingError| Error::Png {
            path: path.to_owned(),
            message: e.to_string(),
        };
        let mut encoder = ::png::Encoder::new(w, width, height);
        encoder.set_color(match color {
            PngColor::GreyAlpha => ::png::ColorType::GrayscaleAlpha,
            PngColor::Rgb => ::png::ColorType::Rgb,
        });
        encoder.set_depth(::png::BitDepth::Eight);
        for (key, value) in provenance {
            encoder
                .add_text_chunk(format!("obscurance:{key}"), value.clone())
                .map_err(png_error)?;
        }
        let mut writer = encoder.write_header().map_err(png_error)?;
        writer.write_image_data(data).map_err(png_error)?;
        writer.finish().map_err(png_error)
    })
}

/// A value in [0, 1] to 8 bits, rounded; values outside are clamped.
pub fn to_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}
