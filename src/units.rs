//! Quantities for people: byte counts and the memory limits that messages name. Imports
//! nothing, so the error type at the bottom of the crate can use it.

/// The default memory limit's share of the memory the process may use (the `limits` module
/// applies it).
pub const DEFAULT_MEMORY_FRACTION: f64 = 0.8;

/// Where the default memory limit comes from: the smallest of what the machine, the cgroup
/// and the address-space limit allow, of which the default takes a fraction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitSource {
    /// The machine's memory (`MemTotal`).
    Machine,
    /// The cgroup's memory limit (`memory.max`), as a container or a pod sets it.
    Cgroup,
    /// The address space left under `RLIMIT_AS` (`ulimit -v`).
    AddressSpace,
}

impl LimitSource {
    /// The source in words, as a message names it.
    pub fn describe(self) -> &'static str {
        match self {
            LimitSource::Machine => "this machine's memory",
            LimitSource::Cgroup => "the cgroup's memory limit",
            LimitSource::AddressSpace => "the address space left under ulimit -v",
        }
    }
}

/// `NAME 4.0 GiB`, or for a default limit `the default NAME 18.8 GiB (80% of this
/// machine's memory)`: the limit in an error message; `default` says what a default limit
/// is [`DEFAULT_MEMORY_FRACTION`] of.
pub fn describe_limit(name: &str, limit: u64, default: Option<LimitSource>) -> String {
    let shown = format_bytes(limit);
    match default {
        Some(source) => {
            let percent = DEFAULT_MEMORY_FRACTION * 100.0;
            format!(
                "the default {name} {shown} ({percent}% of {})",
                source.describe()
            )
        }
        None => format!("{name} {shown}"),
    }
}

/// `bytes` for people: `7.5 GiB`, `512.0 MiB`, `12 bytes`.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = None;
    for u in UNITS {
        if value < 1024.0 {
            break;
        }
        value /= 1024.0;
        unit = Some(u);
    }
    match unit {
        Some(u) => format!("{value:.1} {u}"),
        None if bytes == 1 => "1 byte".into(),
        None => format!("{bytes} bytes"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_print() {
        assert_eq!(format_bytes(12), "12 bytes");
        assert_eq!(format_bytes(1536), "1.5 KiB");
        assert_eq!(format_bytes(15 << 29), "7.5 GiB");
        assert_eq!(
            describe_limit("--max-memory", 1 << 30, Some(LimitSource::Cgroup)),
            "the default --max-memory 1.0 GiB (80% of the cgroup's memory limit)"
        );
    }
}
