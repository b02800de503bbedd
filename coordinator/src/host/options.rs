//! A validated `coordinator host` command: what the daemon and its runs share.
//!
//! Why this exists: the daemon (`host/mod.rs`) builds it from the arguments and the
//! run server (`host/runs.rs`) reads it; a leaf of its own keeps the two out of an
//! import circle.

use std::path::PathBuf;

/// A validated `host` command.
#[derive(Debug, Clone)]
pub struct HostOptions {
    pub name: String,
    pub dir: PathBuf,
    pub program: PathBuf,
    pub subcommand: bool,
    pub auth_file: Option<PathBuf>,
    /// The TLS files (checked) its agents connect with.
    pub tls: Option<net::Tls>,
}
