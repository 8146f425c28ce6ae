//! The integration tests, built as one binary.

mod analytic;
mod backends_agree;
mod cli;
mod shapes;
mod util;
