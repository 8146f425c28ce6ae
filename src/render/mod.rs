//! The `render` driver: a camera, 16×16 tiles in parallel, a film.

mod camera;
mod film;
mod tile;

pub use camera::Camera;
pub use film::Film;
pub use tile::{TILE_SIZE, render};
