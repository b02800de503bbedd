//! Real-time run: every agent on its own clock from one common start instant, one
//! tick per `dt / speedup` of wall time, zero-order hold on the samples it received.
//! The coordinator only watches: samples and heartbeats (an agent silent for the hang
//! timeout is hung; it sends a heartbeat only when it has published nothing for a
//! third of it), exits, and the final statuses once the duration is over.
//!
//! The overload watch (`pace.rs`) judges what it hears: when the swarm cannot keep
//! the rate, the run is stopped (`Stop` to every agent, their final statuses
//! collected, so the counts stay exact) and fails naming the rate reached, unless
//! `--allow-overload` lets it carry on. While messages arrive late, an agent counts
//! as silent only past the hang timeout plus that lag (a backlog or a burst at the
//! start delays everyone's word alike); silent past it while the swarm is behind,
//! it is said as the overload it is, else as hung. A run too short to be stopped is judged
//! as it ends: overloaded over its last two windows, it fails all the same (every
//! instant run, the results written).

use std::time::Duration;

use anyhow::Result;
use tokio::time::Instant;
use wire::{Control, Mode, Status};

use super::failure::RunFailure;
use super::pace::{Overload, PaceWatch};
use super::state::{Heard, PlanRun};

/// With `--allow-overload`, while the swarm is behind, an agent is hung only after
/// this long a silence, or the hang timeout plus the swarm's recent lag if longer
/// (its messages arrive that late anyway).
pub const OVERLOAD_HANG: Duration = Duration::from_secs(10);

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
    // Past this the run is late as a whole (with --allow-overload, stretched by the
    // slowest rate the watch has seen and by the messages' recent lag).
    let end_at = |fraction: f64| {
        start
            + duration.mul_f64(1.0 / fraction.clamp(0.02, 1.0))
            + Duration::from_secs(5)
            + duration / 4
    };
    let mut end = end_at(1.0);
    let hang = run.opts.hang;
    let allowed = run.opts.allow_overload;
    let mut warned = false;
    // Nobody is late before the first tick.
    run.inbox.heard.reset(start);
    run.inbox.pace = Some(PaceWatch::new(n, start_unix_ns, period_ns, steps));
    let tick = Duration::from_millis(50);
    let bar = crate::progress::bar(steps, &run.plan.name, run.opts.quiet);
    run.running = true;
    while run.finished.iter().any(|f| !f) {
        let now = Instant::now();
        let due = now.saturating_duration_since(start).as_nanos() / u128::from(period_ns);
        bar.set_position((due as u64).min(steps));
        if now > end {
            if let Some((host, down)) = run.hosts_down.iter().next() {
                return Err(RunFailure::HostNotRecovered {
                    host: host.clone(),
                    ids: down.ids.clone(),
                    why: "the run's end came before it was back".to_owned(),
                }
                .into());
            }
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
                // replacement not up yet (so not bound), wait for it too — unless its
                // host is down, which may last (it is named by its old session).
                if (1..=n).any(|id| {
                    run.restarts.is_pending(id) && !run.ready[id - 1] && !run.on_down_host(id)
                }) {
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
        let now_ns = net::unix_ns();
        let Some(pace) = run.inbox.pace.as_mut() else {
            continue;
        };
        pace.tick(now_ns);
        if let Some(o) = pace.overload().cloned() {
            if !allowed {
                return stop_overloaded(run, &o).await;
            }
            if !warned {
                warned = true;
                eprintln!("coordinator: warning: {}", o.message(true));
            }
        }
        if allowed {
            // A backlog at full rate delays the end by its lag, not by a rate.
            end = end_at(pace.slowest_fraction()) + pace.recent_lag();
        }
        let now = Instant::now();
        let lagging = || run.inbox.pace.as_ref().and_then(|p| p.lagging(now_ns));
        let silent = |limit: Duration| {
            (1..=n).find(|&id| {
                !run.finished[id - 1]
                    && !run.restarts.is_pending(id)
                    && run.inbox.heard.silence(id, now) > limit
            })
        };
        if silent(hang).is_some() {
            // Messages reaching the coordinator late now (a backlog building up, or
            // a burst at the start) delay every agent's word alike: an agent counts
            // as silent only past the hang timeout plus that lag. On time, the lag
            // is milliseconds.
            let lag = run
                .inbox
                .pace
                .as_ref()
                .map_or(Duration::ZERO, |p| p.recent_lag());
            // Silence while the swarm is behind is the overload, not a hung agent;
            // within the lag it is neither, and the windows judge the pace.
            if let Some(o) = lagging() {
                let limit = if allowed {
                    OVERLOAD_HANG.max(hang + lag)
                } else {
                    hang + lag
                };
                match silent(limit) {
                    Some(_) if !allowed => return stop_overloaded(run, &o).await,
                    Some(id) => run.on_silent(id, run.inbox.heard.silence(id, now))?,
                    None => continue,
                }
            } else if run.inbox.pace.as_ref().is_some_and(|p| p.undecided(now_ns)) {
                // Half a window at most: then the watch says overload or not.
                continue;
            } else if let Some(id) = silent(hang + lag) {
                // Killed for a restart (`hang.rs`), or the run's failure.
                run.on_silent(id, run.inbox.heard.silence(id, now))?;
            }
        }
    }
    // Every final status is in: the window being filled is judged now. Overloaded
    // with the one before it, the run was overloaded to its end, too late to stop
    // (then it fails once its results are written, `plan.rs`, or with
    // --allow-overload is said here).
    if let Some(o) = run.inbox.pace.as_mut().and_then(|p| p.end(net::unix_ns())) {
        if allowed {
            eprintln!("coordinator: warning: {}", o.message(true));
        }
    }
    Ok(())
}

/// Stops the swarm for the overload `o`: `Stop` to every agent, then their final
/// statuses (each one's count of the instants it ran, so that the counts stay
/// exact); the run's failure follows once the results are written (`plan.rs`).
async fn stop_overloaded(run: &mut PlanRun<'_>, o: &Overload) -> Result<()> {
    let message = o.message(false);
    if let Some(pace) = run.inbox.pace.as_mut() {
        pace.declare(o);
    }
    eprintln!("coordinator: {message}; stopping every agent");
    run.stopping = true;
    run.stopped_for = Some(message.clone());
    run.control.broadcast(&Control::Stop).await?;
    let wait = Duration::from_secs(15) + run.opts.hang;
    // A failure meanwhile (an agent dead before its final status) is said after the
    // overload that stopped the run.
    run.collect_finals(wait).await.map_err(|e| {
        anyhow::anyhow!("{message}; then, while collecting the final statuses: {e}")
    })?;
    Ok(())
}
