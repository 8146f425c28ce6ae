//! Rendering an obscurance image: rayon over 16×16 tiles, each tile's pixels estimated as one
//! batch.

use rayon::prelude::*;

use super::Camera;
use crate::backend::{Hit, RayBackend};
use crate::estimator::{
    AdaptiveEstimate, AdaptiveSchedule, Estimator, EstimatorConfig, SurfacePoint,
};
use crate::film::Film;
use crate::geom::RayStream;
use crate::geom::spawn::{self, OwnSurface};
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

/// A tile's result: its covered pixels' (index, Y, samples, half-width; the last two 0 for
/// a fixed count).
struct TileResult {
    pixels: Vec<(usize, AdaptiveEstimate)>,
}

/// Renders the obscurance seen through `camera` into a `width × height` film. Pixel (x, y) is
/// point `y·width + x` for the sampler, so the image does not depend on threads or tile order.
/// The hemisphere axis is the shading normal and rays leave from the side of the geometric
/// normal that faces the camera. With a `schedule`, every pixel is sampled adaptively and the
/// film carries the samples and half-widths ([`crate::film::AdaptiveMaps`]).
#[allow(clippy::too_many_arguments)]
pub fn render<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    schedule: Option<&AdaptiveSchedule>,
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
    let spawn = mesh.spawn_rule();
    mesh.contacts();
    let results: Vec<TileResult> = tiles
        .par_iter()
        .map_init(
            || {
                (
                    Estimator::new(backend, sampler, config, spawn).with_contacts(mesh),
                    TileBuffers::default(),
                )
            },
            |(estimator, buffers), tile| {
                let view = TileView {
                    backend,
                    mesh,
                    camera,
                    width,
                };
                render_tile(&view, *tile, schedule, estimator, buffers)
            },
        )
        .collect();
    let mut film = match schedule {
        Some(_) => Film::new_adaptive(width, height),
        None => Film::new(width, height),
    };
    for result in results {
        for (i, e) in result.pixels {
            film.y[i] = e.value;
            film.a[i] = 1.0;
            if let Some(maps) = &mut film.adaptive {
                maps.samples[i] = e.samples;
                maps.half_width[i] = e.half_width;
            }
        }
    }
    film
}

/// A worker's reusable buffers: the tile's camera rays and their hits, its visible points and
/// their values.
#[derive(Default)]
struct TileBuffers {
    camera_rays: RayStream,
    hits: Vec<Option<Hit>>,
    points: Vec<SurfacePoint>,
    values: Vec<f32>,
    estimates: Vec<AdaptiveEstimate>,
}

/// What every tile sees the scene through.
struct TileView<'a, B> {
    backend: &'a B,
    mesh: &'a TriangleMesh,
    camera: &'a Camera,
    width: u32,
}

fn render_tile<B: RayBackend, S: HemisphereSampler>(
    view: &TileView<'_, B>,
    tile: Tile,
    schedule: Option<&AdaptiveSchedule>,
    estimator: &mut Estimator<'_, B, S>,
    buffers: &mut TileBuffers,
) -> TileResult {
    let TileView {
        backend,
        mesh,
        camera,
        width,
    } = *view;
    let TileBuffers {
        camera_rays,
        hits,
        points,
        values,
        estimates,
    } = buffers;
    // The tile's camera rays, row by row, traced as one batch (coherent packets).
    camera_rays.clear();
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            camera_rays.push(&camera.ray(x, y));
        }
    }
    hits.resize(camera_rays.len(), None);
    backend.nearest_hit_stream(camera_rays.as_slice(), hits);
    points.clear();
    let pixels = (tile.y0..tile.y1).flat_map(|y| (tile.x0..tile.x1).map(move |x| (x, y)));
    for (k, ((x, y), hit)) in pixels.zip(hits.iter()).enumerate() {
        let Some(hit) = *hit else {
            continue;
        };
        let dir = camera_rays.as_slice().ray(k).dir;
        let [a, b, c] = mesh.triangle(hit.prim_id);
        let p = (1.0 - hit.b1 - hit.b2) * a + hit.b1 * b + hit.b2 * c;
        let leave_dir = spawn::facing(mesh.face_normal(hit.prim_id), dir);
        let mut n = mesh.shading_normal(hit.prim_id, hit.b1, hit.b2);
        if n.dot(leave_dir) < 0.0 {
            n = -n;
        }
        points.push(SurfacePoint {
            id: u64::from(y) * u64::from(width) + u64::from(x),
            p,
            n,
            leave_dir,
            own: OwnSurface::Triangle(hit.prim_id),
        });
    }
    let pixels = match schedule {
        Some(schedule) => {
            estimates.resize(points.len(), AdaptiveEstimate::default());
            estimator.estimate_batch_adaptive(points, schedule, estimates);
            points
                .iter()
                .zip(estimates.iter())
                .map(|(pt, &e)| (pt.id as usize, e))
                .collect()
        }
        None => {
            values.resize(points.len(), 0.0);
            estimator.estimate_batch(points, values);
            points
                .iter()
                .zip(values.iter())
                .map(|(pt, &value)| {
                    let e = AdaptiveEstimate {
                        value,
                        ..AdaptiveEstimate::default()
                    };
                    (pt.id as usize, e)
                })
                .collect()
        }
    };
    TileResult { pixels }
}
