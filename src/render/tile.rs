//! Rendering an obscurance image: rayon over 16×16 tiles, each tile's pixels estimated as one
//! batch.

use rayon::prelude::*;

use super::{Camera, Film};
use crate::backend::RayBackend;
use crate::estimator::{Estimator, EstimatorConfig, SurfacePoint};
use crate::sampling::HemisphereSampler;
use crate::scene::TriangleMesh;

/// Tile edge in pixels.
pub const TILE_SIZE: u32 = 16;

/// One tile's pixel rectangle.
#[derive(Clone, Copy, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// A tile's result: its covered pixels' (index, Y).
struct TileResult {
    pixels: Vec<(usize, f32)>,
}

/// Renders the obscurance seen through `camera` into a `width × height` film. Pixel (x, y) is
/// point `y·width + x` for the sampler, so the image does not depend on threads or tile order.
/// The hemisphere axis is the shading normal and rays leave from the side of the geometric
/// normal that faces the camera.
pub fn render<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Film {
    let tiles: Vec<Tile> = (0..height.div_ceil(TILE_SIZE))
        .flat_map(|ty| {
            (0..width.div_ceil(TILE_SIZE)).map(move |tx| Tile {
                x0: tx * TILE_SIZE,
                y0: ty * TILE_SIZE,
                x1: ((tx + 1) * TILE_SIZE).min(width),
                y1: ((ty + 1) * TILE_SIZE).min(height),
            })
        })
        .collect();
    let spawn_floor = mesh.spawn_floor();
    let results: Vec<TileResult> = tiles
        .par_iter()
        .map_init(
            || {
                (
                    Estimator::new(backend, sampler.clone(), config, spawn_floor),
                    Vec::new(),
                    Vec::new(),
                )
            },
            |(estimator, points, values), tile| {
                render_tile(
                    backend, mesh, camera, width, *tile, estimator, points, values,
                )
            },
        )
        .collect();
    let mut film = Film::new(width, height);
    for result in results {
        for (i, y) in result.pixels {
            film.y[i] = y;
            film.a[i] = 1.0;
        }
    }
    film
}

#[allow(clippy::too_many_arguments)]
fn render_tile<B: RayBackend, S: HemisphereSampler>(
    backend: &B,
    mesh: &TriangleMesh,
    camera: &Camera,
    width: u32,
    tile: Tile,
    estimator: &mut Estimator<'_, B, S>,
    points: &mut Vec<SurfacePoint>,
    values: &mut Vec<f32>,
) -> TileResult {
    points.clear();
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            let ray = camera.ray(x, y);
            let Some(hit) = backend.nearest_hit(&ray) else {
                continue;
            };
            let [a, b, c] = mesh.triangle(hit.prim_id);
            let p = (1.0 - hit.b1 - hit.b2) * a + hit.b1 * b + hit.b2 * c;
            let mut ng = mesh.face_normal(hit.prim_id);
            if ng.dot(ray.dir) > 0.0 {
                ng = -ng;
            }
            let mut n = mesh.shading_normal(hit.prim_id, hit.b1, hit.b2);
            if n.dot(ng) < 0.0 {
                n = -n;
            }
            points.push(SurfacePoint {
                id: u64::from(y) * u64::from(width) + u64::from(x),
                p,
                n,
                ng,
            });
        }
    }
    values.resize(points.len(), 0.0);
    estimator.estimate_batch(points, values);
    TileResult {
        pixels: points
            .iter()
            .zip(values.iter())
            .map(|(pt, &v)| (pt.id as usize, v))
            .collect(),
    }
}
