//! The pieces every baked glTF is made of, for a new document and for a kept glTF input
//! (`gltf_keep`) alike: what the bake carries ([`GltfBake`]), the value accessors and the
//! lightmap's texture.

use std::path::Path;

use serde_json::{Value, json};

use super::glb::Bin;
use super::png::PngColor;
use crate::error::{Error, Result};
use crate::film::Film;

/// What a baked glTF carries besides the mesh.
#[derive(Clone, Copy, Debug)]
pub enum GltfBake<'a> {
    /// One obscurance per mesh vertex: `COLOR_0` and `_OBSCURANCE`.
    Vertex(&'a [f32]),
    /// A lightmap bound as every material's `occlusionTexture`.
    Lightmap {
        /// The map (its `y`; rows top to bottom).
        film: &'a Film,
        /// The glTF input's UV set the map was baked over (`TEXCOORD_n`); a mesh written
        /// from another format has only `TEXCOORD_0`, which this then ignores.
        tex_coord: usize,
    },
}

/// An [`Error::InvalidConfig`] naming `path`.
pub(crate) fn mismatch(path: &Path, what: String) -> Error {
    Error::InvalidConfig(format!("{}: {what}", path.display()))
}

/// `COLOR_0` (linear grey, A = 1) and `_OBSCURANCE` accessors of `values`, in `bin`; a
/// transfer bake's miss (NaN) is value 0 with A = 0.
pub(crate) fn value_accessors(bin: &mut Bin, values: &[f32]) -> (usize, usize) {
    let rgba: Vec<f32> = values
        .iter()
        .flat_map(|&v| match v.is_nan() {
            true => [0.0; 4],
            false => {
                let c = v.clamp(0.0, 1.0);
                [c, c, c, 1.0]
            }
        })
        .collect();
    let color = bin.floats(&rgba, 4, "VEC4", false);
    let values: Vec<f32> = values
        .iter()
        .map(|&v| if v.is_nan() { 0.0 } else { v })
        .collect();
    let value = bin.floats(&values, 1, "SCALAR", false);
    (color, value)
}

/// Adds the lightmap's image (a PNG in `bin`), sampler and texture to `doc`; returns the
/// texture's index.
pub(crate) fn lightmap_texture(
    path: &Path,
    doc: &mut Value,
    bin: &mut Bin,
    film: &Film,
) -> Result<usize> {
    let png = grey16_png(path, film)?;
    let view = bin.view(&png, None);
    let len = |key: &str| doc[key].as_array().map_or(0, Vec::len);
    let (image, sampler, texture) = (len("images"), len("samplers"), len("textures"));
    let image_json = json!({ "bufferView": view, "mimeType": "image/png", "name": "obscurance" });
    super::glb::extend(doc, "images", vec![image_json]);
    // Linear filtering, clamped: the padding is what a filter may reach past a chart's edge.
    let sampler_json =
        json!({ "magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071 });
    super::glb::extend(doc, "samplers", vec![sampler_json]);
    let texture_json = json!({ "sampler": sampler, "source": image, "name": "obscurance" });
    super::glb::extend(doc, "textures", vec![texture_json]);
    Ok(texture)
}

/// `film`'s values as a 16-bit grey PNG (rows top to bottom, linear).
fn grey16_png(path: &Path, film: &Film) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let data = super::png::to_u16_be(&film.y);
    let size = (film.width, film.height);
    super::png::encode_png(&mut out, path, size, PngColor::Grey16, &data, &Vec::new())?;
    Ok(out)
}
