//! `coordinator host`: the daemon that carries a swarm onto another machine, in the
//! manner of dora-rs's coordinator/daemon split.
//!
//! It runs a Zenoh router on its machine (`--listen`, loopback by default: its agents
//! are clients of it), connected to the coordinator's router or to any router of the
//! user's (`--connect`, e.g. a stock `zenohd`), so the engine between machines is
//! Zenoh itself. It declares itself by liveliness (`affine/@hosts/<name>/alive`),
//! answers the coordinator's orders on its `ctl` key ([`runs`]: spawn a run's agents,
//! hand out their traces and logs, stop), reports its agents' exits on its `events`
//! key, and ends a run's agents when that run's coordinator token goes away. It serves
//! one run after the other, or several at once, until SIGINT or SIGTERM, when it
//! kills and reaps every agent it started. With the `--tls-*` files its router listens
//! on `tls/`, joins `--connect` over TLS, and its agents connect with the same files.

mod options;
mod runs;

pub use options::HostOptions;

use std::future::Future;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use design::config::check_host_name;
use wire::keys::HostKeys;

use crate::process::children;

/// What a host daemon is to be (`coordinator host`'s flags, unchecked).
#[derive(Debug, Clone)]
pub struct HostConfig {
    /// The router to join: the coordinator's endpoint (`coordinator run --listen`) or
    /// a `zenohd`'s, e.g. tcp/192.168.1.10:7447 (tls/… with the --tls-* files).
    /// Retried until it is up.
    pub connect: String,
    /// Where this host's own router listens; its agents connect here [default:
    /// tcp/127.0.0.1:0, or tls/127.0.0.1:0 with the --tls-* files].
    pub listen: Option<String>,
    /// The name `run --hosts` uses for this host (default: the machine's hostname).
    pub name: Option<String>,
    /// Where the agents write their traces and logs, one directory per run
    /// (default: out/host-<name>).
    pub dir: Option<PathBuf>,
    /// Zenoh user/password file (`user:password` lines): this host's router accepts
    /// only those, and logs in to the --connect router with the first, as do its agents.
    pub auth_file: Option<PathBuf>,
    /// Zenoh access control on this host's router (a JSON5 file with zenoh's
    /// `access_control` object), as `run --acl-file`.
    pub acl_file: Option<PathBuf>,
    /// Run the agents from this standalone `agent` binary instead of this executable.
    pub agent_bin: Option<PathBuf>,
    // TLS: all three files. This host's router listens on tls/, presents
    // --tls-cert to its agents and requires theirs (signed by --tls-ca: mutual TLS),
    // and joins --connect (a tls/ endpoint) presenting the same certificate; its
    // agents get the same files.
    pub tls: agent::TlsArgs,
}

/// Opens the host's router joined to `args.connect` and serves until SIGINT/SIGTERM.
pub async fn start(args: HostConfig) -> Result<()> {
    let name = match &args.name {
        Some(n) => n.clone(),
        None => default_name(),
    };
    check_host_name(&name).map_err(|m| anyhow::anyhow!("--name: {m}"))?;
    let auth_file = children::checked_auth_file(args.auth_file.as_deref())?;
    let tls = args.tls.read()?;
    crate::engine::router_tls_complete(tls.as_ref())?;
    let listen = args.listen.clone().unwrap_or_else(|| {
        let proto = if tls.is_some() { "tls" } else { "tcp" };
        format!("{proto}/127.0.0.1:0")
    });
    let (program, subcommand) = children::agent_program(args.agent_bin.as_deref())?;
    let dir = args
        .dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("host-{name}")));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let dir = std::fs::canonicalize(&dir).with_context(|| format!("locating {}", dir.display()))?;
    let credentials = auth_file
        .as_deref()
        .map(net::read_credentials)
        .transpose()?;
    let access_control = args
        .acl_file
        .as_deref()
        .map(net::read_access_control)
        .transpose()?;
    let config = net::router_config(&net::RouterOptions {
        listen: listen.clone(),
        auth_file: auth_file.clone(),
        connect: vec![args.connect.clone()],
        credentials,
        access_control,
        tls: tls.clone(),
        ..net::RouterOptions::default()
    })
    .with_context(|| format!("configuring the router ({listen} → {})", args.connect))?;
    let session = net::open(config)
        .await
        .with_context(|| format!("listening on {listen}"))?;
    let endpoint = net::bound_endpoint(&session).await?;
    eprintln!(
        "coordinator host {name}: router on {endpoint}, joining {}",
        args.connect
    );
    let opts = HostOptions {
        name,
        dir,
        program,
        subcommand,
        auth_file,
        tls,
    };
    let result = serve(
        &session,
        &endpoint,
        &opts,
        crate::process::shutdown_signal(),
    )
    .await;
    let _ = tokio::time::timeout(Duration::from_secs(1), session.close()).await;
    result
}

/// Serves the coordinators' orders on `session` (a router whose agents connect at
/// `endpoint`) until `shutdown` resolves; every agent started is killed and reaped
/// before it returns.
pub async fn serve(
    session: &zenoh::Session,
    endpoint: &str,
    opts: &HostOptions,
    shutdown: impl Future<Output = &'static str>,
) -> Result<()> {
    let keys = HostKeys::new(&opts.name).map_err(anyhow::Error::msg)?;
    let mut runs = runs::Runs::declare(session, &keys, endpoint, opts).await?;
    let _token = session
        .liveliness()
        .declare_token(keys.alive())
        .await
        .map_err(|e| anyhow::anyhow!("declaring {}: {e}", keys.alive()))?;
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            name = &mut shutdown => {
                eprintln!("coordinator host {}: {name}: stopping every agent", opts.name);
                break;
            }
            r = runs.next() => r?,
        }
    }
    runs.stop_all();
    Ok(())
}

/// The machine's hostname, made a valid host name ('-' for what a key cannot hold).
fn default_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: gethostname writes at most buf.len() bytes into buf.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let raw = if ok {
        let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
        String::from_utf8_lossy(&buf[..end]).into_owned()
    } else {
        String::new()
    };
    let name: String = raw
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if name.is_empty() {
        "host".to_owned()
    } else {
        name
    }
}
