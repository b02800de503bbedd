//! Real-time mode: the agent runs on its own clock, one tick per period of wall time
//! from the common start instant, and uses the newest samples it has received (zero-
//! order hold), carrying on through message delays. Targets switch at the instant
//! their epoch starts. A heartbeat goes out every ~100 ms.

use std::time::Duration;

use common::wire::{Control, Status};
use tokio::time::Instant;

use crate::core::Core;
use crate::links::Outbox;
use crate::mailbox::Mailbox;
use crate::protocol::Ended;
use crate::setup::{take_target, Start};
use crate::AgentError;

const HEARTBEAT: Duration = Duration::from_millis(100);

/// The monotonic instant of a Unix-epoch time in ns.
fn instant_of(unix_ns: u64) -> Instant {
    let (now, now_ns) = (Instant::now(), net::unix_ns());
    if unix_ns >= now_ns {
        now + Duration::from_nanos(unix_ns - now_ns)
    } else {
        now.checked_sub(Duration::from_nanos(now_ns - unix_ns))
            .unwrap_or(now)
    }
}

/// Sleeps until `due` with sub-millisecond precision (the tokio timer has 1 ms
/// granularity; the last millisecond is slept by the thread).
async fn sleep_until(due: Instant) {
    let now = Instant::now();
    if due <= now {
        return;
    }
    if due - now > Duration::from_millis(2) {
        tokio::time::sleep_until(due - Duration::from_millis(1)).await;
    }
    let rest = due.saturating_duration_since(Instant::now());
    if !rest.is_zero() {
        std::thread::sleep(rest);
    }
}

/// Runs `start.steps` ticks. Returns how the run ended and the tick overruns.
pub(crate) async fn run(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &mut Outbox,
    start: Start,
) -> Result<(Ended, u64), AgentError> {
    mb.phase = "real-time run";
    let t0 = instant_of(start.start_unix_ns);
    let period = Duration::from_nanos(start.period_ns);
    let k_nbrs = core.neighbour_ids().len();
    let mut overruns = 0u64;
    let mut last_heartbeat: Option<Instant> = None;
    for k in 0..start.steps {
        let due = t0 + Duration::from_nanos(start.period_ns.saturating_mul(k));
        sleep_until(due).await;
        if Instant::now().saturating_duration_since(due) > period {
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
                } => take_target(core, out, epoch, from_instant, &target).await?,
                Control::Stop => return Ok((Ended::Stopped, overruns)),
                other => tracing::warn!("ignored {other:?} during the real-time run"),
            }
        }
        for pos in 0..k_nbrs {
            if let Some(s) = mb.take_latest(pos) {
                core.hold(pos, s);
            }
        }
        let forced = match core.epoch_at(k) {
            Some(e) if Some(e) != core.current_epoch() => core.use_epoch(e)?,
            _ => false,
        };
        if let Some(s) = core.decide(k, forced) {
            out.sample(k, false, &s).await?;
        }
        core.advance();
        if last_heartbeat.is_none_or(|t| t.elapsed() >= HEARTBEAT) {
            out.status(&Status::Heartbeat { k }).await?;
            last_heartbeat = Some(Instant::now());
        }
    }
    Ok((Ended::Completed, overruns))
}
