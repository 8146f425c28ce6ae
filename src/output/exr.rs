//! EXR output (channels `Y` and `A`, 32-bit float, and `N`, `E` where sampled adaptively) and the PNG previews: a render's (8-bit,
//! coverage as alpha) and a lightmap's ([`MapPreview`]).

use std::io::{Cursor, Write};
use std::path::Path;

use ::exr::meta::attribute::{AttributeValue, LineOrder, Text};
use ::exr::prelude::{
    Encoding, Image, Layer, LayerAttributes, SpecificChannels, Vec2, WritableImage,
};

use super::atomic::PendingFile;
use super::io::write_error;
use super::png::{PngColor, to_u8, to_u16_be, write_png};
use super::provenance::Provenance;
use crate::error::{Error, Result};
use crate::film::Film;

/// Writes `film` to `path` as an EXR with float channels `Y` (obscurance) and `A` (coverage),
/// and `provenance` as one string attribute `obscurance` of `key=value` lines. Returns the pending file for
/// the caller to commit (with its preview) once everything has been written.
/// A film sampled adaptively ([`Film::adaptive`]) also gets the channels `N` (samples) and
/// `E` (half-width), as [`write_exr_adaptive`] writes them.
pub fn write_exr(path: &Path, film: &Film, provenance: &Provenance) -> Result<PendingFile> {
    if let Some(maps) = &film.adaptive {
        let samples: Vec<f32> = maps.samples.iter().map(|&n| n as f32).collect();
        return write_exr_adaptive(path, film, (&samples, &maps.half_width), provenance);
    }
    let width = film.width as usize;
    let channels = SpecificChannels::build()
        .with_channel("A")
        .with_channel("Y")
        .with_pixel_fn(|p: Vec2<usize>| {
            let i = p.y() * width + p.x();
            (film.a[i], film.y[i])
        });
    let size = (width, film.height as usize);
    let image = Image::from_layer(Layer::new(size, attributes(provenance), ENCODING, channels));
    pending(path, |bytes| image.write().to_buffered(bytes))
}

/// Writes `film` as [`write_exr`] does, with two more float channels: `N`, the samples each
/// pixel took, and `E`, the half-width of its confidence interval (`samples` and `half_width`,
/// one per pixel each).
pub fn write_exr_adaptive(
    path: &Path,
    film: &Film,
    (samples, half_width): (&[f32], &[f32]),
    provenance: &Provenance,
) -> Result<PendingFile> {
    let width = film.width as usize;
    let channels = SpecificChannels::build()
        .with_channel("A")
        .with_channel("E")
        .with_channel("N")
        .with_channel("Y")
        .with_pixel_fn(|p: Vec2<usize>| {
            let i = p.y() * width + p.x();
            (film.a[i], half_width[i], samples[i], film.y[i])
        });
    let size = (width, film.height as usize);
    let image = Image::from_layer(Layer::new(size, attributes(provenance), ENCODING, channels));
    pending(path, |bytes| image.write().to_buffered(bytes))
}

/// Writes a `width × height` EXR of float channels `R`, `G`, `B` and `A` (row-major, one value
/// per pixel each), with `provenance` recorded as [`write_exr`] records it.
pub fn write_exr_rgba(
    path: &Path,
    (width, height): (u32, u32),
    [r, g, b, a]: [&[f32]; 4],
    provenance: &Provenance,
) -> Result<PendingFile> {
    let w = width as usize;
    let channels = SpecificChannels::build()
        .with_channel("A")
        .with_channel("B")
        .with_channel("G")
        .with_channel("R")
        .with_pixel_fn(|p: Vec2<usize>| {
            let i = p.y() * w + p.x();
            (a[i], b[i], g[i], r[i])
        });
    let size = (w, height as usize);
    let image = Image::from_layer(Layer::new(size, attributes(provenance), ENCODING, channels));
    pending(path, |bytes| image.write().to_buffered(bytes))
}

