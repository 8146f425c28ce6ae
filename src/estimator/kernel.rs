//! The estimator's per-sample arithmetic over whole batches: writing rays (samples warped to
//! world directions), turning hit distances into ρ values and averaging them per point. All are
//! straight-line loops over plain `f32` columns that the compiler vectorises; on x86-64 they
//! are compiled a second and third time for AVX2 and AVX-512 and picked at run time, so a
//! portable build still runs 8 or 16 lanes wide where the CPU has them. Every version does the same IEEE operations in
//! the same order (Rust never fuses a multiply and an add on its own), so they give the same
//! bits as each other and as the scalar warps [`sample_cosine_cone`] and
//! [`sample_uniform_cone`], after [`concentric_square`] with the concentric warp.
//!
//! [`sample_cosine_cone`]: crate::sampling::warp::sample_cosine_cone
//! [`sample_uniform_cone`]: crate::sampling::warp::sample_uniform_cone
//! [`concentric_square`]: crate::sampling::warp::concentric_square

use glam::{Vec2, Vec3};

use super::directions::{Warp, WarpKind};
use super::{Rho, SurfacePoint};
use crate::cpu::dispatch;
use crate::geom::{Frame, RayStream};
use crate::sampling::HemisphereSampler;
use crate::sampling::warp::{concentric_square_xy, cosine_cone_xyz, uniform_cone_xyz};

