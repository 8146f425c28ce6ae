//! The kernel against its scalar references.

use glam::Vec3;

use super::*;
use crate::estimator::{Distribution, WarpKind, Weight};
use crate::geom::Ray;
use crate::geom::spawn::SpawnRule;
use crate::sampling::warp::{
    concentric_square, sample_cosine_cone, sample_cosine_hemisphere, sample_uniform_cone,
};
use crate::sampling::{CpMode, HaltonSampler, hash_to_unit2, hash4};

#[test]
fn generated_rays_are_the_scalar_warp_bit_for_bit() {
    let points: Vec<SurfacePoint> = (0..200u64)
        .map(|k| {
            let h = hash_to_unit2(hash4(7, k, 0, 0));
            let n = Vec3::new(h.x - 0.5, h.y - 0.5, (k % 3) as f32 - 1.0).normalize();
            SurfacePoint {
                id: k,
                p: Vec3::new(k as f32, h.x * 100.0, -h.y),
                n,
                leave_dir: n,
                own: Default::default(),
            }
        })
        .collect();
    let mut warps = Vec::new();
    for spread in [90.0, 30.0] {
        for (d, w) in [
            (Distribution::Cosine, Weight::Cosine),
            (Distribution::Uniform, Weight::Cosine),
            (Distribution::Uniform, Weight::Unweighted),
        ] {
            warps.push(Warp::new(d, w, spread));
        }
    }
    for (warp, square) in warps
        .into_iter()
        .flat_map(|w| WarpKind::ALL.map(|k| (w, k)))
    {
        // The scalar reference: the concentric map where it applies, then the warp's own
        // sample function and the weight it implies.
        let mapped = |u: Vec2| match square {
            WarpKind::Polar => u,
            WarpKind::Concentric => concentric_square(u),
        };
        let reference = |u: Vec2| match warp {
            Warp::Cosine { sin2_max } => (sample_cosine_cone(u, sin2_max), None),
            Warp::Uniform { one_minus_cos_max } => {
                (sample_uniform_cone(u, one_minus_cos_max), None)
            }
            Warp::UniformCosine {
                one_minus_cos_max,
                scale,
            } => {
                let w = sample_uniform_cone(u, one_minus_cos_max);
                (w, Some(w.z * scale))
            }
        };
        for (first, take) in [(0, 16), (3, 37), (100, 1), (0, 9)] {
            let sampler = HaltonSampler::new(256, 5, CpMode::Point);
            let (mut us, mut rays, mut weights) = (Vec::new(), RayStream::default(), Vec::new());
            rays.resize(points.len() * take);
            let spawn = SpawnRule::with_floor(0.01);
            let origins: Vec<Vec3> = points
                .iter()
                .map(|p| spawn.origin(p.p, p.leave_dir))
                .collect();
            generate_rays(
                &sampler,
                &points,
                &origins,
                &[],
                first,
                take,
                0.5,
                warp,
                square,
                &mut us,
                &mut rays,
                &mut weights,
            );
            let mut u = vec![Vec2::ZERO; take];
            for (k, pt) in points.iter().enumerate() {
                sampler.fill(pt.id, first, &mut u);
                let frame = Frame::from_normal(pt.n);
                let origin = spawn.origin(pt.p, pt.leave_dir);
                for (i, &u) in u.iter().enumerate() {
                    let (local, weight) = reference(mapped(u));
                    let want = Ray::new(origin, frame.to_world(local), 0.5);
                    let got = rays.as_slice().ray(k * take + i);
                    let bits = |r: Ray| {
                        [
                            r.origin.to_array(),
                            r.dir.to_array(),
                            [r.t_min, r.t_max, 0.0],
                        ]
                        .map(|a| a.map(f32::to_bits))
                    };
                    assert_eq!(
                        bits(got),
                        bits(want),
                        "{warp:?} {square} point {k} sample {i}"
                    );
                    if let Some(w) = weight {
                        assert_eq!(weights[k * take + i].to_bits(), w.to_bits(), "{warp:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn the_hemisphere_cosine_warp_is_the_papers_bit_for_bit() {
    let warp = Warp::new(Distribution::Cosine, Weight::Cosine, 90.0);
    let Warp::Cosine { sin2_max } = warp else {
        panic!("{warp:?}");
    };
    for k in 0..4096u64 {
        let u = hash_to_unit2(hash4(3, k, 0, 0));
        let (a, b) = (sample_cosine_cone(u, sin2_max), sample_cosine_hemisphere(u));
        assert_eq!(
            a.to_array().map(f32::to_bits),
            b.to_array().map(f32::to_bits)
        );
    }
}

#[test]
fn point_means_are_exact_for_sums_of_halves_and_near_a_plain_sum() {
    for spp in [1usize, 3, 8, 16, 25, 37] {
        let values: Vec<f32> = (0..spp * 5).map(|k| (k % 7) as f32 * 0.5).collect();
        let mut out = vec![0.0; 5];
        point_means(&values, spp, &mut out);
        for (p, &o) in out.iter().enumerate() {
            let run = &values[p * spp..(p + 1) * spp];
            let plain: f64 = run.iter().map(|&v| f64::from(v)).sum();
            // Halves add exactly in f64, so any order gives the plain sum.
            assert_eq!(o, (plain / spp as f64) as f32, "spp {spp} point {p}");
            assert_eq!(sum(run), plain);
        }
    }
}

#[test]
fn batch_rho_is_eval_bit_for_bit() {
    let dmax = 0.7;
    let ds: Vec<f32> = (0..300)
        .map(|i| match i % 5 {
            0 => f32::INFINITY,
            1 => dmax,
            _ => i as f32 / 300.0,
        })
        .collect();
    for rho in [Rho::Step, Rho::Linear, Rho::Sqrt, Rho::Exp { k: 3.0 }] {
        let mut got = ds.clone();
        rho_in_place(rho, &mut got, dmax);
        for (&d, &g) in ds.iter().zip(&got) {
            assert_eq!(g.to_bits(), rho.eval(d, dmax).to_bits(), "{rho} at {d}");
        }
    }
}
