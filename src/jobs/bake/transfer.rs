//! Transfer bakes ("high to low"): the obscurance of high-poly meshes' surface, baked onto a
//! low-poly mesh's vertices or lightmap texels.
//!
//! **Projection.** Each point of the low mesh's work list (a vertex, a texel's point) is
//! projected onto the high meshes by one ray:
//! - without a cage, from the low point pushed out along its normal by the extrusion `E`
//!   (the interpolated vertex normals where the low mesh has them, else its welded smooth
//!   normals, area-weighted by position and interpolated, so that a flat-shaded mesh leaves
//!   no gaps at its hard edges), back along
//!   −normal, accepting hits up to the maximum ray distance `D` past the low surface (ray
//!   length `E + D`): the first high surface met coming from outside, within `E` above the
//!   low surface and `D` below it;
//! - with a cage (a mesh of the low mesh's topology), from the cage point (the same vertex,
//!   or the same barycentrics of the same triangle) towards the low point, up to `D` past it
//!   (where the cage point is the low point, along −normal up to `D`).
//!
//! The first hit is the projected point: its position and barycentrics recomputed from the
//! hit triangle with the shared triangle test (so every backend gives the same point), its
//! normal the high mesh's interpolated shading normal turned to the side the ray came from,
//! its own surface the hit triangle, its random numbers keyed by the low point's key.
//! Projection rays go to the backend as streams of [`PROJECT_CHUNK`] rays, traced in robust
//! mode (Embree's), so that a ray through a shared edge or vertex hits one of its triangles;
//! a ray that misses all the same is cast again from origins moved a few ulps off its line
//! (`retry`), which closes the same gaps for the Rust backends.
//!
//! **Obscurance** is then estimated at the projected points against a second backend over the
//! high meshes (then the low mesh with `occlude_with_low`, then the occluders). An item (a
//! vertex, a texel) is the mean of its points that hit; one none of whose points hit is a
//! *miss*: NaN in the values, written as value 0 and alpha 0.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use super::shard::ShardSpec;
use super::traced::{GeometrySource, add_build, concat, trace};
use super::{BakeTarget, WorkList};
use crate::backend::{BackendInfo, Hit, RayBackend, intersect_triangle};
use crate::error::{Error, Result};
use crate::estimator::SurfacePoint;
use crate::geom::spawn::{self, OwnSurface};
use crate::geom::{Ray, RayStream};
use crate::jobs::dispatch::with_backend_job;
use crate::jobs::{BackendJob, Progress, Sampling, Tracing};
use crate::scene::TriangleMesh;

/// A transfer bake: the values of the high-poly meshes' surface, projected onto the
/// receiver's points.
#[derive(Clone, Debug)]
pub struct Transfer {
    /// The high-poly meshes, traced as one.
    pub from: Vec<GeometrySource>,
    /// A cage with the receiver's topology: rays start at its points instead of at the
    /// extruded receiver.
    pub cage: Option<GeometrySource>,
    /// How far along its normal a receiver point is pushed out before the projection ray is
    /// cast back (without a cage).
    pub extrusion: f32,
    /// How far past the receiver's surface the projection ray reaches.
    pub max_ray_distance: f32,
    /// The receiver occludes too (after the high meshes, before the occluders).
    pub occlude_with_low: bool,
    /// A lightmap's miss map: a PNG of the texels whose projection missed.
    pub miss_map: Option<PathBuf>,
}

/// Projection rays per stream handed to the backend.
pub const PROJECT_CHUNK: usize = 4096;

/// The default extrusion and maximum ray distance: this fraction of the low mesh's
/// bounding-box diagonal.
pub const DEFAULT_RAY_FRACTION: f32 = 0.01;

/// Checks a transfer plan against the low mesh: finite, non-negative distances, a cage of the
/// low mesh's topology, and a miss map only for a whole lightmap.
pub(super) fn check(
    t: &Transfer,
    (path, low): (&Path, &TriangleMesh),
    target: &BakeTarget,
    shard: Option<ShardSpec>,
) -> Result<()> {
    if !(t.extrusion.is_finite() && t.extrusion >= 0.0) {
        return Err(Error::invalid_field(
            "extrusion",
            t.extrusion,
            "must be finite and at least 0",
        ));
    }
    if !(t.max_ray_distance.is_finite() && t.max_ray_distance > 0.0) {
        return Err(Error::invalid_field(
            "max_ray_distance",
            t.max_ray_distance,
            "must be finite and greater than 0",
        ));
    }
    if let Some(cage) = &t.cage {
        let (cv, ct) = (cage.mesh.num_vertices(), cage.mesh.num_triangles());
        let (lv, lt) = (low.num_vertices(), low.num_triangles());
        if (cv, ct) != (lv, lt) {
            return Err(Error::InvalidConfig(format!(
                "{}: a cage needs the mesh's topology: it has {cv} vertices and {ct} triangles, {} has {lv} vertices and {lt} triangles",
                cage.path.display(),
                path.display()
            )));
        }
    }
    if let Some(map) = &t.miss_map {
        if !matches!(target, BakeTarget::Lightmap { .. }) {
            let reason = "a miss map is a lightmap's (per-vertex misses have alpha 0)";
            return Err(Error::invalid_field("miss_map", map.display(), reason));
        }
        if shard.is_some() {
            let reason = "a shard writes no miss map";
            return Err(Error::invalid_field("miss_map", map.display(), reason));
        }
    }
    Ok(())
}

