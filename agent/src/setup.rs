//! The start of a run, before the first instant: the leader receives its targets (one
//! per epoch, i.e. per segment of the plan) and acknowledges each; on `Init` every
//! agent publishes its initial sample and reports `Initialized` once it holds every
//! neighbour's; then it waits for `Start`.

use std::time::Duration;

use wire::Role;
use wire::{Control, Mode, Status};

use crate::compute::Core;
use crate::mailbox::Mailbox;
use crate::outbox::Outbox;
use crate::AgentError;

/// How the run goes once started.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Start {
    pub mode: Mode,
    pub steps: u64,
    pub start_unix_ns: u64,
    pub period_ns: u64,
    /// The first instant this process runs (0, or later for a restarted agent).
    pub first: u64,
    /// Restarted: the first instant's broadcast is forced.
    pub resumed: bool,
}

/// Holds a target and acknowledges it.
pub(crate) fn take_target(
    core: &mut Core,
    out: &Outbox,
    epoch: u32,
    from_instant: u64,
    target: &[f64],
    v: &[f64],
) -> Result<(), AgentError> {
    core.hold_target(epoch, from_instant, target, v)?;
    out.status_now(&Status::TargetAck { epoch })
}

/// A restarted agent takes over from its predecessor (see `Control::Resume`).
fn resume(
    core: &mut Core,
    out: &mut Outbox,
    from_instant: u64,
    own: Option<wire::SampleMsg>,
    neighbours: Vec<wire::SampleMsg>,
    events: Vec<u64>,
) -> Result<(), AgentError> {
    let (d, m) = (core.dims().0, core.dims().1);
    let ok = |s: &wire::SampleMsg| s.state.len() == d && s.comp.len() == m;
    if !own.iter().chain(&neighbours).all(ok) {
        return Err(AgentError::Protocol(
            "a resumed sample has the wrong dimensions".into(),
        ));
    }
    let ids = core.neighbour_ids();
    let mut held = Vec::with_capacity(neighbours.len());
    for s in &neighbours {
        let pos = ids
            .iter()
            .position(|&id| id == s.agent as usize)
            .ok_or_else(|| {
                AgentError::Protocol(format!(
                    "resumed with a sample of non-neighbour {}",
                    s.agent
                ))
            })?;
        held.push((pos, (s.instant, !s.initial), control::slice::sample(s)));
    }
    if core.role() == Role::Leader {
        let epoch = core.epoch_at(from_instant).ok_or_else(|| {
            AgentError::Target(format!("resumed at {from_instant} without a target"))
        })?;
        core.use_epoch(epoch)?;
    }
    out.resume_events(events.len() as u64);
    core.resume(
        from_instant,
        own.as_ref().map(control::slice::sample),
        held,
        events,
    );
    if !core.holds_all() {
        return Err(AgentError::Protocol(
            "resumed without every neighbour's sample".into(),
        ));
    }
    Ok(())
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
            } => take_target(core, out, epoch, from_instant, &target, &v)?,
            Control::Init => break,
            Control::Stop => return Ok(None),
            Control::Resume {
                mode,
                steps,
                start_unix_ns,
                period_ns,
                from_instant,
                own,
                neighbours,
                events,
            } => {
                resume(core, out, from_instant, own, neighbours, events)?;
                return Ok(Some(Start {
                    mode,
                    steps,
                    start_unix_ns,
                    period_ns,
                    first: from_instant,
                    resumed: true,
                }));
            }
            // A restarted agent may see the end of a lockstep instant it is not in.
            Control::Step { k, .. } => tracing::debug!("ignored Step {k} before Init"),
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
                    first: 0,
                    resumed: false,
                }))
            }
            Control::Target {
                epoch,
                from_instant,
                target,
                v,
            } => take_target(core, out, epoch, from_instant, &target, &v)?,
            Control::Stop => return Ok(None),
            other => {
                return Err(AgentError::Protocol(format!(
                    "unexpected {other:?} before Start"
                )))
            }
        }
    }
}
