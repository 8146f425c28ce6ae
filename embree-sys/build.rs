//! Finds Embree 4, generates its bindings with bindgen and compiles the C shim.
//!
//! Discovery order (the first that names a usable prefix wins; a variable that is set but
//! names no usable prefix is an error, not a fall-through):
//!
//! 1. `<TARGET>_EMBREE_DIR`, then `EMBREE_DIR` (a prefix with `include/embree4/` and `lib/` or
//!    `lib64/`), or `EMBREE_INCLUDE_DIR` plus `EMBREE_LIB_DIR` (each also target-prefixed
//!    first);
//! 2. `pkg-config embree4`, where a `pkg-config` binary exists;
//! 3. `OBSCURANCE_EMBREE_PREFIX` (set by the project's `.cargo/config.toml` to the prefix that
//!    `scripts/setup` assembles), where it holds `include/embree4/rtcore.h`;
//! 4. the system paths (`/usr`, `/usr/local`).

use std::env;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A usable Embree 4 installation.
struct Embree {
    /// The directory holding `embree4/rtcore.h`.
    include_dir: PathBuf,
    /// The directory holding `libembree4.so`.
    lib_dir: PathBuf,
    /// Where it was found, for the build log.
    source: String,
}

fn main() {
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    for file in ["build.rs", "wrapper.h", "csrc/shim.h", "csrc/shim.c"] {
        println!("cargo:rerun-if-changed={file}");
    }
    let target = env::var("TARGET").expect("cargo sets TARGET");
    let embree = find_embree(&target);
    println!(
        "embree-sys: using Embree from {} (include {}, lib {})",
        embree.source,
        embree.include_dir.display(),
        embree.lib_dir.display()
    );
    let config_h = embree.include_dir.join("embree4/rtcore_config.h");
    println!("cargo:rerun-if-changed={}", config_h.display());
    let version = header_version(&config_h);

    generate_bindings(&embree.include_dir, &manifest_dir);
    compile_shim(&embree.include_dir, &manifest_dir);

    println!(
        "cargo:rustc-link-search=native={}",
        embree.lib_dir.display()
    );
    println!("cargo:rustc-link-lib=dylib=embree4");
    // Link arguments from a -sys crate reach only its own linked targets (here, its unit-test
    // binary), never its dependents: the root build script gives those an rpath from `lib_dir`.
    if env::var("CARGO_CFG_TARGET_FAMILY").is_ok_and(|f| f.split(',').any(|f| f == "unix")) {
        println!(
            "cargo:rustc-link-arg=-Wl,-rpath,{}",
            embree.lib_dir.display()
        );
    }
    println!("cargo:include={}", embree.include_dir.display());
    println!("cargo:lib_dir={}", embree.lib_dir.display());
    println!("cargo:version={version}");
    println!("cargo:rustc-env=EMBREE_SYS_HEADER_VERSION={version}");
}

/// Looks up an environment variable, telling cargo to rerun when it changes and echoing its
/// value to the build log.
fn env_var(name: &str) -> Option<OsString> {
    println!("cargo:rerun-if-env-changed={name}");
    let value = env::var_os(name).filter(|v| !v.is_empty());
    println!("embree-sys: {name} = {value:?}");
    value
}

/// `NAME` for the target, e.g. `X86_64_UNKNOWN_LINUX_GNU_EMBREE_DIR`, then plain `NAME`. Both
/// are looked up (so both get rerun hints); the target-prefixed one wins.
fn target_env_var(target: &str, name: &str) -> Option<(String, PathBuf)> {
    let prefixed = format!("{}_{name}", target.to_uppercase().replace(['-', '.'], "_"));
    let prefixed_value = env_var(&prefixed);
    let plain_value = env_var(name);
    prefixed_value
        .map(|v| (prefixed, PathBuf::from(v)))
        .or_else(|| plain_value.map(|v| (name.to_owned(), PathBuf::from(v))))
}

fn has_header(include_dir: &Path) -> bool {
    include_dir.join("embree4/rtcore.h").is_file()
}

fn has_library(lib_dir: &Path) -> bool {
    ["libembree4.so", "libembree4.dylib", "embree4.lib"]
        .iter()
        .any(|name| lib_dir.join(name).exists())
}

