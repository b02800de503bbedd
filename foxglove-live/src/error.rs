//! The crate's errors, in a leaf of their own so that every other module can name
//! them without importing from the crate root.

use std::io;

/// What can go wrong when starting a Foxglove server.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The address is not `HOST:PORT`, or names no address.
    #[error("foxglove server: {addr:?} is not a listening address (HOST:PORT, e.g. 127.0.0.1:8765): {reason}")]
    Address { addr: String, reason: String },
    /// The operating system refused the socket (most often: the port is in use).
    #[error("foxglove server: cannot listen on {addr}: {source}")]
    Bind {
        addr: String,
        #[source]
        source: io::Error,
    },
    /// `Server::bind` was called outside a tokio runtime.
    #[error("foxglove server: Server::bind must be called inside a tokio runtime")]
    NoRuntime,
}
