//! What the benches need from the library's internals (feature `internals`): not part of the
//! public API, and free to change with them.

pub mod backend;
