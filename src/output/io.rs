//! The I/O errors of the writers, naming the file written.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// An I/O error while writing `path`, for use inside write closures.
pub(crate) fn write_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

/// Flushes a writer, naming `path` on error.
pub(crate) fn flush(w: &mut impl Write, path: &Path) -> Result<()> {
    w.flush().map_err(write_error(path))
}
