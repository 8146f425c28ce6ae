//! A baked glTF that keeps the input asset: its document as read, every field kept, with
//!
//! - every buffer moved into the one GLB binary chunk (buffer views re-pointed into it) and
//!   every URI image (external file or data URI) embedded through a new buffer view; what
//!   nothing uses ([`refs::Used`]: a view nothing names, a buffer only such views lie in, an
//!   image no texture shows) is left out, and the indices of what remains renumbered;
//! - per vertex: `COLOR_0` and `_OBSCURANCE` on each drawn primitive, from the mesh vertices
//!   its instance covers. A mesh drawn by several nodes gets a copy for each node after the
//!   first, since the nodes' values differ; an existing `COLOR_0` is replaced;
//! - lightmap: the map bound as every material's `occlusionTexture`, and a material holding
//!   only that for the drawn primitives that have none.

use std::collections::HashMap;
use std::path::Path;

use serde_json::{Value, json};

use super::glb::Bin;
use super::gltf_bake::{GltfBake, lightmap_texture, mismatch, value_accessors};
use crate::error::Result;
use crate::scene::gltf::GltfSource;
use crate::scene::gltf::refs::{self, ranks, renumber};

/// `source`'s document with `bake` added, and the binary chunk; `nv` is the loaded mesh's
/// vertex count.
pub(crate) fn kept(
    path: &Path,
    source: &GltfSource,
    nv: usize,
    bake: GltfBake<'_>,
) -> Result<(Value, Vec<u8>)> {
    let mut doc = source.json.clone();
    if !doc.is_object() {
        return Err(mismatch(
            path,
            "the glTF document is not a JSON object".into(),
        ));
    }
    let len = |doc: &Value, key: &str| doc[key].as_array().map_or(0, Vec::len);
    if len(&doc, "buffers") != source.buffers.len() || len(&doc, "images") != source.images.len() {
        let what = format!(
            "the glTF has {} buffers and {} images, {} and {} were loaded",
            len(&doc, "buffers"),
            len(&doc, "images"),
            source.buffers.len(),
            source.images.len()
        );
        return Err(mismatch(path, what));
    }
    let used = refs::Used::of(&doc);
    let images = prune(&mut doc, &used, &source.images);
    let mut bin = Bin::after(len(&doc, "bufferViews"), len(&doc, "accessors"));
    embed_buffers(path, source, &used.buffers, &mut doc, &mut bin)?;
    embed_images(&images, &mut doc, &mut bin);
    for i in &source.instances {
        let end = i.first_vertex as usize + i.vertex_count as usize;
        let drawn = doc["nodes"].get(i.node).is_some()
            && doc["meshes"][i.mesh]["primitives"]
                .get(i.primitive)
                .is_some();
        let count = &doc["accessors"][position_accessor(&doc, i.mesh, i.primitive)]["count"];
        if !drawn || end > nv || count.as_u64() != Some(u64::from(i.vertex_count)) {
            let what = format!(
                "the glTF's mesh {} primitive {} does not match the loaded mesh",
                i.mesh, i.primitive
            );
            return Err(mismatch(path, what));
        }
    }
    match bake {
        GltfBake::Vertex(values) => add_values(source, &mut doc, &mut bin, values),
        GltfBake::Lightmap { film, tex_coord } => {
            let texture = lightmap_texture(path, &mut doc, &mut bin, film)?;
            let occlusion = json!({ "index": texture, "texCoord": tex_coord });
            if let Some(materials) = doc.get_mut("materials").and_then(Value::as_array_mut) {
                for m in materials {
                    m["occlusionTexture"] = occlusion.clone();
                }
            }
            let mut added = None;
            for i in &source.instances {
                let primitive = &doc["meshes"][i.mesh]["primitives"][i.primitive];
                if primitive.get("material").is_some() {
                    continue;
                }
                let index = *added.get_or_insert_with(|| {
                    let material = json!({ "name": "obscurance", "occlusionTexture": occlusion });
                    super::glb::extend(&mut doc, "materials", vec![material]);
                    len(&doc, "materials") - 1
                });
                doc["meshes"][i.mesh]["primitives"][i.primitive]["material"] = json!(index);
            }
        }
    }
    let data = bin.finish(&mut doc);
    Ok((doc, data))
}

/// The index of primitive `p` of mesh `m`'s POSITION accessor (`usize::MAX` where absent,
/// which indexes nothing).
fn position_accessor(doc: &Value, m: usize, p: usize) -> usize {
    doc["meshes"][m]["primitives"][p]["attributes"]["POSITION"]
        .as_u64()
        .map_or(usize::MAX, |a| a as usize)
}

