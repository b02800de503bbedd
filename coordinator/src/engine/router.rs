//! The coordinator's Zenoh router session (listening on loopback, port chosen at run
//! time unless `--listen` says otherwise; over TLS with the `--tls-*` files), or its
//! client session on an existing router (`--connect`), the run id, and
//! `DIR/run.json`, which tells other tools (`monitor`, tests) where to find the
//! running swarm.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

/// Opens the router and reads back the endpoint it actually listens on.
pub async fn open(
    listen: &str,
    n: usize,
    auth_file: Option<&Path>,
) -> Result<(zenoh::Session, String)> {
    open_with(listen, n, auth_file, None, None).await
}

/// [`open`] with zenoh access control (`--acl-file`) and TLS (`--tls-*`), both
/// already read and checked.
pub async fn open_with(
    listen: &str,
    n: usize,
    auth_file: Option<&Path>,
    access_control: Option<String>,
    tls: Option<net::Tls>,
) -> Result<(zenoh::Session, String)> {
    let config = net::router_config(&net::RouterOptions {
        listen: listen.to_owned(),
        max_sessions: n,
        auth_file: auth_file.map(Path::to_path_buf),
        access_control,
        tls,
        ..net::RouterOptions::default()
    })
    .with_context(|| format!("configuring the router to listen on {listen}"))?;
    let session = net::open(config)
        .await
        .with_context(|| format!("listening on {listen}"))?;
    let endpoint = net::bound_endpoint(&session).await?;
    Ok((session, endpoint))
}

/// Opens a client session on an existing router at `endpoint` (`run --connect`, e.g.
/// a stock `zenohd`), logging in with the first entry of `auth_file` if given, over
/// TLS with `tls`.
pub async fn connect(
    endpoint: &str,
    auth_file: Option<&Path>,
    tls: Option<&net::Tls>,
) -> Result<zenoh::Session> {
    let credentials = auth_file.map(net::read_credentials).transpose()?;
    let config = net::client_config_tls(endpoint, 10_000, credentials.as_ref(), tls)
        .with_context(|| format!("configuring a client of {endpoint}"))?;
    net::open(config)
        .await
        .with_context(|| format!("connecting to the router at {endpoint}"))
}

/// A short id unique enough on one host: the pid and the time.
pub fn default_run_id() -> String {
    let ms = net::unix_ns() / 1_000_000;
    format!("{}-{}", std::process::id(), base36(ms % 36u64.pow(6)))
}

fn base36(mut x: u64) -> String {
    const DIGITS: &[u8] = b"0123456789abcdefghijklmnopqrstuvwxyz";
    let mut s = Vec::new();
    loop {
        s.push(DIGITS[(x % 36) as usize]);
        x /= 36;
        if x == 0 {
            break;
        }
    }
    s.reverse();
    String::from_utf8_lossy(&s).into_owned()
}

/// The contents of `run.json`, rewritten as a plan goes (`state`, `agent_pids`).
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    /// The run id in the keys of the current plan (`affine/<run_id>/…`).
    pub run_id: String,
    /// The id given to (or chosen for) the whole command.
    pub base_run_id: String,
    pub endpoint: String,
    /// The coordinator's pid.
    pub pid: u32,
    pub config: PathBuf,
    /// The plan now running.
    pub scenario: String,
    pub mode: &'static str,
    pub plan_index: usize,
    pub plans: Vec<String>,
    /// The scenario directory of the current plan (logs, traces, report).
    pub dir: PathBuf,
    /// "starting", "spawned", "running", "finished".
    pub state: &'static str,
    /// Pids of agents 1..=n once spawned (on their hosts); a restarted agent's
    /// entry is its new process's, rewritten as soon as it is spawned.
    pub agent_pids: Vec<u32>,
    /// Per agent, which process of it runs now: 0 the first, k after its k-th
    /// restart (its log is `logs/agent-<id>.restart-<k>.log`).
    pub agent_incarnations: Vec<u32>,
    /// The coordinator's Zenoh session (32 hex digits): the only session whose
    /// control the agents and the live views take.
    pub coordinator_source: String,
    /// The Zenoh session bound to each agent (32 hex digits): the `Members` table,
    /// written before each broadcast of it (the first before "running", one when a
    /// restarted agent rejoins).
    pub agent_sources: Vec<String>,
    /// The host each agent runs on (`local`: this machine), once spawned.
    pub agent_hosts: Vec<String>,
    /// The live view's URL (`--web`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub web: Option<String>,
    /// The Foxglove WebSocket server's URL (`--foxglove`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub foxglove: Option<String>,
}

/// `run.json` and where it goes, carried by a plan in progress so that a restart
/// can rewrite it.
#[derive(Debug, Clone)]
pub struct RunJson {
    pub out: PathBuf,
    pub info: RunInfo,
}

impl RunJson {
    /// Writes it (see [`write_run_json`]).
    pub fn write(&self) -> Result<()> {
        write_run_json(&self.out, &self.info)
    }

    /// Writes it, a failure only logged (mid-run: the run goes on).
    pub fn write_or_warn(&self) {
        if let Err(e) = self.write() {
            tracing::warn!("{e:#}");
        }
    }
}

/// Writes `out/run.json` (write then rename: a reader never sees half a file).
pub fn write_run_json(out: &Path, info: &RunInfo) -> Result<()> {
    let path = out.join("run.json");
    let text = serde_json::to_string_pretty(info).context("serializing run.json")?;
    let tmp = out.join("run.json.tmp");
    std::fs::write(&tmp, text + "\n").with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_ids_are_valid_key_chunks() {
        let id = default_run_id();
        assert!(wire::keys::RunKeys::new(&id).is_ok(), "{id}");
        assert_eq!(base36(0), "0");
        assert_eq!(base36(36), "10");
    }
}