/// The `lib/` or `lib64/` directory of `prefix` that holds the library.
fn prefix_lib_dir(prefix: &Path) -> Option<PathBuf> {
    ["lib", "lib64"]
        .iter()
        .map(|d| prefix.join(d))
        .find(|d| has_library(d))
}

fn from_prefix(prefix: &Path, source: String) -> Option<Embree> {
    let include_dir = prefix.join("include");
    if !has_header(&include_dir) {
        return None;
    }
    Some(Embree {
        lib_dir: prefix_lib_dir(prefix)?,
        include_dir,
        source,
    })
}

fn find_embree(target: &str) -> Embree {
    let dir = target_env_var(target, "EMBREE_DIR");
    let include = target_env_var(target, "EMBREE_INCLUDE_DIR");
    let lib = target_env_var(target, "EMBREE_LIB_DIR");
    let pkg_config_bin = env_var("PKG_CONFIG");
    env_var("PKG_CONFIG_PATH");
    env_var("PKG_CONFIG_LIBDIR");
    let obscurance_prefix = env_var("OBSCURANCE_EMBREE_PREFIX").map(PathBuf::from);

    if let Some((name, prefix)) = dir {
        return from_prefix(&prefix, name.clone()).unwrap_or_else(|| {
            fail(&format!(
                "{name}={} has no include/embree4/rtcore.h or no lib/ or lib64/ holding \
                 libembree4",
                prefix.display()
            ))
        });
    }
    match (include, lib) {
        (Some((inc_name, include_dir)), Some((lib_name, lib_dir))) => {
            if !has_header(&include_dir) {
                fail(&format!(
                    "{inc_name}={} holds no embree4/rtcore.h",
                    include_dir.display()
                ));
            }
            if !has_library(&lib_dir) {
                fail(&format!(
                    "{lib_name}={} holds no libembree4",
                    lib_dir.display()
                ));
            }
            return Embree {
                include_dir,
                lib_dir,
                source: format!("{inc_name} and {lib_name}"),
            };
        }
        (Some((name, _)), None) | (None, Some((name, _))) => fail(&format!(
            "{name} is set but its partner is not: set both EMBREE_INCLUDE_DIR and \
             EMBREE_LIB_DIR, or EMBREE_DIR alone"
        )),
        (None, None) => {}
    }
    if let Some(found) = pkg_config(pkg_config_bin) {
        return found;
    }
    if let Some(prefix) = obscurance_prefix {
        if let Some(found) = from_prefix(&prefix, "OBSCURANCE_EMBREE_PREFIX".to_owned()) {
            return found;
        }
        println!(
            "embree-sys: OBSCURANCE_EMBREE_PREFIX={} holds no usable Embree 4; trying the \
             system paths",
            prefix.display()
        );
    }
    if let Some(found) = system_paths() {
        return found;
    }
    fail("no Embree 4 found in any of these places")
}

