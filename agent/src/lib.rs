//! `agent`: one agent of the swarm as its own OS process.
//!
//! The coordinator starts one such process per agent (`coordinator agent …`, or the
//! standalone `agent` binary) with the agent's id, the run id and the router's
//! endpoint. The process opens a Zenoh client session, asks the coordinator for its
//! own slice of the scenario (`wire::AgentSlice`: it never reads the whole
//! file), subscribes to its neighbours' sample keys and to the coordinator's control
//! keys, declares its liveliness token last (its "ready"), and steps its own
//! `control::Node`, publishing its sample only at its events (plus the initial
//! broadcast). Leader targets come from the coordinator. It exits on SIGINT/SIGTERM,
//! when the coordinator's liveliness token vanishes, and (with `--exit-with-parent`)
//! when its parent process changes.

mod args;
mod compute;
mod error;
mod filing;
mod hub;
mod incoming;
mod instants;
mod lockstep;
mod mailbox;
mod members;
mod outbox;
mod outcome;
mod plant;
mod protocol;
mod realtime;
mod setup;
mod subscriptions;
mod ticks;
mod watch;

use std::future::Future;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::mpsc;
use wire::keys::RunKeys;
use wire::members::SourceId;
use wire::AgentSlice;
use wire::{self, Status};

pub use args::{tls_flags, AgentArgs, TlsArgs};
pub use error::AgentError;
pub use mailbox::Shutdown;
pub use protocol::Summary;
pub use watch::shutdown_signal;

