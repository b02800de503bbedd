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
