//! One run of one agent from its first message to its last: set-up, the lockstep or
//! real-time instants, then the trace file, the `Final` status and the wait for the
//! coordinator's `Stop`.

use std::time::Duration;

use wire::{Control, Mode, Status};

use crate::compute::{Core, WireFigures};
use crate::hub::Hub;
use crate::mailbox::Mailbox;
use crate::outbox::Outbox;
use crate::outcome::Ended;
use crate::{lockstep, realtime, setup, AgentArgs, AgentError};

/// What an agent did, returned by [`crate::run`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Summary {
    pub events: usize,
    pub steps_done: u64,
    /// Whether the run was stopped by the coordinator before its end.
    pub stopped: bool,
}

/// The whole protocol. Returns the outbox with the result (to report a failure),
/// unless it was lost with the lockstep state machine.
pub(crate) async fn drive(
    mut core: Core,
    mut out: Outbox,
    hub: &Hub,
    mb: &mut Mailbox,
    args: &AgentArgs,
) -> (Result<Summary, AgentError>, Option<Outbox>) {
    let idle = Duration::from_millis(args.idle_timeout_ms);
    let sample_wait = Duration::from_millis(args.sample_timeout_ms);
    let start = match setup::prepare(&mut core, mb, &mut out, idle, sample_wait).await {
        Ok(start) => start,
        Err(e) => return (Err(e), Some(out)),
    };
    let (ended, overruns) = match start {
        None => (Ended::Stopped, None),
        Some(s) if s.mode == Mode::Lockstep => {
            let settings = crate::instants::Settings {
                steps: s.steps,
                first: s.first,
                resumed: s.resumed,
                idle,
                sample_wait,
                plant_wait: Duration::from_millis(args.plant_timeout_ms),
            };
            let back = match lockstep::run(hub, mb, core, out, settings).await {
                Ok(back) => back,
                Err(e) => return (Err(e), None),
            };
            (core, out) = (back.core, back.out);
            match back.result {
                Ok(ended) => (ended, None),
                Err(e) => return (Err(e), Some(out)),
            }
        }
        Some(s) => {
            let heartbeat = Duration::from_millis((args.hang_timeout_ms / 3).max(1));
            let plant_wait = Duration::from_millis(args.plant_timeout_ms);
            match realtime::run(&mut core, mb, &mut out, s, heartbeat, plant_wait).await {
                Ok((ended, overruns)) => (ended, Some(overruns)),
                Err(e) => return (Err(e), Some(out)),
            }
        }
    };
    let result = finish(&mut core, mb, &out, ended, overruns, idle).await;
    (result, Some(out))
}

/// The trace file, the `Final` status and the wait for `Stop`.
async fn finish(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &Outbox,
    ended: Ended,
    overruns: Option<u64>,
    idle: Duration,
) -> Result<Summary, AgentError> {
    core.finish_trace()?;
    let realtime = overruns.is_some();
    let (p50, p99, latency_from) = if realtime {
        let (p50, p99) = mb
            .files
            .latencies
            .p50_p99_us()
            .map_or((None, None), |(a, b)| (Some(a), Some(b)));
        (p50, p99, mb.files.latency_from())
    } else {
        (None, None, Vec::new())
    };
    let status = core.final_status(WireFigures {
        bytes_sent: out.bytes_sent,
        dropped_samples: mb.files.dropped,
        foreign_samples: mb.files.members.rejected().foreign,
        stale_samples: mb.files.members.rejected().stale,
        foreign_controls: mb.files.members.foreign_controls(),
        tick_overruns: overruns,
        latency_p50_us: p50,
        latency_p99_us: p99,
        latency_from,
        plant_link: mb
            .files
            .plant
            .as_ref()
            .map(crate::plant::PlantInbox::extras)
            .unwrap_or_default(),
    });
    out.status(&Status::Final(Box::new(status))).await?;
    match ended {
        Ended::Completed => wait_for_stop(mb, idle).await?,
        // Stopped mid-run in real time (an overload): the coordinator sends `Stop`
        // again once it has every final status. Waiting for it keeps this one from
        // being lost with a process that exits at once.
        Ended::Stopped if realtime => match wait_for_stop(mb, idle).await {
            Err(AgentError::Deadline { .. }) => {
                tracing::warn!("no second Stop after a real-time run stopped mid-run")
            }
            r => r?,
        },
        Ended::Stopped => {}
    }
    Ok(Summary {
        events: core.events().len(),
        steps_done: core.steps_done(),
        stopped: ended == Ended::Stopped,
    })
}

/// After `Final`: the coordinator sends `Stop` (or goes away) once it has every
/// agent's final status.
async fn wait_for_stop(mb: &mut Mailbox, idle: Duration) -> Result<(), AgentError> {
    mb.phase = "finished";
    loop {
        match mb.next_control(idle, "the coordinator's Stop").await {
            Ok(Control::Stop) | Err(AgentError::CoordinatorGone { .. }) => return Ok(()),
            Ok(other) => tracing::debug!("ignored {other:?} after the run"),
            Err(e) => return Err(e),
        }
    }
}
