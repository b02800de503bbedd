//! A `run` made ready: the scenario loaded, every option checked, the agent
//! program, credentials, TLS files and access control read — before any process
//! or socket exists, so that a config error fails here.
//!
//! Why this exists: the engine's steps (`sequence`, `plan`) and the live view read
//! the prepared run; a leaf of its own keeps them out of a circle with `engine`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use design::config::{Plan, Swarm};
use wire::keys::RunKeys;
use wire::Mode;

use super::options::RunOptions;
use super::{fleet, router, state};
use crate::process::children;

/// A validated `run` command: everything checked before any process or socket.
pub struct Prepared {
    pub swarm: Swarm,
    pub plans: Vec<Plan>,
    pub out: PathBuf,
    pub base_run_id: String,
    pub mode: Mode,
    pub quiet: bool,
    /// The live view's URL (`--web`), for run.json.
    pub web: Option<String>,
    /// The Foxglove server's URL (`--foxglove`), for run.json.
    pub foxglove: Option<String>,
    pub(super) options: state::Options,
    pub(super) hosts_timeout: Duration,
    /// The router's access control (`--acl-file`), checked.
    pub(super) access_control: Option<String>,
    /// Where the embedded router listens (`--listen`, or its default).
    pub(super) listen: String,
    /// The router to join instead (`--connect`).
    pub(super) connect: Option<String>,
}

impl Prepared {
    /// The scenario file (canonical path), as its agents and the live view load it.
    pub fn config(&self) -> &std::path::Path {
        &self.options.config
    }

    pub fn mode_name(&self) -> &'static str {
        match self.mode {
            Mode::Lockstep => "lockstep",
            Mode::Realtime => "realtime",
        }
    }
}

/// Loads and checks everything the command needs; a config error fails here,
/// before any process exists.
pub fn prepare(args: &RunOptions) -> Result<Prepared> {
    let (mut swarm, plans) = crate::scenario::load(
        &args.config,
        &args.scenario,
        args.trigger.as_deref(),
        &args.network,
    )?;
    if !args.quiet {
        crate::scenario::print_warnings(&swarm);
    }
    if args.plant_cmd.is_some() && !swarm.plant.is_external() {
        swarm.plant = control::plant::PlantModel::External(control::plant::external::External);
    }
    if args.plants_timeout.is_zero() {
        bail!("--plants-timeout-ms must be positive");
    }
    if !(args.speedup.is_finite() && args.speedup > 0.0) {
        bail!("--speedup must be a positive number, not {}", args.speedup);
    }
    if args.hang_timeout.is_zero() {
        bail!("--hang-timeout-ms must be positive");
    }
    let on_failure = args
        .restart_on_failure
        .unwrap_or(swarm.recovery.restart_on_failure);
    let max_restarts = if on_failure {
        args.max_restarts.unwrap_or(swarm.recovery.max_restarts)
    } else {
        0
    };
    let hosts = match &args.hosts {
        Some(names) => {
            let of_agent = swarm.placement.assign(names, swarm.n)?;
            Some(fleet::HostPlan {
                hosts: names.clone(),
                of_agent,
            })
        }
        None => None,
    };
    if let Some(path) = &args.record {
        crate::recording::check_writable(path, &plans)?;
    }
    let base_run_id = args.run_id.clone().unwrap_or_else(router::default_run_id);
    RunKeys::new(&base_run_id).map_err(anyhow::Error::msg)?;
    let mode = args.mode;
    let (program, subcommand) = children::agent_program(args.agent_bin.as_deref())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_out(&swarm.name));
    let config = std::fs::canonicalize(&args.config)
        .with_context(|| format!("locating {}", args.config.display()))?;
    let auth_file = children::checked_auth_file(args.auth_file.as_deref())?;
    let access_control = args
        .acl_file
        .as_deref()
        .map(net::read_access_control)
        .transpose()?;
    let tls = args.tls.read()?;
    if args.connect.is_none() {
        router_tls_complete(tls.as_ref())?;
    }
    let listen = args.listen.clone().unwrap_or_else(|| {
        let proto = if tls.is_some() { "tls" } else { "tcp" };
        format!("{proto}/127.0.0.1:0")
    });
    let mutual = tls.as_ref().is_some_and(net::Tls::mutual);
    if args.connect.is_none() && auth_file.is_none() && !mutual && !is_loopback(&listen) {
        eprintln!(
            "coordinator: warning: listening on {listen} without --auth-file or --tls-ca: \
             anyone who reaches it can join the run's keys"
        );
    }
    Ok(Prepared {
        swarm,
        plans,
        out,
        base_run_id,
        mode,
        quiet: args.quiet,
        access_control,
        listen,
        connect: args.connect.clone(),
        web: None,
        foxglove: None,
        options: state::Options {
            program,
            subcommand,
            config,
            trace_every: args.trace_every,
            endpoint: String::new(),
            mode,
            speedup: args.speedup,
            hang: args.hang_timeout,
            ready_timeout: args.ready_timeout,
            max_restarts,
            host_back: args.host_back.unwrap_or(args.hosts_timeout),
            quiet: args.quiet,
            auth_file,
            tls,
            hosts,
            tolerance: args.tolerance,
            record: args.record.clone(),
            plant_cmd: args.plant_cmd.clone(),
            plants_timeout: args.plants_timeout,
            allow_overload: args.allow_overload,
            observer: args.observer.clone(),
        },
        hosts_timeout: args.hosts_timeout,
    })
}

/// A router of this program over TLS (`run` without `--connect`, `host`) needs every
/// file: its certificate to listen, and the CA with which its own agents check it —
/// and with which it then checks them (mutual TLS).
pub(crate) fn router_tls_complete(tls: Option<&net::Tls>) -> Result<()> {
    let Some(tls) = tls else {
        return Ok(());
    };
    if tls.identity.is_none() {
        bail!(
            "TLS on this router needs --tls-cert and --tls-key (what it presents to its clients)"
        );
    }
    if tls.ca.is_none() {
        bail!(
            "TLS on this router needs --tls-ca: its agents check the router's certificate \
             with it, and the router requires theirs (mutual TLS)"
        );
    }
    Ok(())
}

/// Whether a zenoh endpoint (`tcp/127.0.0.1:0`, `unixsock-stream/...`) is reachable
/// from this host only.
fn is_loopback(endpoint: &str) -> bool {
    let Some((proto, rest)) = endpoint.split_once('/') else {
        return false;
    };
    if proto.starts_with("unixsock") {
        return true;
    }
    let host = rest.rsplit_once(':').map_or(rest, |(h, _)| h);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

#[cfg(test)]
mod tests {
    use super::is_loopback;

    #[test]
    fn loopback_endpoints() {
        for e in [
            "tcp/127.0.0.1:0",
            "tcp/localhost:7447",
            "tcp/[::1]:7447",
            "unixsock-stream//tmp/s",
        ] {
            assert!(is_loopback(e), "{e}");
        }
        for e in [
            "tcp/0.0.0.0:7447",
            "tcp/10.1.2.3:7447",
            "tcp/[::]:1",
            "nonsense",
        ] {
            assert!(!is_loopback(e), "{e}");
        }
    }
}
