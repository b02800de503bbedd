//! `agent`: one agent of the swarm as its own OS process.
//!
//! The coordinator starts one such process per agent (`coordinator agent …`, or the
//! standalone `agent` binary) with the config, the agent's id, the run id and the
//! router's endpoint. The process opens a Zenoh client session, subscribes to its
//! neighbours' sample keys and to the coordinator's control keys, declares its
//! liveliness token last (its "ready"), and runs its own dynamics, controller,
//! adaptive laws and triggering function on `common::control`, publishing its sample
//! only at its events (plus the initial broadcast). Leader targets come from the
//! coordinator. It exits on SIGINT/SIGTERM, when the coordinator's liveliness token
//! vanishes, and (with `--exit-with-parent`) when its parent process changes.

mod args;
mod core;
mod error;
mod links;
mod lockstep;
mod mailbox;
mod protocol;
mod realtime;
mod setup;
mod watch;

use std::future::Future;
use std::process::ExitCode;
use std::time::Duration;

use common::config::Swarm;
use common::keys::RunKeys;
use common::wire::Status;
use tokio::sync::mpsc;

pub use args::AgentArgs;
pub use error::AgentError;
pub use mailbox::Shutdown;
pub use protocol::Summary;
pub use watch::shutdown_signal;

/// The whole agent process: tracing to stderr (`RUST_LOG`), a tokio runtime with one
/// worker, the config, the session, the run. Errors go to stderr with a clear
/// message and a non-zero exit code.
pub fn main_with(args: AgentArgs) -> ExitCode {
    init_tracing();
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("agent {}: error: starting the runtime: {e}", args.id);
            return ExitCode::FAILURE;
        }
    };
    let result = rt.block_on(run_process(&args));
    rt.shutdown_timeout(Duration::from_millis(200));
    match result {
        Ok(summary) => {
            tracing::info!(
                "agent {}: done, {} events in {} steps",
                args.id,
                summary.events,
                summary.steps_done
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("agent {}: error: {e}", args.id);
            ExitCode::from(e.exit_code())
        }
    }
}

/// Logs to stderr through `tracing`, filtered by `RUST_LOG` (default `warn`); colours
/// only on a terminal, so that `logs/agent-<id>.log` stays plain text. Shared by the
/// agent and the coordinator binaries.
pub fn init_tracing() {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .try_init();
}

async fn run_process(args: &AgentArgs) -> Result<Summary, AgentError> {
    let swarm = Swarm::load(&args.config)?;
    check_args(args, &swarm)?;
    let shutdown = shutdown_signal(args.exit_with_parent)?;
    let config = net::client_config(&args.connect, args.connect_timeout_ms)?;
    let session = net::open(config).await?;
    let result = run(args, swarm, &session, shutdown).await;
    // Flush and close; never hang on a router that is gone.
    let _ = tokio::time::timeout(Duration::from_millis(500), session.close()).await;
    result
}

/// The id exists and the run id is a valid key chunk; returns the run's keys.
fn check_args(args: &AgentArgs, swarm: &Swarm) -> Result<RunKeys, AgentError> {
    if args.id == 0 || args.id > swarm.n {
        return Err(AgentError::BadId {
            id: args.id,
            n: swarm.n,
        });
    }
    RunKeys::new(&args.run).map_err(AgentError::BadRun)
}

/// One agent's run on an open `session`, until the run ends or `shutdown` resolves.
pub async fn run<S>(
    args: &AgentArgs,
    swarm: Swarm,
    session: &zenoh::Session,
    shutdown: S,
) -> Result<Summary, AgentError>
where
    S: Future<Output = Shutdown> + Send + 'static,
{
    let keys = check_args(args, &swarm)?;
    let index = args.id - 1;
    let (tx, rx) = mpsc::unbounded_channel();
    let stop_tx = tx.clone();
    let watcher = tokio::spawn(async move {
        let s = shutdown.await;
        let _ = stop_tx.send(mailbox::Input::Shutdown(s));
    });

    let (d, m) = (swarm.system.dim(), swarm.system.inputs());
    let mut core = core::Core::new(swarm, index, args.out.is_some());
    let ids = core.neighbour_ids();
    let subs = links::subscribe(session, &keys, args.id, &ids, &tx).await?;
    let mut out = links::Outbox::declare(session, &keys, args.id).await?;
    // Last: the coordinator starts the run once it has seen every token.
    let token = links::declare_ready(session, &keys, args.id).await?;
    let mut mb = mailbox::Mailbox::new(rx, ids, d, m);

    let result = protocol::drive(&mut core, &mut mb, &mut out, args).await;
    if let Err(e) = &result {
        if !matches!(
            e,
            AgentError::CoordinatorGone { .. }
                | AgentError::Interrupted { .. }
                | AgentError::ParentGone
        ) {
            let _ = out
                .status(&Status::Failed {
                    message: e.to_string(),
                })
                .await;
        }
    }
    watcher.abort();
    drop(token);
    drop(subs);
    result
}
