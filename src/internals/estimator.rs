//! The estimator's passes, so that a benchmark can time one of them alone.

pub use crate::estimator::kernel::generate_rays;
