//! ρ(d): how much ambient light arrives from a direction whose first hit is at distance d.

use std::fmt;
use std::str::FromStr;

/// The obscurance function ρ, with the names the CLI uses. Every form is 1 for a miss or a hit
/// at `d ≥ dmax`, and non-decreasing in `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rho {
    /// 0 if `d < dmax`, else 1: ambient occlusion.
    Step,
    /// `min(d/dmax, 1)`.
    Linear,
    /// `√min(d/dmax, 1)` (Zhukov et al.).
    Sqrt,
    /// `(1 − e^(−k·d/dmax)) / (1 − e^(−k))` for `d < dmax`, else 1.
    Exp {
        /// Steepness, finite and positive.
        k: f32,
    },
}

impl Rho {
    /// The default steepness of `exp`.
    pub const DEFAULT_EXP_K: f32 = 3.0;

    /// ρ at distance `d` (∞ for a miss) with `max_distance` = dmax.
    #[inline]
    pub fn eval(self, d: f32, max_distance: f32) -> f32 {
        if d >= max_distance {
            return 1.0;
        }
        let x = d.max(0.0) / max_distance;
        match self {
            Rho::Step => 0.0,
            Rho::Linear => x,
            Rho::Sqrt => x.sqrt(),
            Rho::Exp { k } => (-(k * x)).exp_m1() / (-k).exp_m1(),
        }
    }

    /// Whether ρ needs only "hit before dmax or not", so occlusion queries suffice.
    pub fn is_binary(self) -> bool {
        matches!(self, Rho::Step)
    }
}

impl fmt::Display for Rho {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rho::Step => f.write_str("step"),
            Rho::Linear => f.write_str("linear"),
            Rho::Sqrt => f.write_str("sqrt"),
            Rho::Exp { k } => write!(f, "exp:{k}"),
        }
    }
}

impl FromStr for Rho {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let unknown = || format!("unknown rho `{s}` (expected step, linear, sqrt or exp[:K])");
        match s {
            "step" => Ok(Rho::Step),
            "linear" => Ok(Rho::Linear),
            "sqrt" => Ok(Rho::Sqrt),
            "exp" => Ok(Rho::Exp {
                k: Rho::DEFAULT_EXP_K,
            }),
            _ => {
                let k = s.strip_prefix("exp:").ok_or_else(unknown)?;
                let k: f32 = k
                    .parse()
                    .map_err(|_| format!("rho `{s}`: K must be a number"))?;
                if !(k.is_finite() && k > 0.0 && k <= 80.0) {
                    return Err(format!("rho `{s}`: K must be in (0, 80]"));
                }
                Ok(Rho::Exp { k })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rho_is_one_at_and_beyond_dmax_and_monotone() {
        for rho in [
            Rho::Step,
            Rho::Linear,
            Rho::Sqrt,
            Rho::Exp { k: 3.0 },
            Rho::Exp { k: 0.01 },
        ] {
            assert_eq!(rho.eval(2.0, 2.0), 1.0);
            assert_eq!(rho.eval(f32::INFINITY, 2.0), 1.0);
            assert_eq!(rho.eval(0.0, 2.0), 0.0);
            let mut last = 0.0;
            for k in 0..=100 {
                let v = rho.eval(k as f32 * 0.02, 2.0);
                assert!((0.0..=1.0).contains(&v) && v >= last, "{rho} at {k}");
                last = v;
            }
            assert!(
                rho.eval(1.999_999, 2.0) > 0.999 || rho == Rho::Step,
                "{rho}"
            );
        }
    }

    #[test]
    fn values() {
        assert_eq!(Rho::Linear.eval(0.5, 2.0), 0.25);
        assert_eq!(Rho::Sqrt.eval(0.5, 2.0), 0.5);
        let e = Rho::Exp { k: 3.0 }.eval(1.0, 2.0);
        let expect = (1.0 - (-1.5f32).exp()) / (1.0 - (-3.0f32).exp());
        assert!((e - expect).abs() < 1e-6);
    }

    #[test]
    fn parsing() {
        assert_eq!("exp".parse::<Rho>().unwrap(), Rho::Exp { k: 3.0 });
        assert_eq!("exp:5".parse::<Rho>().unwrap(), Rho::Exp { k: 5.0 });
        for bad in ["exp:", "exp:0", "exp:-1", "exp:nan", "cubic", "Step"] {
            assert!(bad.parse::<Rho>().is_err(), "{bad}");
        }
        for rho in [Rho::Step, Rho::Linear, Rho::Sqrt, Rho::Exp { k: 2.5 }] {
            assert_eq!(rho.to_string().parse::<Rho>().unwrap(), rho);
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

        /// Every allowed steepness, from the smallest positive float to 80, prints and parses
        /// back to the same bits.
        #[test]
        fn exp_round_trips_for_every_allowed_k(bits in 1u32..=80f32.to_bits()) {
            let rho = Rho::Exp { k: f32::from_bits(bits) };
            proptest::prop_assert_eq!(rho.to_string().parse::<Rho>(), Ok(rho));
        }

        /// Whatever a string parses to prints as a string that parses to the same ρ, and
        /// steepness outside (0, 80] is refused.
        #[test]
        fn what_parses_prints_back(s in "(step|linear|sqrt|exp|cubic)(:[-+0-9.eE]{0,6})?") {
            match s.parse::<Rho>() {
                Ok(rho) => {
                    proptest::prop_assert_eq!(rho.to_string().parse::<Rho>(), Ok(rho));
                    if let Rho::Exp { k } = rho {
                        proptest::prop_assert!(k > 0.0 && k <= 80.0);
                    }
                }
                Err(e) => proptest::prop_assert!(e.contains(&s), "{e}"),
            }
        }
    }
}