/// The whole agent process: tracing to stderr (`RUST_LOG`), a tokio runtime with one
/// worker, the config, the session, the run. Errors go to stderr with a clear
/// message and a non-zero exit code.
pub fn main_with(args: AgentArgs) -> ExitCode {
    init_tracing();
    if args.exit_with_parent {
        if let Err(e) = watch::die_with_parent(args.parent_pid) {
            eprintln!("agent {}: error: {e}", args.id);
            return ExitCode::from(e.exit_code());
        }
    }
    let rt = match net::runtime(1) {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("agent {}: error: starting the runtime: {e}", args.id);
            return ExitCode::FAILURE;
        }
    };
    // The run goes on the runtime's one worker, which also owns the timer: a tick
    // is then one wake-up of one thread (with `block_on` alone the future would run
    // on this thread and every tick would hop between two threads).
    let id = args.id;
    let result = rt
        .block_on(rt.spawn(async move { run_process(&args).await }))
        .unwrap_or_else(|e| {
            Err(AgentError::Protocol(format!(
                "agent {id}: the run task failed: {e}"
            )))
        });
    rt.shutdown_timeout(Duration::from_millis(200));
    match result {
        Ok(summary) => {
            tracing::info!(
                "agent {}: done, {} events in {} steps",
                id,
                summary.events,
                summary.steps_done
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("agent {id}: error: {e}");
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
    let keys = check_args(args)?;
    let shutdown = shutdown_signal()?;
    let credentials = match &args.auth_file {
        Some(path) => Some(net::read_credentials(path)?),
        None => None,
    };
    let tls = args.tls.read()?;
    let config = net::client_config_tls(
        &args.connect,
        args.connect_timeout_ms,
        credentials.as_ref(),
        tls.as_ref(),
    )?;
    let session = net::open(config).await?;
    let result = match fetch_slice(&session, &keys, args).await {
        Ok((slice, coordinator)) => run(args, slice, coordinator, &session, shutdown).await,
        Err(e) => Err(e),
    };
    // Flush and close; never hang on a router that is gone.
    let _ = tokio::time::timeout(Duration::from_millis(500), session.close()).await;
    result
}

/// The id is valid and the run id is a valid key chunk; returns the run's keys.
fn check_args(args: &AgentArgs) -> Result<RunKeys, AgentError> {
    if args.id == 0 {
        return Err(AgentError::BadId { id: args.id });
    }
    RunKeys::new(&args.run).map_err(AgentError::BadRun)
}

/// Asks the coordinator for this agent's slice of the scenario, retrying until
/// `connect_timeout_ms` (the coordinator answers once its queryable is declared).
/// The query names this session (source info): the coordinator binds the agent id to
/// it. Returns the slice and the session that answered, the coordinator's: control
/// messages are accepted only from it.
pub async fn fetch_slice(
    session: &zenoh::Session,
    keys: &RunKeys,
    args: &AgentArgs,
) -> Result<(AgentSlice, SourceId), AgentError> {
    let key = keys.slice(args.id);
    let deadline = tokio::time::Instant::now() + Duration::from_millis(args.connect_timeout_ms);
    let mut last = String::from("no reply");
    loop {
        // A query with no queryable yet ends at once with no reply; one the
        // coordinator is slow to answer (a thousand agents starting at once) may take
        // long: wait for it until the deadline.
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        let replies = session
            .get(key.clone())
            .source_info(net::session_source_info(session))
            .timeout(left.max(Duration::from_millis(500)))
            .await
            .map_err(|e| AgentError::zenoh(format!("querying {key}"), e))?;
        if let Ok(reply) = replies.recv_async().await {
            match reply.result() {
                Ok(sample) => {
                    let bytes = sample.payload().to_bytes();
                    let slice =
                        wire::decode_slice(&bytes).map_err(|source| AgentError::BadSlice {
                            id: args.id,
                            source,
                        })?;
                    if slice.id as usize != args.id {
                        return Err(AgentError::Slice {
                            id: args.id,
                            message: format!("the reply is agent {}'s", slice.id),
                        });
                    }
                    let Some(coordinator) = net::source_of(sample) else {
                        return Err(AgentError::Slice {
                            id: args.id,
                            message: "the reply names no session (source info)".into(),
                        });
                    };
                    return Ok((slice, coordinator));
                }
                Err(e) => {
                    let message = String::from_utf8_lossy(&e.payload().to_bytes()).into_owned();
                    // The coordinator's own refusal (no such agent) is final; anything
                    // else (a timeout) is tried again until the deadline.
                    if message.starts_with(wire::keys::SLICE_REFUSAL) {
                        return Err(AgentError::Slice {
                            id: args.id,
                            message,
                        });
                    }
                    last = message;
                }
            }
        }
        if tokio::time::Instant::now() >= deadline {
            return Err(AgentError::Slice {
                id: args.id,
                message: format!(
                    "{last} within {} ms (is the coordinator at {} running run {:?}?)",
                    args.connect_timeout_ms, args.connect, args.run
                ),
            });
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// One agent's run on an open `session`, until the run ends or `shutdown` resolves;
/// `coordinator` is the coordinator's session (see [`fetch_slice`]).
pub async fn run<S>(
    args: &AgentArgs,
    slice: AgentSlice,
    coordinator: SourceId,
    session: &zenoh::Session,
    shutdown: S,
) -> Result<Summary, AgentError>
where
    S: Future<Output = Shutdown> + Send + 'static,
{
    let keys = check_args(args)?;
    let (tx, rx) = mpsc::unbounded_channel();
    let hub = Arc::new(hub::Hub::new(tx));
    let stop_hub = Arc::clone(&hub);
    let watcher = tokio::spawn(async move {
        let s = shutdown.await;
        stop_hub.deliver(incoming::Incoming::Shutdown(s));
    });

    let (d, m) = (slice.dim(), slice.inputs());
    let mut core = compute::Core::new(&slice, args.out.as_deref(), args.trace_every)?;
    drop(slice);
    let ids = core.neighbour_ids();
    let external = core.measurement_len();
    let subs =
        subscriptions::subscribe(session, &keys, args.id, &ids, external.is_some(), &hub).await?;
    let out = outbox::Outbox::declare(session, &keys, args.id, external.is_some()).await?;
    let mut mb = mailbox::Mailbox::new(rx, ids, d, m, coordinator);
    if let Some(len) = external {
        // The vehicle's state at t = 0 is the plant's first measurement.
        mb.files.plant = Some(plant::PlantInbox::new(len));
        let wait = Duration::from_millis(args.plant_timeout_ms);
        let (k, values) = mb.first_measurement(wait, args.id).await?;
        core.measure(k, &values)?;
    }
    // Last: the coordinator starts the run once it has seen every token.
    let token = subscriptions::declare_ready(session, &keys, args.id).await?;

    let (result, out) = protocol::drive(core, out, &hub, &mut mb, args).await;
    if let (Err(e), Some(out)) = (&result, &out) {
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
