//! The integration tests, built as one binary.

mod analytic;
mod cli;
mod shapes;
