//! Lockstep mode: virtual time paced by the coordinator, deterministic.
//!
//! Instant k: decide (trigger, publish on an event), report `StepDone{k}`; on the
//! coordinator's `Step{k, triggered, target_epoch}`, wait for the instant-k samples of
//! the neighbours listed as triggered, take the Euler step, switch to the targets of
//! `target_epoch` (a leader whose target changes broadcasts at k+1, forced) and decide
//! k+1. The result is bit-for-bit that of `common::sim::Reference`.

use std::time::Duration;

use common::wire::{Control, Status};

use crate::core::Core;
use crate::links::Outbox;
use crate::mailbox::Mailbox;
use crate::protocol::Ended;
use crate::AgentError;

pub(crate) async fn run(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &mut Outbox,
    steps: u64,
    idle: Duration,
    sample_wait: Duration,
) -> Result<Ended, AgentError> {
    mb.phase = "lockstep run";
    let ids = core.neighbour_ids();
    let mut forced = false;
    let mut k = 0u64;
    while k < steps {
        let published = core.decide(k, forced);
        if let Some(s) = &published {
            out.sample(k, false, s).await?;
        }
        out.status(&Status::StepDone {
            k,
            triggered: published.is_some(),
        })
        .await?;

        let (triggered, target_epoch) =
            match mb.next_control(idle, "the coordinator's Step").await? {
                Control::Step {
                    k: sk,
                    triggered,
                    target_epoch,
                } if sk == k => (triggered, target_epoch),
                Control::Stop => return Ok(Ended::Stopped),
                other => {
                    return Err(AgentError::Protocol(format!(
                        "expected Step {k}, got {other:?}"
                    )))
                }
            };
        let need: Vec<_> = ids
            .iter()
            .enumerate()
            .filter(|(_, id)| triggered.iter().any(|&t| t as usize == **id))
            .map(|(pos, _)| (pos, (k, true)))
            .collect();
        if !mb.wait_samples(&need, sample_wait).await? {
            return Ok(Ended::Stopped);
        }
        for &(pos, slot) in &need {
            if let Some(s) = mb.take(pos, slot) {
                core.hold(pos, s);
            }
        }
        core.advance();
        k += 1;
        if k < steps {
            forced = core.use_epoch(target_epoch)?;
        }
    }
    Ok(Ended::Completed)
}
