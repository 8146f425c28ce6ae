//! The Embree device: creation from a [`BackendConfig`], the version check, the error and
//! memory callbacks, and the device properties the backend reports.

use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{self, AssertUnwindSafe};
use std::ptr::{self, NonNull};
use std::sync::Mutex;
use std::sync::atomic::{AtomicIsize, Ordering};

use embree_sys as sys;

use crate::backend::api::BackendConfig;
use crate::error::{Error, Result};

/// What the device's callbacks record. It lives on the heap, at an address Embree holds as the
/// callbacks' user pointer, for as long as the device.
#[derive(Default)]
struct CallbackState {
    /// The first error Embree reported since the last [`Device::check`]: code and message.
    first_error: Mutex<Option<(u32, String)>>,
    /// Bytes Embree holds, as its memory monitor reports allocations and frees.
    bytes: AtomicIsize,
}

/// The error callback. It only records the first error; it never unwinds into Embree.
unsafe extern "C" fn record_error(
    user_ptr: *mut c_void,
    code: sys::RTCError,
    message: *const c_char,
) {
    // Nothing in the body is expected to panic, but a panic must not cross the FFI boundary.
    let _ = panic::catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `user_ptr` is the `CallbackState` box registered with this callback in
        // `Device::new`; it outlives the device, and only shared references are made to it.
        let state = unsafe { &*user_ptr.cast::<CallbackState>() };
        let message = if message.is_null() {
            String::new()
        } else {
            // SAFETY: Embree passes a NUL-terminated string valid for the callback's duration.
            unsafe { CStr::from_ptr(message) }
                .to_string_lossy()
                .into_owned()
        };
        let mut first = state
            .first_error
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        first.get_or_insert((code.0, message));
    }));
}

/// The memory monitor: keeps a running total of the bytes Embree holds. It always lets the
/// allocation go ahead.
unsafe extern "C" fn monitor_memory(user_ptr: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: as in `record_error`: the registered `CallbackState`, alive as long as the device.
    let state = unsafe { &*user_ptr.cast::<CallbackState>() };
    state.bytes.fetch_add(bytes, Ordering::Relaxed);
    true
}

/// An Embree device. It owns one reference to the `RTCDevice` and the state its callbacks write
/// to; everything built on it must be released before it is dropped (the scene types hold the
/// device and release their scene first).
pub(crate) struct Device {
    raw: NonNull<sys::RTCDeviceTy>,
    /// A `Box<CallbackState>` turned into a raw pointer (so that moving the `Device` does not
    /// retag what Embree holds), freed in `Drop`.
    state: NonNull<CallbackState>,
}

// SAFETY: an Embree device may be used from any thread (its API calls are thread-safe); the
// callback state is a Mutex and an atomic. `Device` is deliberately not `Sync`: only a
// committed scene is shared between threads.
unsafe impl Send for Device {}

impl Device {
    /// Creates a device configured from `config` (`threads`: `None` or `Some(0)` lets Embree use
    /// every hardware thread for builds) and checks that the loaded library is Embree 4, no
    /// older than the headers the bindings were generated from.
    pub(crate) fn new(config: &BackendConfig) -> Result<Self> {
        let config_string = match config.threads {
            Some(n) if n > 0 => format!("threads={n}"),
            _ => String::new(),
        };
        Self::from_config_string(&config_string)
    }

    /// Creates a device from Embree's configuration string (`threads=N,...`).
    fn from_config_string(config_string: &str) -> Result<Self> {
        let config_c = CString::new(config_string).map_err(|_| {
            Error::InvalidConfig(format!(
                "embree config {config_string:?} contains a NUL byte"
            ))
        })?;
        // SAFETY: `config_c` is a NUL-terminated string that outlives the call.
        let raw = unsafe { sys::rtcNewDevice(config_c.as_ptr()) };
        let Some(raw) = NonNull::new(raw) else {
            return Err(creation_error());
        };
        let state = NonNull::from(Box::leak(Box::<CallbackState>::default()));
        let user_ptr = state.as_ptr().cast::<c_void>();
        // SAFETY: `raw` is a live device; the callbacks match Embree's signatures and
        // `user_ptr` points to the boxed state, which `Device` keeps until after it has
        // unregistered the callbacks and released the device.
        unsafe {
            sys::rtcSetDeviceErrorFunction(raw.as_ptr(), Some(record_error), user_ptr);
            sys::rtcSetDeviceMemoryMonitorFunction(raw.as_ptr(), Some(monitor_memory), user_ptr);
        }
        let device = Device { raw, state };
        device.check("creating the device")?;
        device.check_version()?;
        Ok(device)
    }

    /// The raw handle, for calls that take one.
    pub(crate) fn raw(&self) -> sys::RTCDevice {
        self.raw.as_ptr()
    }

    /// The first error Embree reported since the last check, as an [`Error::Embree`] whose
    /// message says what was being done. Call it after creation and commits, never per ray.
    pub(crate) fn check(&self, doing: &str) -> Result<()> {
        let mut first = self
            .state()
            .first_error
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        match first.take() {
            None => Ok(()),
            Some((code, message)) => Err(Error::Embree {
                code,
                message: format!("{doing}: {} ({})", message.trim(), error_name(code)),
            }),
        }
    }