/// The barycentrics `(b1, b2)` of `p` on triangle `[a, b, c]` (projected onto its plane).
fn barycentrics(p: Vec3, [a, b, c]: [Vec3; 3]) -> (f32, f32) {
    let (e1, e2, d) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det == 0.0 || !det.is_finite() {
        return (1.0 / 3.0, 1.0 / 3.0);
    }
    ((d22 * d1 - d12 * d2) / det, (d11 * d2 - d12 * d1) / det)
}

/// The projection ray of each point of `work` (see the module docs).
fn projection_rays(t: &Transfer, low: &TriangleMesh, work: &WorkList) -> Vec<Ray> {
    let k = work.points_per_item.max(1);
    let (e, d) = (t.extrusion, t.max_ray_distance);
    let smooth = low.has_vertex_normals();
    work.points
        .iter()
        .enumerate()
        .map(|(j, point)| {
            // The shading normal where the mesh has vertex normals, else the welded smooth
            // normal the rays leave along (a flat face's normal would leave gaps at its
            // edges: rays through a convex edge graze the neighbouring face).
            let n = if smooth { point.n } else { point.leave_dir };
            let along_normal = |e: f32| Ray::new(point.p + n * e, -n, e + d);
            let Some(cage) = &t.cage else {
                return along_normal(e);
            };
            let from = match point.own {
                OwnSurface::Triangle(tri) => {
                    let (b1, b2) = barycentrics(point.p, low.triangle(tri));
                    let [i0, i1, i2] = low.indices()[tri as usize].map(|i| cage.mesh.vertex(i));
                    (1.0 - b1 - b2) * i0 + b1 * i1 + b2 * i2
                }
                _ => cage.mesh.vertex(work.indices[j / k]),
            };
            let to = point.p - from;
            let len = to.length();
            if !(len > 0.0 && len.is_finite()) {
                return along_normal(0.0);
            }
            Ray::new(from, to / len, len + d)
        })
        .collect()
}

/// The projected point of a ray's hit on `high` (see the module docs), keyed by `id`.
fn projected(high: &TriangleMesh, ray: &Ray, hit: Hit, id: u64) -> SurfacePoint {
    let tri = high.triangle(hit.prim_id);
    let wide = Ray {
        t_min: f32::NEG_INFINITY,
        t_max: f32::INFINITY,
        ..*ray
    };
    // The backend's barycentrics only where the shared test misses an edge it grazed.
    let (b1, b2) = intersect_triangle(&wide, tri[0], tri[1], tri[2])
        .map_or((hit.b1, hit.b2), |(_, b1, b2)| (b1, b2));
    let p = (1.0 - b1 - b2) * tri[0] + b1 * tri[1] + b2 * tri[2];
    let leave_dir = spawn::facing(high.face_normal(hit.prim_id), ray.dir);
    let n = high.shading_normal(hit.prim_id, b1, b2);
    SurfacePoint {
        id,
        p,
        n: if n.dot(leave_dir) < 0.0 { -n } else { n },
        leave_dir,
        own: OwnSurface::Triangle(hit.prim_id),
    }
}

/// A missed projection ray cast again from origins moved a few ulps off its line, in three
/// fixed directions around it, the first hit taken. A ray along a shared edge or through a
/// shared vertex of the high mesh (a low point on a high edge, as where both meshes share a
/// box's edges) can slip between the triangles of a test that is not watertight (the Rust
/// backends'; Embree's robust mode closes these gaps itself); the moved rays hit one of
/// them. Deterministic, and the same on every backend: a ray that hits is never retried.
fn retry<B: RayBackend>(backend: &B, ray: &Ray) -> Option<(Ray, Hit)> {
    let frame = crate::geom::Frame::from_normal(ray.dir);
    let o = ray.origin;
    let ulps = 16.0 * f32::EPSILON * o.abs().max_element().max(ray.t_max);
    let eps = ulps.max(1e-5 * ray.t_max);
    let (c, s) = (-0.5f32, 0.866_025_4f32);
    let offsets = [
        frame.x,
        frame.x * c + frame.y * s,
        frame.x * c - frame.y * s,
    ];
    offsets.iter().find_map(|&d| {
        let moved = Ray {
            origin: o + d * eps,
            ..*ray
        };
        backend.nearest_hit(&moved).map(|h| (moved, h))
    })
}

