//! Real-time run: every agent on its own clock from one common start instant, one
//! tick per `dt / speedup` of wall time, zero-order hold on the samples it received.
//! The coordinator only watches: samples and heartbeats (an agent silent for the hang
//! timeout is hung; it sends a heartbeat only when it has published nothing for a
//! third of it), exits, and the final statuses once the duration is over.

use std::time::Duration;

use anyhow::Result;
use tokio::time::Instant;
use wire::{Control, Mode, Status};

use super::failure::RunFailure;
use super::state::{Heard, PlanRun};

/// Lead time between `Start` and the first tick, so every agent has it in time.
fn lead(n: usize) -> Duration {
    Duration::from_millis(200 + 2 * n as u64)
}

pub async fn run(run: &mut PlanRun<'_>) -> Result<()> {
    let n = run.swarm.n;
    let steps = run.plan.steps as u64;
    let period_ns = ((run.swarm.dt * 1e9 / run.opts.speedup).round() as u64).max(1);
    let lead = lead(n);
    let start_unix_ns = net::unix_ns() + lead.as_nanos() as u64;
    let start = Instant::now() + lead;
    run.control
        .broadcast(&Control::Start {
            mode: Mode::Realtime,
            steps,
            start_unix_ns,
            period_ns,
        })
        .await?;
    let duration = Duration::from_nanos(period_ns.saturating_mul(steps));
    // Past this the run is late as a whole.
    let end = start + duration + Duration::from_secs(5) + duration / 4;
    let hang = run.opts.hang;
    // Nobody is late before the first tick.
    run.inbox.heard.reset(start);
    let tick = Duration::from_millis(50);
    let bar = crate::progress::bar(steps, &run.plan.name, run.opts.quiet);
    run.running = true;
    while run.finished.iter().any(|f| !f) {
        let now = Instant::now();
        let due = now.saturating_duration_since(start).as_nanos() / u128::from(period_ns);
        bar.set_position((due as u64).min(steps));
        if now > end {
            let id = (1..=n).find(|&id| !run.finished[id - 1]).unwrap_or(1);
            return Err(RunFailure::Hung {
                id,
                pid: run.pid(id),
                what: format!(
                    "no final status {} ms after the end of the run",
                    (now - start).saturating_sub(duration).as_millis()
                ),
            }
            .into());
        }
        match run.next((now + tick).min(end)).await? {
            Some(Heard::Status(id, Status::Final(f))) => run.take_final(id, *f),
            Some(Heard::Status(_, Status::Heartbeat { .. } | Status::TargetAck { .. })) => {}
            Some(Heard::Status(id, s)) => tracing::warn!("agent {id} sent {s:?} during the run"),
            Some(Heard::Ready) => {
                // A replacement is up: it joins two ticks from now, the others
                // having carried on meanwhile with the samples they hold.
                let mut up: Vec<usize> = (1..=n)
                    .filter(|&id| run.restarts.is_pending(id) && run.ready[id - 1])
                    .collect();
                // Resuming sends every agent's session (`Members`): with another
                // replacement not up yet (so not bound), wait for it too.
                if (1..=n).any(|id| run.restarts.is_pending(id) && !run.ready[id - 1]) {
                    up.clear();
                }
                for id in up {
                    let elapsed = net::unix_ns().saturating_sub(start_unix_ns) / period_ns;
                    let from = (elapsed + 2).min(steps);
                    run.resume(id, Mode::Realtime, start_unix_ns, period_ns, from)
                        .await?;
                    let pid = run.pid(id);
                    super::observe::emit(&run.opts.observer, || super::RunEvent::Resumed {
                        id,
                        pid,
                        from_instant: from,
                    });
                }
            }
            Some(Heard::Restarted(_)) | None => {}
        }
        let now = Instant::now();
        if let Some(id) = (1..=n).find(|&id| {
            !run.finished[id - 1]
                && !run.restarts.is_pending(id)
                && run.inbox.heard.silence(id, now) > hang
        }) {
            // Killed for a restart (`hang.rs`), or the run's failure.
            run.on_silent(id, run.inbox.heard.silence(id, now))?;
        }
    }
    Ok(())
}
