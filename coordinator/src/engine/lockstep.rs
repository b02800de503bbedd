//! Lockstep pacing: the coordinator collects `StepDone{k}` from every agent, then
//! broadcasts `Step{k, triggered ids, target_epoch}`. It never relays or computes
//! state: the samples travel agent to agent. An agent silent for the hang timeout is
//! reported as hung.

use anyhow::Result;
use tokio::time::Instant;
use wire::{Control, Mode, Status};

use super::failure::RunFailure;
use super::state::{Heard, PlanRun};

/// Runs every instant of the plan, then collects the final statuses.
pub async fn run(run: &mut PlanRun<'_>) -> Result<()> {
    let n = run.swarm.n;
    let steps = run.plan.steps as u64;
    let period_ns = ((run.swarm.dt * 1e9).round() as u64).max(1);
    run.control
        .broadcast(&Control::Start {
            mode: Mode::Lockstep,
            steps,
            start_unix_ns: net::unix_ns(),
            period_ns,
        })
        .await?;
    let hang = run.opts.hang;
    let mut done = vec![false; n];
    let mut triggered: Vec<u32> = Vec::new();
    let bar = crate::progress::bar(steps, &run.plan.name, run.opts.quiet);
    run.running = true;
    for k in 0..steps {
        if k % 16 == 0 {
            bar.set_position(k);
        }
        done.iter_mut().for_each(|d| *d = false);
        triggered.clear();
        let mut count = 0;
        let deadline = Instant::now() + hang;
        while count < n {
            match run.next(deadline).await? {
                Some(Heard::Status(
                    id,
                    Status::StepDone {
                        k: sk,
                        triggered: t,
                    },
                )) if sk == k => {
                    if !done[id - 1] {
                        done[id - 1] = true;
                        count += 1;
                        if t {
                            check_seen(run, id, k);
                            triggered.push(id as u32);
                        }
                    }
                }
                // A dead agent's replacement is resumed at k + 1: instant k goes
                // on without it (it did not trigger at k unless it said so).
                Some(Heard::Restarted(id)) => {
                    if !done[id - 1] {
                        done[id - 1] = true;
                        count += 1;
                    }
                }
                Some(Heard::Status(_, Status::TargetAck { .. })) => {}
                Some(Heard::Status(id, s)) => {
                    return Err(RunFailure::Protocol {
                        id,
                        pid: run.pid(id),
                        what: format!("sent {s:?} while instant {k} was being decided"),
                    }
                    .into())
                }
                Some(Heard::Ready) => {}
                None => {
                    let id = (1..=n).find(|&id| !done[id - 1]).unwrap_or(1);
                    return Err(RunFailure::Hung {
                        id,
                        pid: run.pid(id),
                        what: format!("no StepDone for instant {k} within {} ms", hang.as_millis()),
                    }
                    .into());
                }
            }
        }
        triggered.sort_unstable();
        if run.restarts.any_pending() {
            // Every other StepDone of k is in, so the samples of k are all seen.
            run.resume_pending_lockstep(k + 1, period_ns).await?;
        }
        let next = (k + 1) as usize;
        let target_epoch = run
            .plan
            .segments
            .iter()
            .rposition(|s| s.start_step <= next)
            .unwrap_or(0);
        run.control
            .broadcast(&Control::Step {
                k,
                triggered: triggered.clone(),
                target_epoch: u32::try_from(target_epoch)?,
            })
            .await?;
    }
    run.running = false;
    run.collect_finals(hang * 5).await?;
    Ok(())
}

/// The sample of instant k must have been seen before the agent's `StepDone{k}`
/// (same publisher session, same priority: FIFO on the link).
fn check_seen(run: &PlanRun<'_>, id: usize, k: u64) {
    if run.inbox.wire.events[id - 1].last() != Some(&k) {
        tracing::warn!(
            "agent {id} reported an event at instant {k} whose sample was not seen first"
        );
    }
}