    /// An integer device property.
    pub(crate) fn property(&self, property: sys::RTCDeviceProperty) -> isize {
        // SAFETY: `self.raw` is a live device; unknown properties are reported through the
        // error callback, not undefined behaviour.
        unsafe { sys::rtcGetDeviceProperty(self.raw(), property) }
    }

    /// Whether a boolean device property is set.
    pub(crate) fn supports(&self, property: sys::RTCDeviceProperty) -> bool {
        self.property(property) != 0
    }

    /// The library's version as `major.minor.patch`, e.g. `"4.4.0"`.
    pub(crate) fn version(&self) -> String {
        let v = self.property(sys::RTCDeviceProperty::RTC_DEVICE_PROPERTY_VERSION);
        format!("{}.{}.{}", v / 10000, v / 100 % 100, v % 100)
    }

    /// Bytes Embree holds on this device now, as its memory monitor counted them.
    pub(crate) fn bytes_held(&self) -> isize {
        self.state().bytes.load(Ordering::Relaxed)
    }

    fn state(&self) -> &CallbackState {
        // SAFETY: `self.state` comes from a live Box that is freed only in `Drop`; all access
        // to it (here and in the callbacks) is through shared references.
        unsafe { self.state.as_ref() }
    }

    fn check_version(&self) -> Result<()> {
        let version = self.property(sys::RTCDeviceProperty::RTC_DEVICE_PROPERTY_VERSION);
        self.check("querying the library version")?;
        let headers = sys::RTC_VERSION as isize;
        if version / 10000 != 4 || version < headers {
            return Err(Error::InvalidConfig(format!(
                "the loaded Embree library is version {} but the bindings need 4.x no older \
                 than their headers' {} (check which libembree4 the loader finds, e.g. with ldd)",
                self.version(),
                sys::HEADER_VERSION
            )));
        }
        Ok(())
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `self.raw` is live and this is its owner's single release. The callbacks are
        // unregistered first so that nothing can reach `self.state` once it is freed, even if
        // Embree kept the device alive for objects we failed to release. `self.state` came from
        // `Box::leak` and is freed exactly once, here.
        unsafe {
            sys::rtcSetDeviceErrorFunction(self.raw(), None, ptr::null_mut());
            sys::rtcSetDeviceMemoryMonitorFunction(self.raw(), None, ptr::null_mut());
            sys::rtcReleaseDevice(self.raw());
            drop(Box::from_raw(self.state.as_ptr()));
        }
    }
}

/// The error of a failed `rtcNewDevice`, which Embree reports through the null device.
fn creation_error() -> Error {
    // SAFETY: the null device is valid for these two queries; the message, when not null, is a
    // NUL-terminated string that stays valid until the next Embree call on this thread.
    let (code, message) = unsafe {
        let code = sys::rtcGetDeviceError(ptr::null_mut());
        let message = sys::rtcGetDeviceLastErrorMessage(ptr::null_mut());
        let message = if message.is_null() {
            String::new()
        } else {
            CStr::from_ptr(message).to_string_lossy().into_owned()
        };
        (code.0, message)
    };
    Error::Embree {
        code,
        message: format!(
            "creating the device: {} ({})",
            message.trim(),
            error_name(code)
        ),
    }
}

/// The name of an `RTCError` code, e.g. `"RTC_ERROR_INVALID_ARGUMENT"`.
fn error_name(code: u32) -> String {
    // SAFETY: rtcGetErrorString accepts any code and returns a static string or null.
    let name = unsafe { sys::rtcGetErrorString(sys::RTCError(code)) };
    if name.is_null() {
        return format!("RTCError {code}");
    }
    // SAFETY: a non-null result is a NUL-terminated static string.
    unsafe { CStr::from_ptr(name) }
        .to_string_lossy()
        .into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_reports_embree_4_and_records_errors() {
        let device = Device::new(&BackendConfig {
            threads: Some(1),
            ..BackendConfig::default()
        })
        .expect("device");
        assert!(device.version().starts_with("4."), "{}", device.version());
        // An unknown property is an invalid argument, recorded by the callback, reported once.
        device.property(sys::RTCDeviceProperty(12345));
        let err = device
            .check("querying a bogus property")
            .expect_err("recorded error");
        match err {
            Error::Embree { code, message } => {
                assert_eq!(code, sys::RTCError::RTC_ERROR_INVALID_ARGUMENT.0);
                assert!(
                    message.starts_with("querying a bogus property: "),
                    "{message}"
                );
            }
            other => panic!("unexpected error {other:?}"),
        }
        device
            .check("after taking the error")
            .expect("no error left");
    }

    #[test]
    fn failed_creation_reports_embree_s_message() {
        let err = Device::from_config_string("threads=abc")
            .err()
            .expect("creation fails");
        match err {
            Error::Embree { code, message } => {
                assert_ne!(code, sys::RTCError::RTC_ERROR_NONE.0);
                assert!(message.starts_with("creating the device: "), "{message}");
                assert!(message.contains("integer expected"), "{message}");
            }
            other => panic!("unexpected error {other:?}"),
        }
    }
}
