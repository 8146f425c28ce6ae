//! Backend measurements behind the backends' defaults (a `harness = false` bench):
//!
//! ```sh
//! cargo bench --bench backend                    # every group, quick (the box, small meshes)
//! cargo bench --bench backend -- trace --full    # one group, full size (the kitchen, 500k meshes)
//! ```
//!
//! Groups: `trace` (single-thread trace rates of obvhs's traversal, AVX2 and portable, and of
//! Embree, scalar and in packets), `presets` (the SAH builder's reinsertion share and obvhs's
//! own build presets: build time against trace rate) and `embree-build` (Embree build quality
//! and the robust flag). Everything runs on one worker of the library's pool (FTZ/DAZ set, as
//! in production). `benches/RESULTS.md` holds the numbers and the commands that produced them.

mod embree;
mod obvhs;
mod scenes;

/// How much to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// A few seconds per group: what plain `cargo bench` runs.
    Quick,
    /// The sizes `benches/RESULTS.md` reports.
    Full,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size = if args.iter().any(|a| a == "--full") {
        Size::Full
    } else {
        Size::Quick
    };
    let groups: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let wanted = |g: &str| groups.is_empty() || groups.contains(&g);
    let pool = obscurance::backend::worker_pool(Some(1)).expect("one worker");
    pool.install(|| {
        if wanted("trace") {
            obvhs::trace(size);
        }
        if wanted("presets") {
            obvhs::presets(size);
        }
        if wanted("embree-build") {
            embree::build_quality(size);
        }
    });
}

/// The smallest of `runs` timings of `f`, in seconds.
pub fn best_of(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs)
        .map(|_| {
            let start = std::time::Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Millions of rays per second for `rays` rays in `secs`.
pub fn mrays(rays: usize, secs: f64) -> f64 {
    rays as f64 / secs / 1e6
}
