//! Why a recording could not be written, exported or read back.
//!
//! Why a leaf of its own: the writer, its thread, the export and the read-back
//! helpers all return these, and none of them should import another for its errors.

use std::path::PathBuf;

/// What went wrong with a recording; every variant that touches a file names it.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created, written or read.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The mcap crate refused (a write or a read of the file).
    #[error("{}: mcap: {source}", path.display())]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// A message could not be turned into JSON (cannot happen with plain data).
    #[error("{}: JSON of {topic}: {source}", path.display())]
    Json {
        path: PathBuf,
        topic: String,
        #[source]
        source: serde_json::Error,
    },
    /// The writer thread went away (it panicked) before `finish`.
    #[error("{}: the recording's writer thread stopped unexpectedly", path.display())]
    WriterGone { path: PathBuf },
    /// A file read back is not what the helpers expect (no summary section, …).
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    /// An agent's trace of a finished run could not be opened or read (export).
    #[error("{}: {message}", path.display())]
    Trace { path: PathBuf, message: String },
}