/// Increasing line order: with exr's default (unspecified) order its parallel compressor
/// writes blocks as they finish, so the same image gave other bytes.
const ENCODING: Encoding = Encoding {
    line_order: LineOrder::Increasing,
    ..Encoding::FAST_LOSSLESS
};

/// The pending file at `path` holding what `encode` writes: the whole EXR is encoded in
/// memory first (the encoder seeks), then written.
fn pending(
    path: &Path,
    encode: impl FnOnce(&mut Cursor<Vec<u8>>) -> ::exr::error::UnitResult,
) -> Result<PendingFile> {
    PendingFile::write(path, |w| {
        let mut bytes = Cursor::new(Vec::new());
        encode(&mut bytes).map_err(|e| exr_error(path, e.to_string()))?;
        w.write_all(bytes.get_ref()).map_err(write_error(path))
    })
}

fn exr_error(path: &Path, message: String) -> Error {
    Error::Exr {
        path: path.to_owned(),
        message,
    }
}

/// The layer's attributes: its name, the software, and `provenance` as one text attribute.
fn attributes(provenance: &Provenance) -> LayerAttributes {
    let mut attributes = LayerAttributes::named("obscurance");
    attributes.software_name = Some(Text::from(concat!(
        "obscurance ",
        env!("CARGO_PKG_VERSION")
    )));
    // One attribute, not one per key: exr keeps custom attributes in a HashMap, whose order
    // (and so the file's bytes) would change from run to run. The text is the escaped pairs'
    // UTF-8 bytes (exr's own constructor takes Latin-1 only): any value fits, one line each.
    let text: Vec<String> = super::provenance::entries(provenance)
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let text = Text::from_slice_unchecked(text.join("\n").as_bytes());
    attributes
        .other
        .insert(Text::from("obscurance"), AttributeValue::Text(text));
    attributes
}

/// Writes an 8-bit grey + alpha PNG preview of `film` (obscurance mapped linearly to 0..255,
/// as ambient-occlusion maps are stored; background transparent), with `provenance` as text
/// chunks.
pub fn write_png_preview(path: &Path, film: &Film, provenance: &Provenance) -> Result<PendingFile> {
    let mut data = Vec::with_capacity(film.y.len() * 2);
    for (&y, &a) in film.y.iter().zip(&film.a) {
        data.push(to_u8(y));
        data.push(if a > 0.0 { 255 } else { 0 });
    }
    let size = (film.width, film.height);
    write_png(path, size, PngColor::GreyAlpha, &data, provenance)
}

/// How a lightmap's PNG preview stores the map: every format holds the obscurance linearly
/// (0..1 to the full range, as ambient-occlusion maps are stored and as a GLB's occlusion
/// texture holds it), rows top to bottom.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MapPreview {
    /// 8-bit grey, opaque: a texture as it is used, the padding's dilated values around the
    /// charts and black where neither covered nor padded.
    #[default]
    Grey,
    /// 8-bit grey with the coverage as alpha (255 on covered texels, 0 elsewhere, padding
    /// included), as [`write_png_preview`] writes.
    GreyAlpha,
    /// 16-bit grey, opaque, as [`MapPreview::Grey`] with 256 times the levels.
    Grey16,
}

/// Writes `film` as a lightmap's PNG preview in `format`, with `provenance` as text chunks.
pub fn write_map_preview(
    path: &Path,
    film: &Film,
    format: MapPreview,
    provenance: &Provenance,
) -> Result<PendingFile> {
    let size = (film.width, film.height);
    match format {
        MapPreview::GreyAlpha => write_png_preview(path, film, provenance),
        MapPreview::Grey => {
            let data: Vec<u8> = film.y.iter().map(|&y| to_u8(y)).collect();
            write_png(path, size, PngColor::Grey, &data, provenance)
        }
        MapPreview::Grey16 => {
            let data = to_u16_be(&film.y);
            write_png(path, size, PngColor::Grey16, &data, provenance)
        }
    }
}