/// `pkg-config embree4`, where a `pkg-config` binary runs. System library directories are not
/// added to the link search path (pkg-config leaves them out of `--libs-only-L`).
fn pkg_config(bin: Option<OsString>) -> Option<Embree> {
    let bin = bin.unwrap_or_else(|| "pkg-config".into());
    let query = |args: &[&str]| -> Option<String> {
        let out = Command::new(&bin).args(args).output().ok()?;
        out.status
            .success()
            .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let version = query(&["--modversion", "embree4"])?;
    let include_dir = PathBuf::from(query(&["--variable=includedir", "embree4"])?);
    let lib_dir = PathBuf::from(query(&["--variable=libdir", "embree4"])?);
    if !has_header(&include_dir) || !has_library(&lib_dir) {
        println!(
            "embree-sys: pkg-config's embree4 {version} ({}, {}) is incomplete; ignoring it",
            include_dir.display(),
            lib_dir.display()
        );
        return None;
    }
    Some(Embree {
        include_dir,
        lib_dir,
        source: format!("pkg-config (embree4 {version})"),
    })
}

fn system_paths() -> Option<Embree> {
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let multiarch = format!("/usr/lib/{arch}-linux-gnu");
    let candidates: [(&str, &[&str]); 2] = [
        ("/usr/include", &[&multiarch, "/usr/lib64", "/usr/lib"]),
        (
            "/usr/local/include",
            &["/usr/local/lib", "/usr/local/lib64"],
        ),
    ];
    candidates.iter().find_map(|(include, libs)| {
        let include_dir = PathBuf::from(include);
        if !has_header(&include_dir) {
            return None;
        }
        let lib_dir = libs.iter().map(PathBuf::from).find(|d| has_library(d))?;
        Some(Embree {
            include_dir,
            lib_dir,
            source: "the system paths".to_owned(),
        })
    })
}

fn fail(reason: &str) -> ! {
    panic!(
        "\n\nembree-sys: cannot build against Embree 4: {reason}.\n\
         \n\
         Looked, in order, at:\n\
         \x20 1. <TARGET>_EMBREE_DIR / EMBREE_DIR (a prefix with include/embree4/ and lib/ or lib64/),\n\
         \x20    or EMBREE_INCLUDE_DIR + EMBREE_LIB_DIR (each also <TARGET>_-prefixed);\n\
         \x20 2. pkg-config embree4 (where a pkg-config binary exists; PKG_CONFIG_PATH is honoured);\n\
         \x20 3. OBSCURANCE_EMBREE_PREFIX (the .embree/ prefix that scripts/setup assembles);\n\
         \x20 4. /usr/include/embree4 with /usr/lib/<arch>-linux-gnu, /usr/lib64 or /usr/lib,\n\
         \x20    and /usr/local/include/embree4 with /usr/local/lib or /usr/local/lib64.\n\
         \n\
         To fix it, do one of:\n\
         \x20 - run scripts/setup (installs libembree-dev where the distribution ships Embree 4,\n\
         \x20   else assembles .embree/); Debian 12 ships only Embree 3;\n\
         \x20 - set EMBREE_DIR to an Embree 4 install prefix;\n\
         \x20 - or build without Embree: cargo build --no-default-features --features obvhs\n"
    )
}

/// `RTC_VERSION_STRING` from `rtcore_config.h`, after checking that the headers are Embree 4.
fn header_version(config_h: &Path) -> String {
    let text = std::fs::read_to_string(config_h)
        .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", config_h.display())));
    let define = |name: &str| {
        text.lines().find_map(|line| {
            let mut words = line.split_whitespace();
            (words.next() == Some("#define") && words.next() == Some(name)).then(|| {
                words
                    .next()
                    .unwrap_or_default()
                    .trim_matches('"')
                    .to_owned()
            })
        })
    };
    let major = define("RTC_VERSION_MAJOR");
    if major.as_deref() != Some("4") {
        fail(&format!(
            "{} declares RTC_VERSION_MAJOR {major:?}, not 4",
            config_h.display()
        ));
    }
    define("RTC_VERSION_STRING")
        .unwrap_or_else(|| fail(&format!("{} has no RTC_VERSION_STRING", config_h.display())))
}

fn generate_bindings(include_dir: &Path, manifest_dir: &Path) {
    let rust_target = bindgen::RustTarget::stable(85, 0).expect("1.85 is a known Rust version");
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let bindings = bindgen::Builder::default()
        .header(manifest_dir.join("wrapper.h").display().to_string())
        .clang_arg(format!("-I{}", include_dir.display()))
        .clang_arg(format!("-I{}", manifest_dir.display()))
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .rust_target(rust_target)
        .rust_edition(bindgen::RustEdition::Edition2024)
        .allowlist_function("rtc.*")
        .allowlist_function("embree_sys_.*")
        .allowlist_type("RTC.*")
        .allowlist_var("RTC.*")
        .size_t_is_usize(true)
        // Macros such as RTC_INVALID_GEOMETRY_ID, `((unsigned int)-1)`, need clang to evaluate.
        .clang_macro_fallback()
        .clang_macro_fallback_build_dir(&out_dir)
        .default_enum_style(bindgen::EnumVariation::NewType {
            is_bitfield: false,
            is_global: false,
        })
        .bitfield_enum(".*Flags")
        .derive_default(true)
        .layout_tests(true)
        .generate_comments(true)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen failed on wrapper.h ({e}); it needs libclang (scripts/setup installs \
                 libclang-dev; LIBCLANG_PATH points bindgen at another one)"
            ))
        });
    let out = out_dir.join("bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));
}

fn compile_shim(include_dir: &Path, manifest_dir: &Path) {
    cc::Build::new()
        .file(manifest_dir.join("csrc/shim.c"))
        .include(include_dir)
        .include(manifest_dir)
        .warnings(true)
        .compile("embree_sys_shim");
}
