//! The one PNG encoder: 8-bit grey, grey + alpha or RGB and 16-bit grey images, optionally
//! with provenance as text chunks; to a file ([`write_png`]) or to memory (a GLB's texture).

use std::path::Path;

use super::atomic::PendingFile;
use super::provenance::Provenance;
use crate::error::{Error, Result};

/// The channels and depth of a PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PngColor {
    /// 8-bit grey, one byte a pixel.
    Grey,
    /// 8-bit grey and alpha, two bytes a pixel.
    GreyAlpha,
    /// 8-bit red, green and blue, three bytes a pixel.
    Rgb,
    /// 16-bit grey, two bytes a pixel, big-endian (as PNG stores them).
    Grey16,
}

/// Encodes `data` (rows top to bottom, `color`'s bytes per pixel) as a PNG into `w`, with each
/// provenance pair as a text chunk `obscurance:KEY` (tEXt, or iTXt where a value is not
/// ASCII); `path` names the output in errors.
pub(crate) fn encode_png<W: std::io::Write>(
    w: W,
    path: &Path,
    (width, height): (u32, u32),
    color: PngColor,
    data: &[u8],
    provenance: &Provenance,
) -> Result<()> {
    let png_error = |e: ::png::EncodingError| Error::Png {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let mut encoder = ::png::Encoder::new(w, width, height);
    let (kind, depth) = match color {
        PngColor::Grey => (::png::ColorType::Grayscale, ::png::BitDepth::Eight),
        PngColor::GreyAlpha => (::png::ColorType::GrayscaleAlpha, ::png::BitDepth::Eight),
        PngColor::Rgb => (::png::ColorType::Rgb, ::png::BitDepth::Eight),
        PngColor::Grey16 => (::png::ColorType::Grayscale, ::png::BitDepth::Sixteen),
    };
    encoder.set_color(kind);
    encoder.set_depth(depth);
    // tEXt holds Latin-1 only: where a value has other characters than ASCII every pair goes
    // in an iTXt chunk (UTF-8), all of one kind so that they keep their order.
    let entries: Vec<_> = super::provenance::entries(provenance).collect();
    let ascii = entries.iter().all(|(k, v)| k.is_ascii() && v.is_ascii());
    for (key, value) in entries {
        let (keyword, text) = (format!("obscurance:{key}"), value.into_owned());
        if ascii {
            encoder.add_text_chunk(keyword, text).map_err(png_error)?;
        } else {
            encoder.add_itxt_chunk(keyword, text).map_err(png_error)?;
        }
    }
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(data).map_err(png_error)?;
    writer.finish().map_err(png_error)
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
        encode_png(w, path, (width, height), color, data, provenance)
    })
}

/// A value in [0, 1] to 8 bits, rounded; values outside are clamped.
pub fn to_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// Values in [0, 1] as 16-bit PNG samples (linear, rounded, big-endian; values outside are
/// clamped).
pub fn to_u16_be(values: &[f32]) -> Vec<u8> {
    values
        .iter()
        .flat_map(|&v| ((v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16).to_be_bytes())
        .collect()
}
