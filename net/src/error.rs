//! Errors of session set-up, each naming what was being done.

/// Why a Zenoh session could not be configured or opened.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// A configuration key was refused (a bug of this crate or a bad endpoint).
    #[error("zenoh config {key} = {value}: {message}")]
    Config {
        key: &'static str,
        value: String,
        message: String,
    },
    #[error("auth file {path}: {message}")]
    Auth { path: String, message: String },
    /// A TLS file (`--tls-ca`, `--tls-cert`, `--tls-key`) missing, unreadable or not
    /// what it should be; `what` is "CA certificate", "certificate" or "private key".
    #[error("TLS {what} file {path}: {message}")]
    Tls {
        what: &'static str,
        path: String,
        message: String,
    },
    /// TLS files and endpoints that do not fit together (e.g. a `tcp/` endpoint with
    /// TLS files, which zenoh would silently ignore).
    #[error("{0}")]
    TlsSetup(String),
    #[error("access-control file {path}: {message}")]
    Acl { path: String, message: String },
    #[error("opening the zenoh session: {0}")]
    Open(String),
    #[error("the router session listens on no locator")]
    NoLocator,
    #[error("declaring {what} on {key}: {message}")]
    Declare {
        what: &'static str,
        key: String,
        message: String,
    },
}
