//! `coordinator run`: the swarm over Zenoh, one OS process per agent.
//!
//! The coordinator opens a router session on loopback, and for each plan of the
//! selector spawns a fresh swarm of agent processes as its direct children, waits for
//! every liveliness token, supplies the leaders' targets, starts the run (lockstep:
//! paced instants, bit-identical to `simulate`; real time: every agent on its own
//! clock), counts every sample it sees on the wire, and writes the same `report.json`
//! as `simulate` plus the wire figures. Every child is killed and reaped on every exit
//! path (see [`crate::process::children`]); config errors fail before any process exists.

mod control;
mod failure;
mod fleet;
mod hang;
mod hostloss;
mod inbox;
mod lockstep;
mod observe;
mod options;
mod pace;
mod plan;
mod prepare;
mod realtime;
mod remote;
mod restart;
mod results;
mod router;
mod sequence;
mod setup;
mod slices;
mod state;
mod stitch;

use std::future::Future;

use anyhow::Result;
use report::Report;

pub use failure::{id_list, RunFailure};
pub use observe::{Observer, RunEvent};
pub use options::RunOptions;
pub(crate) use prepare::router_tls_complete;
pub use prepare::{prepare, Prepared};
pub use router::open as open_router;

/// The router of a prepared run: the embedded one listening where `prepared` says,
/// or a client session of the router `--connect` names. Returns the session and the
/// endpoint its agents connect to.
pub async fn open_session(prepared: &Prepared) -> Result<(zenoh::Session, String)> {
    if std::env::var_os("ZENOH_RUNTIME").is_some() {
        // The agents' one-worker layout starves a router under load (zenoh closes
        // links it cannot push to); it is meant for the agents only.
        eprintln!("coordinator: warning: ZENOH_RUNTIME is set and applies to the router too");
    }
    match &prepared.connect {
        Some(endpoint) => {
            let session = router::connect(
                endpoint,
                prepared.options.auth_file.as_deref(),
                prepared.options.tls.as_ref(),
            )
            .await?;
            eprintln!(
                "coordinator: run {} on the router at {endpoint}",
                prepared.base_run_id
            );
            Ok((session, endpoint.clone()))
        }
        None => {
            let (session, endpoint) = router::open_with(
                &prepared.listen,
                prepared.swarm.n,
                prepared.options.auth_file.as_deref(),
                prepared.access_control.clone(),
                prepared.options.tls.clone(),
            )
            .await?;
            eprintln!(
                "coordinator: run {} listening on {endpoint}",
                prepared.base_run_id
            );
            Ok((session, endpoint))
        }
    }
}

/// Runs every plan of `prepared` on the router `session` listening on `endpoint`,
/// one fresh swarm after the other, until done or until `shutdown` resolves (with
/// the signal's name): then every agent is killed and reaped and the run fails.
pub async fn run_on(
    prepared: &Prepared,
    session: &zenoh::Session,
    endpoint: &str,
    shutdown: impl Future<Output = &'static str>,
) -> Result<Vec<Report>> {
    let run = async {
        if let Some(hosts) = &prepared.options.hosts {
            let remote = hosts.remote_hosts();
            if !remote.is_empty() {
                if !prepared.quiet {
                    eprintln!("coordinator: waiting for hosts {}", remote.join(", "));
                }
                remote::wait_hosts(session, &remote, prepared.hosts_timeout).await?;
            }
        }
        sequence::run_plans(prepared, session, endpoint).await
    };
    tokio::select! {
        biased;
        name = shutdown => Err(anyhow::anyhow!("interrupted by {name}; every agent was stopped")),
        r = run => r,
    }
}