/// Writes rays `first .. first + take` of each of `points` into `rays` (already holding
/// `points.len() * take` rays), point-major, those of replicate `replicates[k]` for point `k`
/// (replicate 0 for every point where `replicates` is empty): a point's origin (`origins`, one
/// per point), `t_max`, and its samples from `sampler` (through the concentric map first where
/// `square` says so) warped around its normal by `warp`; for a weighted warp, each
/// ray's weight into `weights` (resized to the rays; left alone otherwise). The whole pass,
/// sampler included, is compiled for the widest instruction set the CPU has.
#[allow(clippy::too_many_arguments)]
pub(crate) fn generate_rays<S: HemisphereSampler>(
    sampler: &S,
    points: &[SurfacePoint],
    origins: &[Vec3],
    replicates: &[u32],
    first: u32,
    take: usize,
    t_max: f32,
    warp: Warp,
    square: WarpKind,
    us: &mut Vec<Vec2>,
    rays: &mut RayStream,
    weights: &mut Vec<f32>,
) {
    dispatch!(generate_rays_body::<S: HemisphereSampler>(
        sampler: &S,
        points: &[SurfacePoint],
        origins: &[Vec3],
        replicates: &[u32],
        first: u32,
        take: usize,
        t_max: f32,
        warp: Warp,
        square: WarpKind,
        us: &mut Vec<Vec2>,
        rays: &mut RayStream,
        weights: &mut Vec<f32>
    ))
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn generate_rays_body<S: HemisphereSampler>(
    sampler: &S,
    points: &[SurfacePoint],
    origins: &[Vec3],
    replicates: &[u32],
    first: u32,
    take: usize,
    t_max: f32,
    warp: Warp,
    square: WarpKind,
    us: &mut Vec<Vec2>,
    rays: &mut RayStream,
    weights: &mut Vec<f32>,
) {
    us.resize(take, Vec2::ZERO);
    if let Warp::UniformCosine { .. } = warp {
        weights.resize(points.len() * take, 0.0);
    }
    let RayStream {
        ox,
        oy,
        oz,
        dx,
        dy,
        dz,
        t_max: tm,
    } = rays;
    for (k, (point, &origin)) in points.iter().zip(origins).enumerate() {
        let frame = Frame::from_normal(point.n);
        match replicates.get(k) {
            Some(&r) => sampler.fill_replicate(point.id, r, first, us),
            None => sampler.fill(point.id, first, us),
        }
        if matches!(square, WarpKind::Concentric) {
            for u in us.iter_mut() {
                let (t, s) = concentric_square_xy(u.x, u.y);
                *u = Vec2::new(t, s);
            }
        }
        let run = k * take..(k + 1) * take;
        if let Warp::UniformCosine {
            one_minus_cos_max,
            scale,
        } = warp
        {
            // cos θ exactly as the warp computes it, times the weight's scale.
            for (w, u) in weights[run.clone()].iter_mut().zip(us.iter()) {
                *w = (1.0 - u.y * one_minus_cos_max) * scale;
            }
        }
        let columns = [
            &mut ox[run.clone()],
            &mut oy[run.clone()],
            &mut oz[run.clone()],
            &mut dx[run.clone()],
            &mut dy[run.clone()],
            &mut dz[run.clone()],
            &mut tm[run],
        ];
        match warp {
            Warp::Cosine { sin2_max } => write_rays(&frame, origin, t_max, us, columns, |a, b| {
                cosine_cone_xyz(a, b, sin2_max)
            }),
            Warp::Uniform { one_minus_cos_max }
            | Warp::UniformCosine {
                one_minus_cos_max, ..
            } => write_rays(&frame, origin, t_max, us, columns, |a, b| {
                uniform_cone_xyz(a, b, one_minus_cos_max)
            }),
        }
    }
}

/// Lanes per block of [`write_rays`]: one AVX-512 vector of f32.
const LANES: usize = 16;

/// Writes the rays of one point: its `origin` and `t_max`, and the world direction of each
/// sample of `us` — the local direction `warp` gives around `frame.z`, exactly
/// `frame.to_world(warp(u))` — into the columns (origin x, y, z, direction x, y, z, `t_max`),
/// each `us.len()` long. Whole blocks of [`LANES`] samples are fixed-size straight-line code
/// (one vector per column), the rest one by one.
#[inline(always)]
fn write_rays(
    frame: &Frame,
    origin: Vec3,
    t_max: f32,
    us: &[Vec2],
    columns: [&mut [f32]; 7],
    warp: impl Fn(f32, f32) -> (f32, f32, f32),
) {
    let [ox, oy, oz, dx, dy, dz, tm] = columns;
    let n = us.len();
    let blocks = n / LANES * LANES;
    for start in (0..blocks).step_by(LANES) {
        let u: &[Vec2; LANES] = us[start..start + LANES].try_into().expect("a block");
        let mut w = [[0.0f32; LANES]; 3];
        for l in 0..LANES {
            let d = direction(frame, warp(u[l].x, u[l].y));
            w[0][l] = d[0];
            w[1][l] = d[1];
            w[2][l] = d[2];
        }
        let block = start..start + LANES;
        dx[block.clone()].copy_from_slice(&w[0]);
        dy[block.clone()].copy_from_slice(&w[1]);
        dz[block.clone()].copy_from_slice(&w[2]);
        ox[block.clone()].copy_from_slice(&[origin.x; LANES]);
        oy[block.clone()].copy_from_slice(&[origin.y; LANES]);
        oz[block.clone()].copy_from_slice(&[origin.z; LANES]);
        tm[block].copy_from_slice(&[t_max; LANES]);
    }
    for i in blocks..n {
        [dx[i], dy[i], dz[i]] = direction(frame, warp(us[i].x, us[i].y));
        (ox[i], oy[i], oz[i], tm[i]) = (origin.x, origin.y, origin.z, t_max);
    }
}

/// `frame.to_world(local)` on plain floats, in glam's order of operations:
/// (x·fx + y·fy) + z·fz per component.
#[inline(always)]
fn direction(frame: &Frame, local: (f32, f32, f32)) -> [f32; 3] {
    let (x, y, z) = local;
    let (fx, fy, fz) = (frame.x, frame.y, frame.z);
    [
        fx.x * x + fy.x * y + fz.x * z,
        fx.y * x + fy.y * y + fz.y * z,
        fx.z * x + fy.z * y + fz.z * z,
    ]
}

/// The mean of each run of `spp` values of `values` (one run per point), written to `out`:
/// [`sum`] of the run over `spp`.
pub(crate) fn point_means(values: &[f32], spp: usize, out: &mut [f32]) {
    dispatch!(point_means_body(values: &[f32], spp: usize, out: &mut [f32]))
}

#[inline(always)]
fn point_means_body(values: &[f32], spp: usize, out: &mut [f32]) {
    let inv = 1.0 / spp as f64;
    for (o, run) in out.iter_mut().zip(values.chunks_exact(spp)) {
        *o = (sum(run) * inv) as f32;
    }
}

/// The sum of `v` in f64, in a fixed order that vectorises: eight partial sums (element `k`
/// goes to sum `k mod 8`, in order), added pairwise. Every query mode sums a point's values
/// this way, so they give the same bits.
#[inline(always)]
pub(crate) fn sum(v: &[f32]) -> f64 {
    let mut acc = [0.0f64; 8];
    let blocks = v.len() / 8 * 8;
    for block in v[..blocks].chunks_exact(8) {
        for j in 0..8 {
            acc[j] += f64::from(block[j]);
        }
    }
    for (j, &x) in v[blocks..].iter().enumerate() {
        acc[j] += f64::from(x);
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// Moves every ray's origin `near` along its direction: the rays start at `t = near` of the
/// rays they were, so nothing nearer is hit, whatever the query.
pub(crate) fn advance_origins(rays: &mut RayStream, near: f32) {
    dispatch!(advance_origins_body(rays: &mut RayStream, near: f32))
}

#[inline(always)]
fn advance_origins_body(rays: &mut RayStream, near: f32) {
    let RayStream {
        ox,
        oy,
        oz,
        dx,
        dy,
        dz,
        ..
    } = rays;
    for (o, d) in [(ox, dx), (oy, dy), (oz, dz)] {
        for (o, &d) in o.iter_mut().zip(d.iter()) {
            *o += near * d;
        }
    }
}

/// Adds `x` to every value of `v` (∞ stays ∞): distances from advanced origins back to
/// distances from the points' origins.
pub(crate) fn add_in_place(v: &mut [f32], x: f32) {
    for v in v {
        *v += x;
    }
}

/// Multiplies every value of `v` by its weight.
pub(crate) fn multiply_in_place(v: &mut [f32], weights: &[f32]) {
    debug_assert_eq!(v.len(), weights.len());
    for (v, &w) in v.iter_mut().zip(weights) {
        *v *= w;
    }
}

/// Replaces each hit distance of `d` (∞ for a miss) by ρ(d) with dmax = `max_distance`:
/// [`Rho::eval`] lane by lane.
pub(crate) fn rho_in_place(rho: Rho, d: &mut [f32], max_distance: f32) {
    match rho {
        Rho::Step => dispatch!(step_body(d: &mut [f32], max_distance: f32)),
        Rho::Linear => dispatch!(linear_body(d: &mut [f32], max_distance: f32)),
        Rho::Sqrt => dispatch!(sqrt_body(d: &mut [f32], max_distance: f32)),
        Rho::Exp { .. } => {
            for v in d {
                *v = rho.eval(*v, max_distance);
            }
        }
    }
}

#[inline(always)]
fn step_body(d: &mut [f32], max_distance: f32) {
    for v in d {
        *v = Rho::Step.eval(*v, max_distance);
    }
}

#[inline(always)]
fn linear_body(d: &mut [f32], max_distance: f32) {
    for v in d {
        *v = Rho::Linear.eval(*v, max_distance);
    }
}

#[inline(always)]
fn sqrt_body(d: &mut [f32], max_distance: f32) {
    for v in d {
        *v = Rho::Sqrt.eval(*v, max_distance);
    }
}

#[cfg(test)]
mod tests;
