//! Embree 4 backend (being written).

/// Sets FTZ/DAZ on the calling thread (being written).
pub fn set_flush_denormals() {}
