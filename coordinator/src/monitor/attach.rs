//! How an observer reaches a running swarm: which run, which router (given, or
//! found from the newest live `run.json`), and the credentials and TLS files it
//! logs in with. The terminal table (`monitor`) and the live view (`monitor --web`)
//! both attach this way.
//!
//! Why this exists: the two observers opened their client sessions each with their
//! own copy of the credentials and TLS handling; one type holds it.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Where and how to attach.
#[derive(Debug, Clone, Default)]
pub struct Attach {
    /// The run id to watch (None: any run on the endpoint).
    pub run: Option<String>,
    /// The router's endpoint (None: from the newest live run.json under `out`).
    pub connect: Option<String>,
    /// Where to look for run.json.
    pub out: PathBuf,
    /// Zenoh `user:password` file (its first line logs in).
    pub auth_file: Option<PathBuf>,
    pub tls: agent::TlsArgs,
}

impl Attach {
    /// A client session of the router at `endpoint`, logged in as the flags say.
    pub async fn open(&self, endpoint: &str) -> Result<zenoh::Session> {
        let credentials = self
            .auth_file
            .as_deref()
            .map(net::read_credentials)
            .transpose()?;
        let tls = self.tls.read()?;
        let config = net::client_config_tls(endpoint, 2000, credentials.as_ref(), tls.as_ref())?;
        net::open(config)
            .await
            .with_context(|| format!("connecting to {endpoint}"))
    }
}
