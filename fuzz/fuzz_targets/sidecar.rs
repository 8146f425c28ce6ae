//! The scene sidecar (TOML): any bytes beside a valid OBJ give a scene whose defaults are in
//! range, or an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obscurance::scene::Scene;
use obscurance_fuzz::scratch_file;

const TRIANGLE: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fuzz_target!(|data: &[u8]| {
    let obj = scratch_file("s.obj", TRIANGLE);
    scratch_file("s.toml", data);
    if let Ok(scene) = Scene::load(&obj) {
        let d = scene.default_max_distance();
        assert!(d.is_finite() && d > 0.0, "dmax {d}");
        let camera = scene.default_camera();
        assert!(camera.fov > 0.0 && camera.fov < 180.0);
        assert!(camera.eye.is_finite() && camera.look_at.is_finite());
    }
});
