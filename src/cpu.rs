//! The one place the running CPU's vector features are detected (once, then cached), and the
//! dispatch that compiles a hot function once per instruction set and calls the widest version
//! the CPU runs. The estimator's passes and the obvhs traversal both choose their code path
//! here.

use std::sync::OnceLock;

/// The widest instruction set the hot loops are compiled for that the CPU runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Level {
    /// The build's baseline (SSE2 on x86-64).
    Portable,
    /// AVX2 with FMA and BMI2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512 F, VL and DQ, on top of [`Level::Avx2`].
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The running CPU's [`Level`], detected on the first call.
pub(crate) fn level() -> Level {
    static LEVEL: OnceLock<Level> = OnceLock::new();
    *LEVEL.get_or_init(detect)
}

fn detect() -> Level {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
            && std::is_x86_feature_detected!("bmi2");
        let avx512 = std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512vl")
            && std::is_x86_feature_detected!("avx512dq");
        if avx2 && avx512 {
            return Level::Avx512;
        }
        if avx2 {
            return Level::Avx2;
        }
    }
    Level::Portable
}

/// Compiles `$body` (an `#[inline(always)]` function, generic over `$g` where given) once per
/// [`Level`] and calls the version for [`level()`]; each version is only taken where every
/// feature it is compiled for was detected.
macro_rules! dispatch {
    ($body:ident $(::<$($g:ident: $bound:path),+>)? ($($arg:ident: $ty:ty),*)) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma,bmi2")]
            #[allow(clippy::too_many_arguments)]
            fn avx512 $(<$($g: $bound),+>)? ($($arg: $ty),*) {
                $body($($arg),*)
            }
            #[target_feature(enable = "avx2,fma,bmi2")]
            #[allow(clippy::too_many_arguments)]
            fn avx2 $(<$($g: $bound),+>)? ($($arg: $ty),*) {
                $body($($arg),*)
            }
            match $crate::cpu::level() {
                // SAFETY: `level()` found every feature `avx512` is compiled for.
                $crate::cpu::Level::Avx512 => return unsafe { avx512($($arg),*) },
                // SAFETY: as above, for `avx2`.
                $crate::cpu::Level::Avx2 => return unsafe { avx2($($arg),*) },
                $crate::cpu::Level::Portable => {}
            }
        }
        $body($($arg),*)
    }};
}
pub(crate) use dispatch;
