//! The memory a job may use: the limit an estimate is checked against before the large
//! buffers it sizes are allocated, so a job over it fails with [`Error::Memory`] naming the
//! estimate and the limit instead of aborting mid-way.
//!
//! The limit is the caller's (`--max-memory`), else [`DEFAULT_MEMORY_FRACTION`] of the least
//! of the machine's memory, the cgroup's `memory.max` (a container's or a Kubernetes pod's
//! limit) and the address space left under `RLIMIT_AS` (`ulimit -v`).

use crate::error::{Error, Result};
pub use crate::units::{DEFAULT_MEMORY_FRACTION, LimitSource};

/// Bytes a process holds before any job: the program, its libraries and thread stacks.
pub const BASE_BYTES: u64 = 16 << 20;

/// What a job (or a load) is estimated to need at its peak.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// The job (`render`, `lightmap bake`, `loading the mesh`, ...).
    pub job: &'static str,
    /// Bytes at the peak.
    pub bytes: u64,
    /// What the size comes from, in words (`16384×16384 image`).
    pub detail: String,
}

impl MemoryEstimate {
    /// Fails with [`Error::Memory`] when the estimate exceeds `max_memory`, or without one
    /// the default limit ([`memory_limit`]).
    pub fn check(&self, max_memory: Option<u64>) -> Result<()> {
        let (limit, default) = match max_memory {
            Some(limit) => (limit, None),
            None => match default_memory_limit() {
                Some((limit, source)) => (limit, Some(source)),
                None => return Ok(()),
            },
        };
        if self.bytes > limit {
            return Err(Error::Memory {
                job: self.job,
                needs: self.bytes,
                detail: self.detail.clone(),
                limit,
                default,
            });
        }
        Ok(())
    }
}

/// The limit a job runs under: `max_memory`, else the default ([`default_memory_limit`]; no
/// limit where nothing can be read).
pub fn memory_limit(max_memory: Option<u64>) -> Option<u64> {
    max_memory.or_else(|| default_memory_limit().map(|(limit, _)| limit))
}

/// [`DEFAULT_MEMORY_FRACTION`] of [`available_memory`], and where that comes from.
pub fn default_memory_limit() -> Option<(u64, LimitSource)> {
    let (bytes, source) = available_memory()?;
    Some(((bytes as f64 * DEFAULT_MEMORY_FRACTION) as u64, source))
}

/// The memory this process may use: the least of `MemTotal` (`/proc/meminfo`), its cgroup's
/// memory limit and the address space `RLIMIT_AS` leaves it (`/proc/self/limits` less the
/// `VmSize` it already maps), with the one that set it; `None` where none can be read.
pub fn available_memory() -> Option<(u64, LimitSource)> {
    let machine = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| meminfo_total(&text));
    let address_space = std::fs::read_to_string("/proc/self/limits")
        .ok()
        .and_then(|text| address_space_limit(&text))
        .map(|limit| {
            let mapped = std::fs::read_to_string("/proc/self/status")
                .ok()
                .and_then(|text| status_vm_size(&text))
                .unwrap_or(0);
            limit.saturating_sub(mapped)
        });
    [
        (machine, LimitSource::Machine),
        (cgroup_memory_max(), LimitSource::Cgroup),
        (address_space, LimitSource::AddressSpace),
    ]
    .into_iter()
    .filter_map(|(bytes, source)| Some((bytes?, source)))
    .min_by_key(|&(bytes, _)| bytes)
}

/// The memory limit of this process's cgroup, where one is set: `memory.max` (cgroup v2) or
/// `memory.limit_in_bytes` (v1), under the process's own cgroup or, inside a container that
/// mounts only its own, at the root.
fn cgroup_memory_max() -> Option<u64> {
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut files = Vec::new();
    for line in cgroups.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next(), parts.next()?, parts.next()?);
        let path = path.trim_end_matches('/');
        if controllers.is_empty() {
            files.push(format!("/sys/fs/cgroup{path}/memory.max"));
            files.push("/sys/fs/cgroup/memory.max".into());
        } else if controllers.split(',').any(|c| c == "memory") {
            files.push(format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes"));
            files.push("/sys/fs/cgroup/memory/memory.limit_in_bytes".into());
        }
    }
    files
        .iter()
        .filter_map(|f| std::fs::read_to_string(f).ok()?.trim().parse::<u64>().ok())
        .min()
}

/// `MemTotal` of a `/proc/meminfo` text, in bytes.
fn meminfo_total(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The soft `Max address space` of a `/proc/self/limits` text, in bytes; `None` where it is
/// unlimited.
fn address_space_limit(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("Max address space"))?;
    let soft = line["Max address space".len()..]
        .split_whitespace()
        .next()?;
    soft.parse().ok()
}

/// `VmSize` of a `/proc/self/status` text, in bytes.
fn status_vm_size(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("VmSize:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_read() {
        let text = "MemTotal:       24521740 kB\nMemFree: 1 kB\n";
        assert_eq!(meminfo_total(text), Some(24_521_740 * 1024));
        assert_eq!(meminfo_total("MemFree: 1 kB\n"), None);
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max stack size            8388608              unlimited            bytes     \n\
                      Max address space         6144000000           unlimited            bytes     \n";
        assert_eq!(address_space_limit(limits), Some(6_144_000_000));
        let unlimited =
            "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(address_space_limit(unlimited), None);
        assert_eq!(
            status_vm_size("Name: x\nVmSize:\t  123456 kB\n"),
            Some(123_456 * 1024)
        );
    }

    #[test]
    fn a_job_over_its_limit_names_the_estimate_and_the_limit() {
        let estimate = MemoryEstimate {
            job: "render",
            bytes: 15 << 29,
            detail: "16384×16384 image".into(),
        };
        assert!(estimate.check(Some(8 << 30)).is_ok());
        let err = estimate.check(Some(4 << 30)).unwrap_err().to_string();
        assert_eq!(
            err,
            "render needs about 7.5 GiB (16384×16384 image), more than the memory limit 4.0 GiB"
        );
    }
}
