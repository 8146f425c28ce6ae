//! Bounded resources: jobs too large for `--max-memory` are refused at once with their
//! estimate, and the estimates are near the peak memory a job really uses.

use std::path::Path;
use std::process::Command;

use obscurance::backend::{BackendConfig, BackendKind};
use obscurance::jobs::bake::lightmap::rasterise;
use obscurance::jobs::memory::{lightmap_estimate, load_estimate, render_estimate};
use obscurance::scene::Scene;

use crate::util::{BIN, run, s, scene, stderr, write};

/// Runs `args`, expects exit 1 with one line containing `needle` and no file left in `dir`.
fn refused(args: &[&str], needle: &str, dir: &Path) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
    let left: Vec<_> = std::fs::read_dir(dir)
        .expect("ls")
        .map(|e| e.expect("entry").file_name())
        .filter(|n| n != "p.csv")
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn jobs_over_the_memory_limit_are_refused_with_their_estimate() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let out = |name: &str| s(&d.join(name)).to_owned();
    let (exr, ply, csv) = (out("r.exr"), out("v.ply"), out("o.csv"));
    let (box_obj, box_uv) = (scene("box.obj"), scene("box_uv.obj"));
    let kitchen = scene("kitchen.obj");
    let rows = "0.5,0.3,0.5,0,1,0\n".repeat(20_000);
    let points = write(d, "p.csv", &rows);
    // A limit the box's load fits in, but not its jobs: each adds its BVH or buffers.
    let load = load_estimate(box_obj.as_ref())
        .expect("size")
        .bytes
        .to_string();
    for (args, needle) in [
        (
            vec![
                "render", &box_obj, "--out", &exr, "--width", "16384", "--height", "16384",
            ],
            "render needs about 7.0 GiB (16384×16384 image), more than --max-memory 4.0 GiB",
        ),
        (
            vec!["bake", &box_uv, "--lightmap", "16384", "--out", &exr],
            "lightmap bake needs about",
        ),
        (
            vec![
                "bake",
                &box_obj,
                "--per-vertex",
                &ply,
                "--max-memory",
                &load,
            ],
            "per-vertex bake needs about",
        ),
        (
            vec![
                "points",
                &box_obj,
                "--input",
                s(&points),
                "--out",
                &csv,
                "--max-memory",
                &load,
            ],
            "points needs about",
        ),
        (
            vec![
                "info",
                &box_obj,
                "--backend",
                "obvhs",
                "--max-memory",
                &load,
            ],
            "the BVH build needs about",
        ),
        (
            vec!["info", &kitchen, "--max-memory", "50M"],
            "(a 18.7 MiB OBJ file), more than --max-memory 50.0 MiB",
        ),
    ] {
        let mut args = args;
        if !args.contains(&"--max-memory") {
            args.extend(["--max-memory", "4G"]);
        }
        refused(&args, needle, d);
    }
    let o = run(&["render", &box_obj, "--out", &exr, "--max-memory", "8X"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is not a size such as 512M"));
}

/// The variable that makes [`peak_rss_of_child`] run a job: its arguments, separated by
/// the unit separator U+001F.
const PEAK_ARGS: &str = "OBSCURANCE_TEST_PEAK_ARGS";

/// Runs the binary with `args`, which must succeed, and returns its peak resident memory in
/// bytes ([`peak_rss_any`]).
fn peak_rss(args: &[&str]) -> u64 {
    let (code, peak) = peak_rss_any(args);
    assert_eq!(code, Some(0), "{args:?}");
    peak
}

/// Runs the binary with `args` and returns its exit code and its peak resident memory in
/// bytes. A child's `ru_maxrss` also counts the memory of the process it was spawned from
/// (Linux carries the old address space's peak across exec), so the job is spawned by a fresh
/// copy of this test binary running only [`peak_rss_of_child`], whose own memory is small.
pub(crate) fn peak_rss_any(args: &[&str]) -> (Option<i32>, u64) {
    let exe = std::env::current_exe().expect("test binary");
    let o = Command::new(exe)
        .args([
            "--exact",
            "limits::peak_rss_of_child",
            "--ignored",
            "--nocapture",
        ])
        .env(PEAK_ARGS, args.join("\u{1f}"))
        .output()
        .expect("runs");
    let out = String::from_utf8_lossy(&o.stdout);
    let field = |name: &str| {
        let value = out.lines().find_map(|l| l.strip_prefix(name));
        value
            .unwrap_or_else(|| panic!("{args:?}: {out} {}", stderr(&o)))
            .to_owned()
    };
    let code = field("exit=").parse().ok();
    (code, field("peak_rss=").parse().expect("bytes"))
}

/// With [`PEAK_ARGS`] set (by [`peak_rss_any`]), runs the binary with those arguments (its
/// stderr discarded) and prints its exit code as `exit=CODE` (`exit=signal` where a signal
/// ended it) and its peak resident memory (wait4's `ru_maxrss`) as `peak_rss=BYTES`.
#[test]
#[ignore = "run by peak_rss in a fresh process"]
#[expect(clippy::zombie_processes, reason = "the child is reaped by wait4")]
fn peak_rss_of_child() {
    let args = std::env::var(PEAK_ARGS).expect("run by peak_rss");
    let args: Vec<&str> = args.split('\u{1f}').collect();
    let child = Command::new(BIN)
        .args(&args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawns");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: `rusage` is plain data, for which all zeros is a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our child, not yet waited for (its `Child` is never waited on), and
    // both out-pointers point to live values of the right types.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4");
    match libc::WIFEXITED(status) {
        true => println!("exit={}", libc::WEXITSTATUS(status)),
        false => println!("exit=signal"),
    }
    let peak = u64::try_from(usage.ru_maxrss).expect("non-negative") * 1024;
    println!("peak_rss={peak}");
}

/// Whether `estimate` is within a factor of two of `peak`.
fn near(estimate: u64, peak: u64) -> bool {
    let ratio = estimate as f64 / peak as f64;
    (0.5..=2.0).contains(&ratio)
}

#[test]
fn estimates_are_within_a_factor_of_two_of_the_peak() {
    let dir = tempfile::tempdir().expect("tempdir");
    let kind = BackendKind::DEFAULT;
    let quick = ["--samples", "1", "--dmax", "0.001", "-q"];
    // A 2048² lightmap of the UV box: the rasterisation, work list and outputs dominate.
    let uv = Scene::load(scene("box_uv.obj").as_ref()).expect("scene");
    let cov = rasterise(&uv.mesh, &uv.path, 2048, false).expect("coverage");
    let estimate = lightmap_estimate(&uv.mesh, kind, 2048, 1, cov.texels.len() as u64);
    let out = dir.path().join("l.exr");
    let mut args = vec!["bake", s(&uv.path), "--lightmap", "2048", "--out", s(&out)];
    args.extend(quick);
    let peak = peak_rss(&args);
    assert!(near(estimate.bytes, peak), "{estimate:?}, peak {peak}");
    eprintln!(
        "RATIO {} {peak} {}",
        estimate.bytes,
        estimate.bytes as f64 / peak as f64
    );
    // A 1024² render of the box.
    let b = Scene::load(scene("box.obj").as_ref()).expect("scene");
    let estimate = render_estimate(&b.mesh, kind, 1024, 1024);
    let out = dir.path().join("r.exr");
    let mut args = vec!["render", s(&b.path), "--out", s(&out)];
    args.extend(["--width", "1024", "--height", "1024"]);
    args.extend(quick);
    let peak = peak_rss(&args);
    assert!(near(estimate.bytes, peak), "{estimate:?}, peak {peak}");
    eprintln!(
        "RATIO {} {peak} {}",
        estimate.bytes,
        estimate.bytes as f64 / peak as f64
    );
}

/// A field of `/proc/self/status` in bytes (`VmRSS`, `VmHWM`).
fn status_bytes(field: &str) -> u64 {
    let text = std::fs::read_to_string("/proc/self/status").expect("status");
    let line = text.lines().find(|l| l.starts_with(field)).expect(field);
    let kib: u64 = line
        .split_whitespace()
        .nth(1)
        .expect("value")
        .parse()
        .expect("kB");
    kib * 1024
}

/// The acceleration structures' peak bytes per triangle on the kitchen, for
/// `jobs::memory::{EMBREE,OBVHS}_BYTES_PER_TRIANGLE`: the growth of this process's peak
/// resident size while each backend is built, after freeing what loading left. Run alone:
/// `cargo test --test tests memory_per_triangle -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement: run alone, by name"]
fn memory_per_triangle() {
    let kitchen = Scene::load(scene("kitchen.obj").as_ref()).expect("kitchen");
    let mesh = kitchen.mesh.clone();
    let tris = mesh.num_triangles() as f64;
    let config = BackendConfig::default();
    let measure = |name: &str, build: &dyn Fn() -> u64| {
        // SAFETY: malloc_trim only returns free heap memory to the system.
        unsafe { libc::malloc_trim(0) };
        std::fs::write("/proc/self/clear_refs", "5").expect("reset the peak (Linux 4.0+)");
        let before = status_bytes("VmRSS");
        let held = build();
        let peak = status_bytes("VmHWM") - before;
        println!(
            "{name}: {:.0} bytes per triangle at the build's peak, {:.0} held",
            peak as f64 / tris,
            held as f64 / tris
        );
    };
    #[cfg(feature = "embree")]
    measure("embree", &|| {
        let b = crate::util::in_pool(|| {
            obscurance::backend::embree::EmbreeBackend::new(mesh.clone(), &config)
        });
        use obscurance::backend::RayBackend;
        b.expect("embree").info().memory_bytes.unwrap_or(0) as u64
    });
    measure("obvhs", &|| {
        let b = crate::util::in_pool(|| {
            obscurance::backend::obvhs::ObvhsBackend::new(mesh.clone(), &config)
        });
        use obscurance::backend::RayBackend;
        b.expect("obvhs").info().memory_bytes.unwrap_or(0) as u64
    });
}
