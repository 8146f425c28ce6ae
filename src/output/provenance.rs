//! What produced an output, recorded in it: the seed, sampler, backend, samples per point and
//! the job's own parameters.

use std::path::Path;

use crate::backend::BackendInfo;
use crate::estimator::EstimatorConfig;
use crate::sampling::{CpMode, SamplerConfig, SamplerKind};

/// (key, value) pairs, in the order they are written.
pub type Provenance = Vec<(String, String)>;

/// The provenance every estimating job records: version, scene, sampler, samples, seed, ρ,
/// dmax, the direction options that are not their defaults, backend, then Halton's offset
/// mode, Embree's robust flag and the ignored backfaces where they apply.
pub fn provenance(
    scene: &Path,
    sampler: &SamplerConfig,
    estimator: &EstimatorConfig,
    backend: &BackendInfo,
) -> Provenance {
    let mut p = Provenance::new();
    push(&mut p, "version", env!("CARGO_PKG_VERSION"));
    push(&mut p, "scene", scene.display());
    push(&mut p, "sampler", sampler.kind.name());
    push(&mut p, "samples", sampler.count);
    push(&mut p, "seed", sampler.seed);
    push(&mut p, "rho", estimator.rho);
    push(&mut p, "dmax", estimator.max_distance);
    for (key, value) in estimator.direction_options() {
        push(&mut p, key, value);
    }
    push(&mut p, "backend", backend.name);
    if sampler.kind == SamplerKind::Halton {
        let cp = match sampler.cp {
            CpMode::Point => "point",
            CpMode::Global => "global",
            CpMode::None => "none",
        };
        push(&mut p, "cp", cp);
    }
    if backend.robust {
        push(&mut p, "robust", "true");
    }
    if backend.ignore_backfaces {
        push(&mut p, "ignore_backfaces", "true");
    }
    p
}

/// Appends `key=value`.
pub fn push(provenance: &mut Provenance, key: &str, value: impl std::fmt::Display) {
    provenance.push((key.to_owned(), value.to_string()));
}
