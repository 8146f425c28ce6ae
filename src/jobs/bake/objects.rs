//! Self-occlusion by object (`SelfOcclusion::Object` of the bake's geometry): each object of the
//! receiver traced against its own triangles and the occluders only, over a backend built for
//! it; the items keep their keys, so an object's values are those of the object baked alone
//! with the same vertex numbers.

use std::sync::Arc;

use super::traced::{Run, add_build, trace};
use super::{Items, WorkList};
use crate::backend::BackendInfo;
use crate::error::{Error, Result};
use crate::geom::spawn::OwnSurface;
use crate::jobs::Progress;
use crate::scene::TriangleMesh;

/// The receiver's triangles `tris` followed by every occluder triangle, over all the
/// receiver's positions (so vertex ids are unchanged).
fn object_mesh(receiver: &TriangleMesh, tris: &[u32], occluders: &TriangleMesh) -> TriangleMesh {
    let nv = receiver.num_vertices() as u32;
    let positions = (0..nv)
        .map(|i| receiver.vertex(i))
        .chain((0..occluders.num_vertices() as u32).map(|i| occluders.vertex(i)))
        .collect();
    let triangles = tris
        .iter()
        .map(|&t| receiver.indices()[t as usize])
        .chain(occluders.indices().iter().map(|t| t.map(|i| i + nv)))
        .collect();
    TriangleMesh::new(positions, triangles, None)
}

/// Self-occlusion by object: each object's items traced over its own triangles and the
/// occluders.
pub(super) fn by_object(
    receiver: &TriangleMesh,
    occluders: &TriangleMesh,
    run: Run<'_>,
    part: &WorkList,
    progress: Progress<'_>,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<(Items, BackendInfo)> {
    let nt = receiver.num_triangles();
    let tri_object: Vec<u32> = match receiver.triangle_objects() {
        Some(o) => o.to_vec(),
        None => vec![0; nt],
    };
    let mut vertex_object = vec![0u32; receiver.num_vertices()];
    for (tri, &o) in receiver.indices().iter().zip(&tri_object) {
        for &i in tri {
            vertex_object[i as usize] = o;
        }
    }
    let k = part.points_per_item.max(1);
    let item_object = |item: usize| match part.points[item * k].own {
        OwnSurface::Triangle(t) => tri_object[t as usize],
        _ => vertex_object[part.indices[item] as usize],
    };
    let mut objects: Vec<u32> = tri_object.clone();
    objects.sort_unstable();
    objects.dedup();
    let mut values = vec![0.0f32; part.len()];
    let mut estimates = None;
    let mut info: Option<BackendInfo> = None;
    for &object in &objects {
        let tris: Vec<u32> = (0..nt as u32)
            .filter(|&t| tri_object[t as usize] == object)
            .collect();
        // Each receiver triangle's index in the object's mesh.
        let mut local = vec![u32::MAX; nt];
        for (i, &t) in tris.iter().enumerate() {
            local[t as usize] = i as u32;
        }
        let items: Vec<usize> = (0..part.len())
            .filter(|&i| item_object(i) == object)
            .collect();
        if items.is_empty() {
            continue;
        }
        let mut work = WorkList {
            indices: items.iter().map(|&i| part.indices[i]).collect(),
            points: Vec::with_capacity(items.len() * k),
            points_per_item: k,
        };
        for &i in &items {
            work.points
                .extend(part.points[i * k..(i + 1) * k].iter().map(|p| {
                    let mut p = *p;
                    if let OwnSurface::Triangle(t) = p.own {
                        p.own = OwnSurface::Triangle(local[t as usize]);
                    }
                    p
                }));
        }
        let mesh = object_mesh(receiver, &tris, occluders);
        if mesh.num_triangles() != tris.len() + occluders.num_triangles() {
            let what = format!("object {object}: triangles degenerate at its own scale");
            return Err(Error::InvalidConfig(what));
        }
        let (v, i) = trace(Arc::new(mesh), run, &work, progress, cancel)?;
        match v {
            Items::Fixed(v) => {
                for (&item, v) in items.iter().zip(v) {
                    values[item] = v;
                }
            }
            Items::Adaptive(e, rounds) => {
                let all =
                    estimates.get_or_insert_with(|| (vec![Default::default(); part.len()], rounds));
                for (&item, e) in items.iter().zip(e) {
                    all.0[item] = e;
                }
            }
        }
        info = Some(match info {
            Some(prev) => add_build(prev, &i),
            None => i,
        });
    }
    let (items, info) = match (info, estimates) {
        (Some(i), Some((e, rounds))) => (Items::Adaptive(e, rounds), i),
        (Some(i), None) => (Items::Fixed(values), i),
        (None, _) => trace(Arc::new(receiver.clone()), run, part, progress, cancel)?,
    };
    Ok((items, info))
}
