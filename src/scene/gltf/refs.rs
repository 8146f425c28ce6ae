//! What a glTF document uses, from its JSON alone: the buffer views something refers to, the
//! buffers those views lie in, and the images a texture shows. What nothing uses is neither
//! read nor written: a buffer no used view lies in, a view nothing names, an image no texture
//! shows.
//!
//! References are found by key wherever they sit, extensions included: a `bufferView` key
//! anywhere outside `bufferViews` names a view, a `buffer` key inside a view names a buffer,
//! a `source` key inside a texture names an image.

use serde_json::Value;

/// Which views, buffers and images a document uses (one flag per element, in order).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Used {
    /// Views something outside `bufferViews` names.
    pub views: Vec<bool>,
    /// Buffers a used view lies in.
    pub buffers: Vec<bool>,
    /// Images a texture shows.
    pub images: Vec<bool>,
}

impl Used {
    /// What `json` uses.
    pub fn of(json: &Value) -> Used {
        let count = |key: &str| json.get(key).and_then(Value::as_array).map_or(0, Vec::len);
        let mut views = vec![false; count("bufferViews")];
        if let Some(object) = json.as_object() {
            for (key, value) in object {
                if key != "bufferViews" {
                    mark(value, "bufferView", &mut views);
                }
            }
        }
        let mut buffers = vec![false; count("buffers")];
        if let Some(list) = json.get("bufferViews").and_then(Value::as_array) {
            for (view, used) in list.iter().zip(&views) {
                if *used {
                    mark(view, "buffer", &mut buffers);
                }
            }
        }
        let mut images = vec![false; count("images")];
        if let Some(textures) = json.get("textures") {
            mark(textures, "source", &mut images);
        }
        Used {
            views,
            buffers,
            images,
        }
    }
}

/// Sets `flags[n]` for every `key: n` in `value`, at any depth.
fn mark(value: &Value, key: &str, flags: &mut [bool]) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                if k == key
                    && let Some(n) = v.as_u64()
                    && let Some(flag) = usize::try_from(n).ok().and_then(|n| flags.get_mut(n))
                {
                    *flag = true;
                }
                mark(v, key, flags);
            }
        }
        Value::Array(list) => list.iter().for_each(|v| mark(v, key, flags)),
        _ => {}
    }
}

/// Replaces every `key: n` in `value`, at any depth, by `map[n]` (indices past `map` are left).
pub(crate) fn renumber(value: &mut Value, key: &str, map: &[Option<usize>]) {
    match value {
        Value::Object(object) => {
            for (k, v) in object.iter_mut() {
                if k == key
                    && let Some(n) = v.as_u64()
                    && let Some(Some(to)) = usize::try_from(n).ok().and_then(|n| map.get(n))
                {
                    *v = Value::from(*to);
                    continue;
                }
                renumber(v, key, map);
            }
        }
        Value::Array(list) => list.iter_mut().for_each(|v| renumber(v, key, map)),
        _ => {}
    }
}

/// The new index of each element kept by `keep` (its rank among the kept), `None` for the
/// dropped.
pub(crate) fn ranks(keep: &[bool]) -> Vec<Option<usize>> {
    let mut next = 0;
    keep.iter()
        .map(|&k| {
            k.then(|| {
                next += 1;
                next - 1
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn uses_are_found_wherever_they_sit() {
        let doc = json!({
            "buffers": [{"byteLength": 4}, {"byteLength": 4}, {"byteLength": 4}],
            "bufferViews": [
                {"buffer": 0, "byteLength": 4},
                {"buffer": 1, "byteLength": 4},
                {"buffer": 2, "byteLength": 4, "extensions": {"X": {"buffer": 0}}}
            ],
            "accessors": [{"bufferView": 0, "sparse": {"indices": {"bufferView": 2}}}],
            "images": [{"uri": "a.png"}, {"uri": "b.png"}, {"uri": "c.png"}],
            "textures": [{"source": 2, "extensions": {"EXT_texture_webp": {"source": 0}}}]
        });
        let used = Used::of(&doc);
        assert_eq!(used.views, [true, false, true]);
        assert_eq!(used.buffers, [true, false, true]);
        assert_eq!(used.images, [true, false, true]);
        let mut doc = doc;
        renumber(&mut doc, "bufferView", &ranks(&used.views));
        assert_eq!(doc["accessors"][0]["sparse"]["indices"]["bufferView"], 1);
    }
}
