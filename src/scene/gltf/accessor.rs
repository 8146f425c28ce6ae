//! Accessor data, read with every range checked: the `gltf` crate's own readers assume
//! `f32` attributes and compute accessor ends with unchecked arithmetic, so the loader reads
//! the bytes itself from the crate's accessor, view and sparse descriptions. Every component
//! type decodes, normalised integers by the glTF formulas (so quantised positions and
//! `u8`/`u16` texture coordinates read as floats).

use gltf::accessor::{Accessor, DataType, Dimensions};

/// Reads the accessor as `count × dims` floats. `what` names it in errors (its JSON path);
/// `max_elements` caps an accessor without a buffer view (all zeros but its sparse values),
/// which no file size bounds.
pub(super) fn read_floats(
    accessor: &Accessor,
    buffers: &[Vec<u8>],
    dims: Dimensions,
    max_elements: u64,
) -> Result<Vec<f32>, String> {
    let kind = accessor.data_type();
    if accessor.dimensions() != dims {
        return Err(format!(
            "accessors[{}] is {:?}, expected {dims:?}",
            accessor.index(),
            accessor.dimensions()
        ));
    }
    let decode = |b: &[u8]| decode(kind, accessor.normalized(), b);
    read(accessor, buffers, dims.multiplicity(), max_elements, decode)
}

/// Reads an index accessor (unsigned bytes, shorts or ints, scalar).
pub(super) fn read_indices(
    accessor: &Accessor,
    buffers: &[Vec<u8>],
    max_elements: u64,
) -> Result<Vec<u32>, String> {
    let kind = accessor.data_type();
    if accessor.dimensions() != Dimensions::Scalar
        || !matches!(kind, DataType::U8 | DataType::U16 | DataType::U32)
    {
        return Err(format!(
            "accessors[{}] is not a scalar of unsigned integers",
            accessor.index()
        ));
    }
    let decode = |b: &[u8]| match kind {
        DataType::U8 => b[0] as u32,
        DataType::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    };
    read(accessor, buffers, 1, max_elements, decode)
}

/// One component's value as a float.
fn decode(kind: DataType, normalized: bool, b: &[u8]) -> f32 {
    match (kind, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        (DataType::I8, false) => b[0] as i8 as f32,
        (DataType::I8, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
        (DataType::U8, false) => b[0] as f32,
        (DataType::U8, true) => b[0] as f32 / 255.0,
        (DataType::I16, false) => i16::from_le_bytes([b[0], b[1]]) as f32,
        (DataType::I16, true) => (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0),
        (DataType::U16, false) => u16::from_le_bytes([b[0], b[1]]) as f32,
        (DataType::U16, true) => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
        (DataType::U32, false) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        (DataType::U32, true) => {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / u32::MAX as f32
        }
    }
}

/// The `count × n` components of `accessor`, sparse substitution applied.
fn read<T: Copy + Default>(
    accessor: &Accessor,
    buffers: &[Vec<u8>],
    n: usize,
    max_elements: u64,
    decode: impl Fn(&[u8]) -> T,
) -> Result<Vec<T>, String> {
    let size = accessor.data_type().size();
    let count = accessor.count();
    let id = accessor.index();
    let mut out;
    match accessor.view() {
        Some(view) => {
            let bytes = slice(&view, accessor.offset(), count, size * n, buffers)
                .map_err(|e| format!("accessors[{id}]: {e}"))?;
            out = Vec::with_capacity(count * n);
            for e in 0..count {
                let start = e * stride(&view, size * n);
                for c in 0..n {
                    out.push(decode(&bytes[start + c * size..]));
                }
            }
        }
        None => {
            if count as u64 > max_elements {
                return Err(format!(
                    "accessors[{id}] has {count} elements but no bufferView, more than the file's size allows"
                ));
            }
            out = vec![T::default(); count * n];
        }
    }
    if let Some(sparse) = accessor.sparse() {
        let k = sparse.count();
        if k > count {
            return Err(format!(
                "accessors[{id}].sparse.count is {k}, more than the accessor's {count} elements"
            ));
        }
        let indices = sparse.indices();
        let index_size = indices.index_type().size();
        let index_bytes = slice(&indices.view(), indices.offset(), k, index_size, buffers)
            .map_err(|e| format!("accessors[{id}].sparse.indices: {e}"))?;
        let values = sparse.values();
        let value_bytes = slice(&values.view(), values.offset(), k, size * n, buffers)
            .map_err(|e| format!("accessors[{id}].sparse.values: {e}"))?;
        for s in 0..k {
            let b = &index_bytes[s * index_size..];
            let target = match index_size {
                1 => b[0] as usize,
                2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
            };
            if target >= count {
                return Err(format!(
                    "accessors[{id}].sparse.indices: element {s} is {target}, beyond the accessor's {count} elements"
                ));
            }
            for c in 0..n {
                out[target * n + c] = decode(&value_bytes[(s * n + c) * size..]);
            }
        }
    }
    Ok(out)
}

/// The element stride in a view: the view's `byteStride`, else tightly packed.
fn stride(view: &gltf::buffer::View, element: usize) -> usize {
    view.stride().unwrap_or(element)
}

/// The bytes of `count` elements of `element` bytes from `offset` in `view` (strided), checked
/// to lie within the view and its buffer. Sparse data is tightly packed, as the
/// specification requires; vertex data follows the view's stride.
fn slice<'b>(
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    element: usize,
    buffers: &'b [Vec<u8>],
) -> Result<&'b [u8], String> {
    let stride = stride(view, element);
    if stride < element {
        return Err(format!(
            "bufferViews[{}].byteStride {stride} is less than the element size {element}",
            view.index()
        ));
    }
    let end = match count {
        0 => Some(offset as u64),
        _ => (stride as u64)
            .checked_mul(count as u64 - 1)
            .and_then(|b| b.checked_add(offset as u64 + element as u64)),
    };
    let length = view.length() as u64;
    match end {
        Some(end) if end <= length => {}
        _ => {
            return Err(format!(
                "{count} elements of {element} bytes from byte {offset} (stride {stride}) lie beyond bufferViews[{}] ({length} bytes)",
                view.index()
            ));
        }
    }
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("buffers[{}] is missing", view.buffer().index()))?;
    let start = view.offset() + offset;
    buffer
        .get(start..view.offset() + length as usize)
        .ok_or_else(|| format!("bufferViews[{}] lies beyond its buffer", view.index()))
}