/// Projects every ray onto the high mesh, in streams of [`PROJECT_CHUNK`].
struct ProjectJob<'a> {
    high: &'a TriangleMesh,
    rays: &'a [Ray],
    ids: &'a [u64],
}

impl BackendJob for ProjectJob<'_> {
    type Output = Vec<Option<SurfacePoint>>;

    fn run<B: RayBackend>(self, backend: &B) -> Result<Self::Output> {
        let mut out = vec![None; self.rays.len()];
        self.rays
            .par_chunks(PROJECT_CHUNK)
            .zip(self.ids.par_chunks(PROJECT_CHUNK))
            .zip(out.par_chunks_mut(PROJECT_CHUNK))
            .for_each_init(
                || (RayStream::default(), Vec::new()),
                |(stream, hits), ((rays, ids), out)| {
                    stream.clear();
                    for ray in rays {
                        stream.push(ray);
                    }
                    hits.clear();
                    hits.resize(rays.len(), None);
                    backend.nearest_hit_stream(stream.as_slice(), hits);
                    for (((o, ray), hit), &id) in out.iter_mut().zip(rays).zip(&*hits).zip(ids) {
                        *o = match hit {
                            Some(h) => Some(projected(self.high, ray, *h, id)),
                            None => retry(backend, ray)
                                .map(|(ray, h)| projected(self.high, &ray, h, id)),
                        };
                    }
                },
            );
        Ok(out)
    }
}

/// A transfer bake of `part`: each item's value, NaN where every point of it missed; and the
/// backends, their build times summed.
pub(super) fn bake(
    t: &Transfer,
    low: &Arc<TriangleMesh>,
    occluders: &[&TriangleMesh],
    run: (Sampling, &Tracing),
    part: &WorkList,
    progress: Progress<'_>,
    cancel: &AtomicBool,
) -> Result<(Vec<f32>, BackendInfo)> {
    let highs: Vec<&TriangleMesh> = t.from.iter().map(|s| &*s.mesh).collect();
    let high = Arc::new(concat(&highs)?);
    let rays = projection_rays(t, low, part);
    let ids: Vec<u64> = part.points.iter().map(|p| p.id).collect();
    let job = ProjectJob {
        high: &high,
        rays: &rays,
        ids: &ids,
    };
    let tracing = run.1;
    // Robust traversal (Embree), so a ray through a shared edge or vertex of the high mesh
    // (a low point lying on it) finds one of its triangles; one ray per point costs little.
    let config = crate::backend::BackendConfig {
        robust: true,
        ..tracing.config.clone()
    };
    let (projected, project_info) = with_backend_job(tracing.kind, high.clone(), &config, job)?;
    let mut traced: Vec<&TriangleMesh> = vec![&high];
    if t.occlude_with_low {
        traced.push(low);
    }
    traced.extend_from_slice(occluders);
    let traced = if traced.len() == 1 {
        high.clone()
    } else {
        Arc::new(concat(&traced)?)
    };
    let hits = WorkList {
        indices: (0..projected.iter().flatten().count() as u32).collect(),
        points: projected.iter().flatten().copied().collect(),
        points_per_item: 1,
    };
    // Progress in items: points finished, divided by the points per item, with their rays.
    let k = part.points_per_item.max(1) as u64;
    let done = AtomicU64::new(0);
    let by_points = |n: u64, rays: u64| {
        let before = done.fetch_add(n, Ordering::Relaxed);
        let items = (before + n) / k - before / k;
        if n > 0 {
            progress(items, rays);
        }
    };
    let run = (run.0, None, run.1);
    let (point_values, info) = trace(traced, run, &hits, &by_points, cancel)?;
    let (point_values, _) = point_values.into_parts();
    let missed_points = projected.len() - hits.len();
    // Never (0, 0), which would mark the start of tracing.
    let missed_items = missed_points as u64 / k;
    if missed_items > 0 {
        progress(missed_items, 0);
    }
    let mut values = Vec::with_capacity(part.len());
    let mut next = point_values.iter();
    for item in projected.chunks(k as usize) {
        let (mut sum, mut count) = (0.0f64, 0u32);
        for _ in item.iter().flatten() {
            sum += f64::from(next.next().copied().unwrap_or(0.0));
            count += 1;
        }
        values.push(match count {
            0 => f32::NAN,
            n => (sum / f64::from(n)) as f32,
        });
    }
    Ok((values, add_build(info, &project_info)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barycentrics_recover_a_point_of_the_triangle() {
        let tri = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 1.0),
        ];
        let p = 0.5 * tri[0] + 0.2 * tri[1] + 0.3 * tri[2];
        let (b1, b2) = barycentrics(p, tri);
        assert!(
            (b1 - 0.2).abs() < 1e-6 && (b2 - 0.3).abs() < 1e-6,
            "{b1} {b2}"
        );
    }
}
