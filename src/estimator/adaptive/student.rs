//! Quantiles of Student's t distribution, for the confidence intervals of adaptive sampling.

use std::f64::consts::PI;

/// Degrees of freedom up to which [`t_quantile`] inverts the exact distribution function;
/// above, a Cornish–Fisher expansion around the normal quantile, whose error falls as ν⁻⁵.
const EXACT_DOF: u32 = 200;

/// The two-sided Student-t quantile: the t with P(|T| ≤ t) = `confidence` for ν = `dof`
/// degrees of freedom (12.706 for ν = 1 at 0.95, 1.960 in the limit).
pub fn t_quantile(dof: u32, confidence: f64) -> f64 {
    debug_assert!(dof >= 1 && confidence > 0.0 && confidence < 1.0);
    if dof <= EXACT_DOF {
        // P(|T| ≤ √ν tan θ) grows with θ ∈ [0, π/2): bisect on θ.
        let (mut lo, mut hi) = (0.0f64, PI / 2.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if two_sided_cdf(dof, mid) < confidence {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        return f64::from(dof).sqrt() * (0.5 * (lo + hi)).tan();
    }
    let z = normal_quantile(0.5 + 0.5 * confidence);
    let n = f64::from(dof);
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    z + g1 / n + g2 / (n * n) + g3 / (n * n * n) + g4 / (n * n * n * n)
}

/// P(|T| ≤ √ν tan θ) for Student's t with ν = `dof`: the finite series of Abramowitz and
/// Stegun 26.7.3–4 in θ.
fn two_sided_cdf(dof: u32, theta: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    let c2 = c * c;
    let mut term = 1.0;
    let mut sum = 1.0;
    if dof % 2 == 1 {
        if dof == 1 {
            return 2.0 * theta / PI;
        }
        for k in 1..=(dof - 3) / 2 {
            term *= f64::from(2 * k) / f64::from(2 * k + 1) * c2;
            sum += term;
        }
        2.0 / PI * (theta + s * c * sum)
    } else {
        for k in 1..=(dof - 2) / 2 {
            term *= f64::from(2 * k - 1) / f64::from(2 * k) * c2;
            sum += term;
        }
        s * sum
    }
}

/// The standard normal quantile Φ⁻¹(p) for p in (0, 1): Acklam's rational approximation
/// (relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const LOW: f64 = 0.024_25;
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table values (to 6 significant digits) of the two-sided t quantile.
    #[test]
    fn quantiles_match_the_tables() {
        let cases = [
            (1, 0.95, 12.7062),
            (2, 0.95, 4.30265),
            (3, 0.95, 3.18245),
            (4, 0.95, 2.77645),
            (7, 0.95, 2.36462),
            (10, 0.99, 3.16927),
            (30, 0.95, 2.04227),
            (120, 0.95, 1.97993),
            (200, 0.90, 1.65251),
            (201, 0.90, 1.65249),
            (1000, 0.95, 1.96234),
            (1 << 20, 0.95, 1.95997),
        ];
        for (dof, c, want) in cases {
            let got = t_quantile(dof, c);
            assert!(
                (got - want).abs() < 2e-5 * want,
                "t({dof}, {c}) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn normal_quantiles_match_the_tables() {
        for (p, want) in [
            (0.975, 1.959_964),
            (0.995, 2.575_829),
            (0.5, 0.0),
            (0.01, -2.326_348),
        ] {
            assert!((normal_quantile(p) - want).abs() < 1e-6, "{p}");
        }
    }

    #[test]
    fn quantiles_fall_with_the_degrees_of_freedom() {
        let mut last = f64::INFINITY;
        for dof in 1..400 {
            let t = t_quantile(dof, 0.95);
            assert!(t < last, "{dof}");
            last = t;
        }
    }
}