/// Leaves out of `doc` the views and images nothing uses (`used`), renumbering the
/// references to the rest; returns the kept images' loaded bytes, in their new order.
fn prune<'a>(
    doc: &mut Value,
    used: &refs::Used,
    loaded: &'a [Option<(Vec<u8>, String)>],
) -> Vec<&'a Option<(Vec<u8>, String)>> {
    if used.views.iter().any(|u| !u) {
        let map = ranks(&used.views);
        if let Some(views) = doc.get_mut("bufferViews").and_then(Value::as_array_mut) {
            let mut keep = used.views.iter();
            views.retain(|_| keep.next().copied().unwrap_or(true));
        }
        if let Some(object) = doc.as_object_mut() {
            for (key, value) in object.iter_mut() {
                if key != "bufferViews" {
                    renumber(value, "bufferView", &map);
                }
            }
        }
    }
    if used.images.iter().any(|u| !u) {
        let map = ranks(&used.images);
        if let Some(images) = doc.get_mut("images").and_then(Value::as_array_mut) {
            let mut keep = used.images.iter();
            images.retain(|_| keep.next().copied().unwrap_or(true));
            if images.is_empty()
                && let Some(object) = doc.as_object_mut()
            {
                object.remove("images");
            }
        }
        if let Some(textures) = doc.get_mut("textures") {
            renumber(textures, "source", &map);
        }
    }
    loaded
        .iter()
        .zip(&used.images)
        .filter(|(_, u)| **u)
        .map(|(l, _)| l)
        .collect()
}

/// Copies every buffer a kept view lies in (`used`) into `bin` and points the views at their
/// new offsets.
fn embed_buffers(
    path: &Path,
    source: &GltfSource,
    used: &[bool],
    doc: &mut Value,
    bin: &mut Bin,
) -> Result<()> {
    let mut offsets: Vec<Option<u64>> = Vec::with_capacity(source.buffers.len());
    for (i, (data, used)) in source.buffers.iter().zip(used).enumerate() {
        if !used {
            offsets.push(None);
            continue;
        }
        let length = source.json["buffers"][i]["byteLength"].as_u64();
        if length != Some(data.len() as u64) {
            let what = format!(
                "buffers[{i}] was not read (load the asset with its images to keep it whole)"
            );
            return Err(mismatch(path, what));
        }
        offsets.push(Some(bin.append(data) as u64));
    }
    if let Some(views) = doc.get_mut("bufferViews").and_then(Value::as_array_mut) {
        for view in views {
            let buffer = view["buffer"].as_u64().unwrap_or(0) as usize;
            let Some(&Some(base)) = offsets.get(buffer) else {
                let what = format!("a buffer view names buffer {buffer}, which is missing");
                return Err(mismatch(path, what));
            };
            let offset = view["byteOffset"].as_u64().unwrap_or(0);
            view["buffer"] = json!(0);
            view["byteOffset"] = json!(base + offset);
        }
    }
    Ok(())
}

/// The length of the array `doc[key]` (0 where absent).
fn len_of(doc: &Value, key: &str) -> usize {
    doc[key].as_array().map_or(0, Vec::len)
}

/// Moves every URI image's bytes (`loaded`, one per image of `doc`) into `bin` as a buffer
/// view.
fn embed_images(loaded: &[&Option<(Vec<u8>, String)>], doc: &mut Value, bin: &mut Bin) {
    let Some(images) = doc.get_mut("images").and_then(Value::as_array_mut) else {
        return;
    };
    for (image, loaded) in images.iter_mut().zip(loaded) {
        let (Some((bytes, mime)), Some(map)) = (loaded, image.as_object_mut()) else {
            continue;
        };
        map.remove("uri");
        map.insert("bufferView".into(), json!(bin.view(bytes, None)));
        map.insert("mimeType".into(), json!(mime));
    }
}

/// Adds `COLOR_0` and `_OBSCURANCE` to every drawn primitive, copying a mesh for each node
/// that draws it after the first.
fn add_values(source: &GltfSource, doc: &mut Value, bin: &mut Bin, values: &[f32]) {
    // The node that keeps each mesh, and the copy each other node draws.
    let mut owner: HashMap<usize, usize> = HashMap::new();
    let mut copies: HashMap<(usize, usize), usize> = HashMap::new();
    for i in &source.instances {
        let node_owner = *owner.entry(i.mesh).or_insert(i.node);
        let mesh = if node_owner == i.node {
            i.mesh
        } else {
            *copies.entry((i.node, i.mesh)).or_insert_with(|| {
                let copy = source.json["meshes"][i.mesh].clone();
                super::glb::extend(doc, "meshes", vec![copy]);
                let index = len_of(doc, "meshes") - 1;
                doc["nodes"][i.node]["mesh"] = json!(index);
                index
            })
        };
        let first = i.first_vertex as usize;
        let part = &values[first..first + i.vertex_count as usize];
        let (color, value) = value_accessors(bin, part);
        let attributes = &mut doc["meshes"][mesh]["primitives"][i.primitive]["attributes"];
        attributes["COLOR_0"] = json!(color);
        attributes["_OBSCURANCE"] = json!(value);
    }
}
