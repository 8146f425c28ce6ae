//! Which of the traversal's kernels runs: the instruction set, chosen once at build time.

use crate::cpu::{self, Level};

/// The instruction set the traversal runs with, chosen once at build time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) enum Isa {
    /// Portable code (SSE2 on x86-64).
    #[default]
    Portable,
    /// The AVX2 kernels compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// The AVX2 kernels compiled for AVX-512 (F, VL, DQ) as well: the same operations, so the
    /// same bits, with the 32 vector registers of AVX-512 to hold a ray's constants and a
    /// node's distances without spilling them.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The best the running CPU supports.
    pub(super) fn detect() -> Self {
        match cpu::level() {
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => Isa::Avx2,
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => Isa::Avx512,
            Level::Portable => Isa::Portable,
        }
    }

    /// Every instruction set the running CPU supports, the portable one first (for tests that
    /// compare them).
    #[cfg(test)]
    pub(super) fn supported() -> Vec<Self> {
        let mut isas = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            let level = cpu::level();
            if level >= Level::Avx2 {
                isas.push(Isa::Avx2);
            }
            if level >= Level::Avx512 {
                isas.push(Isa::Avx512);
            }
        }
        isas
    }

    /// The name `info` reports.
    pub(super) fn name(self) -> &'static str {
        match self {
            Isa::Portable => {
                if cfg!(target_arch = "x86_64") {
                    "sse2"
                } else {
                    "portable"
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => "avx512",
        }
    }
}
