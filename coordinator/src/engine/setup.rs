//! The phases before the first instant: every liveliness token (the agents are
//! subscribed and ready), each leader's targets (one per segment of the plan, each
//! acknowledged), the members' sessions, `Init` (every agent has published its initial
//! sample and holds its neighbours').

use std::collections::BTreeSet;
use std::time::Duration;

use anyhow::Result;
use tokio::time::Instant;
use wire::{Control, Status};

use super::failure::{id_list, RunFailure};
use super::state::{Heard, PlanRun};

/// Waits for every agent's liveliness token.
pub async fn wait_ready(run: &mut PlanRun<'_>) -> Result<(), RunFailure> {
    let wait = run.opts.ready_timeout;
    let deadline = Instant::now() + wait;
    while run.ready.iter().any(|r| !r) {
        match run.next(deadline).await? {
            Some(Heard::Ready | Heard::Restarted(_)) => {}
            Some(Heard::Status(id, s)) => tracing::warn!("agent {id} sent {s:?} before the run"),
            None => {
                let missing: Vec<usize> =
                    (1..=run.swarm.n).filter(|&id| !run.ready[id - 1]).collect();
                return Err(RunFailure::Deadline {
                    what: format!("liveliness tokens of agents {}", id_list(&missing, 10)),
                    ms: wait.as_millis() as u64,
                });
            }
        }
    }
    Ok(())
}

/// How long a set-up phase may take: generous, it involves every agent.
fn setup_wait(run: &PlanRun<'_>) -> Duration {
    Duration::from_secs(10).max(run.opts.hang) + Duration::from_millis(20 * run.swarm.n as u64)
}

/// Leader `i`'s (0-based) targets, one per segment (epoch) of the plan.
pub fn target_messages(run: &PlanRun<'_>, i: usize) -> Result<Vec<Control>> {
    let mut msgs = Vec::with_capacity(run.plan.segments.len());
    for (epoch, seg) in run.plan.segments.iter().enumerate() {
        let epoch = u32::try_from(epoch)?;
        let target = run.swarm.scenarios[seg.scenario].targets[i]
            .iter()
            .copied()
            .collect();
        let v = design::slices::leader_compensation(run.swarm, seg.scenario, i)?
            .iter()
            .copied()
            .collect();
        msgs.push(Control::Target {
            epoch,
            from_instant: seg.start_step as u64,
            target,
            v,
        });
    }
    Ok(msgs)
}

/// Sends every leader its targets, one per segment (epoch), and waits for each ack.
pub async fn send_targets(run: &mut PlanRun<'_>) -> Result<()> {
    let mut pending = BTreeSet::new();
    let leaders: Vec<usize> = run.swarm.leaders().collect();
    for &i in &leaders {
        for (epoch, msg) in target_messages(run, i)?.into_iter().enumerate() {
            run.control.send_to(i + 1, &msg).await?;
            pending.insert((i + 1, epoch as u32));
        }
    }
    let wait = setup_wait(run);
    let deadline = Instant::now() + wait;
    while !pending.is_empty() {
        match run.next(deadline).await? {
            Some(Heard::Status(id, Status::TargetAck { epoch })) => {
                pending.remove(&(id, epoch));
            }
            Some(Heard::Status(id, s)) => {
                tracing::warn!("agent {id} sent {s:?} while taking targets")
            }
            Some(Heard::Ready | Heard::Restarted(_)) => {}
            None => {
                let missing: Vec<usize> = pending.iter().map(|&(id, _)| id).collect();
                return Err(RunFailure::Deadline {
                    what: format!(
                        "target acknowledgements of leaders {}",
                        id_list(&missing, 10)
                    ),
                    ms: wait.as_millis() as u64,
                }
                .into());
            }
        }
    }
    Ok(())
}

/// Broadcasts the members' sessions, then `Init` (on the same key, so every agent has
/// the table before any neighbour's initial sample), and waits until every agent is
/// `Initialized`.
pub async fn initialize(run: &mut PlanRun<'_>) -> Result<()> {
    let sources = run.bindings.all().map_err(|id| {
        anyhow::anyhow!("agent {id} is ready but its session never asked for its slice")
    })?;
    run.control.broadcast(&Control::Members { sources }).await?;
    run.control.broadcast(&Control::Init).await?;
    let n = run.swarm.n;
    let mut done = vec![false; n];
    let wait = setup_wait(run);
    let deadline = Instant::now() + wait;
    while done.iter().any(|d| !d) {
        match run.next(deadline).await? {
            Some(Heard::Status(id, Status::Initialized)) => done[id - 1] = true,
            Some(Heard::Status(id, s)) => {
                tracing::warn!("agent {id} sent {s:?} while initializing")
            }
            Some(Heard::Ready | Heard::Restarted(_)) => {}
            None => {
                let missing: Vec<usize> = (1..=n).filter(|&id| !done[id - 1]).collect();
                return Err(RunFailure::Deadline {
                    what: format!("initialization of agents {}", id_list(&missing, 10)),
                    ms: wait.as_millis() as u64,
                }
                .into());
            }
        }
    }
    Ok(())
}
