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

use super::atomic::PendingFile;
use super::glb::{Bin, write_glb_file};
pub use super::gltf_bake::GltfBake;
use super::gltf_bake::{lightmap_texture, mismatch, value_accessors};
use super::provenance::Provenance;
use crate::error::Result;
use crate::scene::TriangleMesh;
use crate::scene::gltf::GltfSource;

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
