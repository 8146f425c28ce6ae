//! Brute-force reference backend (placeholder until written).
