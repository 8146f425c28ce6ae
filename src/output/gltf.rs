//! Baked glTF 2.0 output, always binary (`.glb`): the mesh with the obscurance where glTF has
//! a place for it.
//!
//! - **Per vertex**: every primitive gets `COLOR_0` (float `VEC4`, linear as glTF defines
//!   vertex colours: the obscurance in R, G and B, A = 1) and `_OBSCURANCE` (float `SCALAR`,
//!   the same bits as the PLY's `obscurance`).
//! - **Lightmap**: the map as a 16-bit grey PNG in the binary chunk (rows top to bottom, so
//!   image row 0 is glTF v = 0, which is the mesh's v = 1: the lightmap's texel rows already
//!   run that way), bound to every material's `occlusionTexture` (which reads R) with
//!   `texCoord` naming the UV set baked; primitives without a material get one. Sixteen bits
//!   because the values are linear: eight would leave steps of 1/255 in the dark corners that
//!   matter most. The padding around the charts is in the image as values (no alpha);
//!   texels outside every chart and its padding are 0.
//! - **A glTF input is kept** (see `gltf_keep`): its nodes, materials, textures, attributes
//!   and extensions, with its buffers and URI images moved into the one binary chunk.
//! - **Other inputs** give one node with one mesh: POSITION, NORMAL (the bake's normals),
//!   TEXCOORD_0 where the mesh has UVs (v flipped: glTF's v runs down) and indices.
//!
//! The provenance goes to `asset.extras.obscurance` as an object of strings.

use std::path::Path;

use glam::Vec3;
use serde_json::{Map, Value, json};

use super::glb::{Bin, write_glb_file};
use super::png::PngColor;
use super::{PendingFile, Provenance};
use crate::error::{Error, Result};
use crate::film::Film;
use crate::scene::TriangleMesh;
use crate::scene::gltf::GltfSource;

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

/// Writes `mesh` with `bake` to `path` as a GLB: the glTF `source` it was loaded from with
/// the values added, or, without one, a new document of the mesh with `normals` (one per
/// vertex; zero ones, of vertices no triangle uses, are written as +Z). Returns the pending
/// file for the caller to commit.
pub fn write_gltf(
    path: &Path,
    (mesh, normals): (&TriangleMesh, &[Vec3]),
    source: Option<&GltfSource>,
    bake: GltfBake<'_>,
    provenance: &Provenance,
) -> Result<PendingFile> {
    let nv = mesh.num_vertices();
    if let GltfBake::Vertex(values) = bake
        && values.len() != nv
    {
        return Err(mismatch(
            path,
            format!("{} values for {nv} vertices", values.len()),
        ));
    }
    let (mut doc, data) = match source {
        Some(source) => super::gltf_keep::kept(path, source, nv, bake)?,
        None => {
            if normals.len() != nv {
                let what = format!("{} normals for {nv} vertices", normals.len());
                return Err(mismatch(path, what));
            }
            fresh(path, mesh, normals, bake)?
        }
    };
    let prov: Map<String, Value> = super::provenance::entries(provenance)
        .map(|(k, v)| (k.into_owned(), Value::String(v.into_owned())))
        .collect();
    if !doc["asset"].is_object() {
        doc["asset"] = json!({ "version": "2.0" });
    }
    if !doc["asset"]["extras"].is_object() {
        doc["asset"]["extras"] = json!({});
    }
    doc["asset"]["extras"]["obscurance"] = Value::Object(prov);
    write_glb_file(path, &doc, &data)
}

/// What a bake into a GLB that keeps `source` replaces: the drawn primitives that have a
/// `COLOR_0` (per vertex), or the materials that have an `occlusionTexture` (`lightmap`).
pub fn gltf_replaced(source: &GltfSource, lightmap: bool) -> usize {
    let doc = &source.json;
    if lightmap {
        let materials = doc["materials"].as_array().map_or(&[][..], Vec::as_slice);
        return materials
            .iter()
            .filter(|m| m.get("occlusionTexture").is_some())
            .count();
    }
    let mut drawn: Vec<(usize, usize)> = source
        .instances
        .iter()
        .map(|i| (i.mesh, i.primitive))
        .collect();
    drawn.sort_unstable();
    drawn.dedup();
    drawn
        .iter()
        .filter(|&&(m, p)| {
            doc["meshes"][m]["primitives"][p]["attributes"]
                .get("COLOR_0")
                .is_some()
        })
        .count()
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

/// A new document of `mesh`: one scene, one node, one mesh of one primitive.
fn fresh(
    path: &Path,
    mesh: &TriangleMesh,
    normals: &[Vec3],
    bake: GltfBake<'_>,
) -> Result<(Value, Vec<u8>)> {
    let nv = mesh.num_vertices();
    let mut bin = Bin::after(0, 0);
    let positions: Vec<f32> = (0..nv as u32)
        .flat_map(|i| mesh.vertex(i).to_array())
        .collect();
    let mut attributes = Map::new();
    attributes.insert(
        "POSITION".into(),
        json!(bin.floats(&positions, 3, "VEC3", true)),
    );
    let normals: Vec<f32> = normals
        .iter()
        .flat_map(|&n| if n == Vec3::ZERO { Vec3::Z } else { n }.to_array())
        .collect();
    attributes.insert(
        "NORMAL".into(),
        json!(bin.floats(&normals, 3, "VEC3", false)),
    );
    if let Some(uvs) = mesh.uvs() {
        let uvs: Vec<f32> = uvs.iter().flat_map(|t| [t.x, 1.0 - t.y]).collect();
        attributes.insert(
            "TEXCOORD_0".into(),
            json!(bin.floats(&uvs, 2, "VEC2", false)),
        );
    }
    let mut doc = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("obscurance ", env!("CARGO_PKG_VERSION")),
        },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
    });
    let mut primitive = json!({});
    match bake {
        GltfBake::Vertex(values) => {
            let (color, value) = value_accessors(&mut bin, values);
            attributes.insert("COLOR_0".into(), json!(color));
            attributes.insert("_OBSCURANCE".into(), json!(value));
        }
        GltfBake::Lightmap { film, .. } => {
            let texture = lightmap_texture(path, &mut doc, &mut bin, film)?;
            doc["materials"] = json!([{
                "name": "obscurance",
                "occlusionTexture": { "index": texture, "texCoord": 0 },
            }]);
            primitive["material"] = json!(0);
        }
    }
    primitive["attributes"] = Value::Object(attributes);
    primitive["indices"] = json!(bin.indices(mesh.indices()));
    doc["meshes"] = json!([{ "primitives": [primitive] }]);
    let data = bin.finish(&mut doc);
    Ok((doc, data))
}
