//! The start of a run, before the first instant: the leader receives its targets (one
//! per epoch, i.e. per segment of the plan) and acknowledges each; on `Init` every
//! agent publishes its initial sample and reports `Initialized` once it holds every
//! neighbour's; then it waits for `Start`.

use std::time::Duration;

use common::config::Role;
use common::wire::{Control, Mode, Status};

use crate::core::Core;
use crate::links::Outbox;
use crate::mailbox::Mailbox;
use crate::AgentError;

/// How the run goes once started.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start {
    pub mode: Mode,
    pub steps: u64,
    pub start_unix_ns: u64,
    pub period_ns: u64,
}

/// Holds a target and acknowledges it.
pub(crate) async fn take_target(
    core: &mut Core,
    out: &Outbox,
    epoch: u32,
    from_instant: u64,
    target: &[f64],
    v: &[f64],
) -> Result<(), AgentError> {
    core.hold_target(epoch, from_instant, target, v)?;
    out.status(&Status::TargetAck { epoch }).await
}

/// Runs the set-up phases. `Ok(None)`: the coordinator sent `Stop` first.
pub(crate) async fn prepare(
    core: &mut Core,
    mb: &mut Mailbox,
    out: &mut Outbox,
    idle: Duration,
    sample_wait: Duration,
) -> Result<Option<Start>, AgentError> {
    mb.phase = "waiting for targets and Init";
    loop {
        match mb.next_control(idle, "the coordinator's Init").await? {
            Control::Target {
                epoch,
                from_instant,
                target,
                v,
            } => take_target(core, out, epoch, from_instant, &target, &v).await?,
            Control::Init => break,
            Control::Stop => return Ok(None),
            other => {
                return Err(AgentError::Protocol(format!(
                    "unexpected {other:?} before Init"
                )))
            }
        }
    }
    if core.role() == Role::Leader {
        let epoch = core.epoch_at(0).ok_or_else(|| {
            AgentError::Target("Init arrived before a target for instant 0".into())
        })?;
        core.use_epoch(epoch)?;
    }
    let initial = core.initial_sample();
    out.sample(0, true, &initial).await?;

    mb.phase = "waiting for the neighbours' initial samples";
    let need: Vec<_> = (0..core.neighbour_ids().len())
        .map(|pos| (pos, (0, false)))
        .collect();
    if !mb.wait_samples(&need, sample_wait).await? {
        return Ok(None);
    }
    for &(pos, slot) in &need {
        if let Some(s) = mb.take(pos, slot) {
            core.hold_initial(pos, s);
        }
    }
    if !core.holds_all() {
        return Err(AgentError::Protocol(
            "an initial sample went missing".into(),
        ));
    }
    out.status(&Status::Initialized).await?;

    mb.phase = "waiting for Start";
    loop {
        match mb.next_control(idle, "the coordinator's Start").await? {
            Control::Start {
                mode,
                steps,
                start_unix_ns,
                period_ns,
            } => {
                return Ok(Some(Start {
                    mode,
                    steps,
                    start_unix_ns,
                    period_ns,
                }))
            }
            Control::Target {
                epoch,
                from_instant,
                target,
                v,
            } => take_target(core, out, epoch, from_instant, &target, &v).await?,
            Control::Stop => return Ok(None),
            other => {
                return Err(AgentError::Protocol(format!(
                    "unexpected {other:?} before Start"
                )))
            }
        }
    }
}
