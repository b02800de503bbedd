//! Real-time mode: the agent runs on its own clock, one tick per period of wall time
//! from the common start instant plus its own phase (agents spread evenly over the
//! period, `Core::phase_ns`), and uses the newest samples it has received (zero-
//! order hold), carrying on through message delays. The channel model's delays are
//! in ms here: a sample is held from its arrival plus its delay on. Targets switch at the instant
//! their epoch starts. A heartbeat goes out only when the agent has published nothing
//! for a third of the coordinator's hang timeout (a sample proves it alive too), so
//! a quiet swarm costs the router a few messages per agent per second, not ten.
//!
//! A `Stop` mid-run (the coordinator's overload watch stopping a swarm that cannot
//! keep the rate) ends the ticks at once; the agent then reports the instants it ran
//! in its final status, as at the end (`protocol.rs`).
//!
//! With an external plant (`docs/plant.md`), each tick applies the newest measurement
//! received (zero-order hold: a tick that finds none newer keeps the last, counted as
//! stale) and sends the tick's input after the step; a plant silent for longer than
//! the plant timeout ends the run with an error naming the agent.

use std::time::{Duration, Instant};

use wire::{Control, Status};

use crate::compute::Core;
use crate::mailbox::Mailbox;
use crate::outbox::Outbox;
use crate::outcome::Ended;
use crate::setup::{take_target, Start};
use crate::ticks;
use crate::AgentError;

/// Runs `start.steps` ticks. Returns how the run ended and the tick overruns.
///
/// The ticks run on this thread, taken out of the runtime (`block_in_place`), each
/// a blocking sleep to its absolute deadline (`ticks.rs`): one wake-up of one thread
/// per tick, as a bare sleeper's. Every put of the loop is synchronous, and the
/// Zenoh callbacks (on zenoh's own thread) only queue into the mailbox, which each
/// tick drains.
pub(crate) async fn run(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &mut Outbox,
    start: Start,
    heartbeat: Duration,
    plant_wait: Duration,
) -> Result<(Ended, u64), AgentError> {
    tokio::task::block_in_place(|| ticks_loop(core, mb, out, start, heartbeat, plant_wait))
}

fn ticks_loop(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &mut Outbox,
    start: Start,
    heartbeat: Duration,
    plant_wait: Duration,
) -> Result<(Ended, u64), AgentError> {
    mb.phase = "real-time run";
    let t0 = ticks::mono_of_unix(start.start_unix_ns) + core.phase_ns(start.period_ns);
    let k_nbrs = core.neighbour_ids().len();
    let mut overruns = 0u64;
    let mut last_sent: Option<Instant> = None;
    for k in start.first..start.steps {
        let due = t0.saturating_add(start.period_ns.saturating_mul(k));
        ticks::sleep_until(due);
        if ticks::mono_ns().saturating_sub(due) > start.period_ns {
            overruns += 1;
        }
        if mb.drain()? {
            return Ok((Ended::Stopped, overruns));
        }
        while let Some(c) = mb.take_deferred() {
            match c {
                Control::Target {
                    epoch,
                    from_instant,
                    target,
                    v,
                } => take_target(core, out, epoch, from_instant, &target, &v)?,
                Control::Stop => return Ok((Ended::Stopped, overruns)),
                other => tracing::warn!("ignored {other:?} during the real-time run"),
            }
        }
        // Everything that arrived, through the channel model (a delayed sample is
        // held from its arrival plus its delay on), then the zero-order hold.
        let now_ns = net::unix_ns();
        for pos in 0..k_nbrs {
            for ((sent_k, event), recv_ns, s) in mb.take_all(pos) {
                if event {
                    core.receive_at(pos, sent_k, s, recv_ns);
                }
            }
        }
        core.release_due(now_ns);
        if core.measurement_len().is_some() {
            take_measurement(core, mb, k, k == start.first, plant_wait)?;
        }
        let forced = match core.epoch_at(k) {
            Some(e) if Some(e) != core.current_epoch() => core.use_epoch(e)?,
            _ => false,
        } || (start.resumed && k == start.first);
        if let Some(s) = core.decide(k, forced) {
            // Not express: a busy link batches it (see `Outbox::sample_batched`).
            out.sample_now(k, false, &s, true)?;
            last_sent = Some(Instant::now());
        }
        core.advance()?;
        if let Some(u) = core.plant_input() {
            out.plant_input_now(k, &u)?;
        }
        if last_sent.is_none_or(|t| t.elapsed() >= heartbeat) {
            out.status_now(&Status::Heartbeat { k })?;
            last_sent = Some(Instant::now());
        }
    }
    Ok((Ended::Completed, overruns))
}

/// Tick `k` of a run on an external plant: the newest measurement, if one came since
/// the last tick (else the last one holds on, counted as stale unless this is the
/// first tick); `Err` once the plant has been silent for `plant_wait`.
fn take_measurement(
    core: &mut Core,
    mb: &mut Mailbox,
    k: u64,
    first: bool,
    plant_wait: Duration,
) -> Result<(), AgentError> {
    let Some(plant) = mb.files.plant.as_mut() else {
        return Ok(());
    };
    match plant.take() {
        Some((at, values)) => core.measure(at, &values),
        None => {
            if !first {
                plant.stale_ticks += 1;
            }
            let silent = plant.heard.is_none_or(|t| t.elapsed() > plant_wait);
            if silent {
                return Err(AgentError::PlantSilent {
                    id: core.id(),
                    what: format!(
                        "no measurement since that of instant {:?} (tick {k})",
                        plant.last_instant()
                    ),
                    ms: plant_wait.as_millis() as u64,
                });
            }
            Ok(())
        }
    }
}
