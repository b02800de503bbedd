//! Lockstep mode: virtual time paced by the coordinator, deterministic.
//!
//! Instant k: decide (trigger, publish on an event), report `StepDone{k}`; on the
//! coordinator's `Step{k, triggered, target_epoch}`, wait for the instant-k samples of
//! the neighbours listed as triggered, take the Euler step, switch to the targets of
//! `target_epoch` (a leader whose target changes broadcasts at k+1, forced) and decide
//! k+1. The result is bit-for-bit that of `control::reference::Reference`.
//!
//! With an external plant, the Euler step publishes the input u_k on the plant's
//! input key, and instant k+1 (or the end of the run, after the last instant) waits
//! for the plant's measurement of k+1, applied before deciding: the plant holds the
//! run's pace like a neighbour does (`docs/plant.md`).
//!
//! Why a synchronous state machine: the instants run inside the Zenoh callbacks that
//! deliver the samples and the `Step` (through [`crate::hub::Hub`]), which publish the
//! next instant right there, so an instant costs one wake-up of one thread instead of
//! three (callback → agent task → Zenoh's sender). The async side only waits for the
//! outcome and enforces the deadlines ([`Instants::check_deadline`]).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use wire::{Control, Status};

use crate::compute::Core;
use crate::filing::{Filer, Slot};
use crate::incoming::Incoming;
use crate::outbox::Outbox;
use crate::outcome::Ended;
use crate::AgentError;

/// The run's length and deadlines.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub steps: u64,
    /// The first instant (0, or later for a restarted agent).
    pub first: u64,
    /// Restarted: the first instant's broadcast is forced.
    pub resumed: bool,
    /// Longest wait for the coordinator's `Step` after `StepDone`.
    pub idle: Duration,
    /// Longest wait for the neighbours' samples after `Step`.
    pub sample_wait: Duration,
    /// Longest wait for an external plant's measurement.
    pub plant_wait: Duration,
}

/// What instant `k` waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// `StepDone{k}` is out; waiting for `Step{k}`.
    Step,
    /// `Step{k}` arrived; waiting for the samples in `need`.
    Samples { target_epoch: u32 },
    /// Instant k − 1 is stepped and its input sent; waiting for the external plant's
    /// measurement of k.
    Measurement { target_epoch: u32 },
}

/// The lockstep run of one agent, fed one input at a time.
pub(crate) struct Instants {
    core: Core,
    out: Outbox,
    files: Filer,
    settings: Settings,
    k: u64,
    phase: Phase,
    /// When the current phase began (its deadline runs from there).
    since: Instant,
    /// Control messages that arrived while waiting for samples, for the next instant.
    deferred: VecDeque<Control>,
    /// (neighbour id, position), sorted by id: who of the triggered is a neighbour.
    by_id: Vec<(usize, usize)>,
    /// The samples instant k needs (reused from instant to instant).
    need: Vec<(usize, Slot)>,
    outcome: Option<Result<Ended, AgentError>>,
}

impl Instants {
    /// Takes over after `Start{Lockstep}`: decides and publishes instant 0, then
    /// handles the control messages that were already queued.
    pub fn start(
        core: Core,
        out: Outbox,
        files: Filer,
        deferred: VecDeque<Control>,
        settings: Settings,
    ) -> Instants {
        let mut by_id: Vec<(usize, usize)> = files
            .ids()
            .iter()
            .enumerate()
            .map(|(pos, &id)| (id, pos))
            .collect();
        by_id.sort_unstable();
        let mut run = Instants {
            core,
            out,
            files,
            settings,
            k: settings.first,
            phase: Phase::Step,
            since: Instant::now(),
            deferred: VecDeque::new(),
            by_id,
            need: Vec::new(),
            outcome: None,
        };
        if settings.first >= settings.steps {
            run.outcome = Some(Ok(Ended::Completed));
            run.deferred = deferred;
            return run;
        }
        run.publish(settings.resumed);
        run.deferred = deferred;
        run.replay_deferred();
        run
    }

    pub fn is_finished(&self) -> bool {
        self.outcome.is_some()
    }

    fn finish(&mut self, outcome: Result<Ended, AgentError>) {
        self.outcome.get_or_insert(outcome);
    }

    /// Decides instant `k` and publishes its sample (on an event) and `StepDone`.
    fn publish(&mut self, forced: bool) {
        let k = self.k;
        let published = self.core.decide(k, forced);
        let sent = match &published {
            // Batched: the express StepDone below sends both in one write.
            Some(s) => self.out.sample_now(k, false, s, true),
            None => Ok(()),
        }
        .and_then(|()| {
            self.out.status_now(&Status::StepDone {
                k,
                triggered: published.is_some(),
            })
        });
        match sent {
            Ok(()) => {
                self.phase = Phase::Step;
                self.since = Instant::now();
            }
            Err(e) => self.finish(Err(e)),
        }
    }

    /// Handles one input; does nothing once the run has an outcome.
    pub fn on(&mut self, input: Incoming<'_>) {
        if self.is_finished() {
            return;
        }
        match input {
            Incoming::Sample {
                pos,
                bytes,
                recv_ns,
                source,
            } => {
                self.files.file(pos, bytes, recv_ns, source);
                self.try_advance();
            }
            Incoming::Measurement(bytes, source) => {
                self.files.file_measurement(bytes, source);
                self.try_measured();
            }
            Incoming::Control(bytes, source) => {
                if let Some(c) = self.files.members.control(source, bytes) {
                    self.on_control(c);
                }
            }
            Incoming::Coordinator(true) => {}
            Incoming::Coordinator(false) => self.finish(Err(AgentError::CoordinatorGone {
                phase: "lockstep run",
            })),
            Incoming::Shutdown(s) => self.finish(Err(s.into())),
        }
    }

    fn on_control(&mut self, c: Control) {
        match (self.phase, c) {
            (_, Control::Stop) => self.finish(Ok(Ended::Stopped)),
            (
                Phase::Step,
                Control::Step {
                    k,
                    triggered,
                    target_epoch,
                },
            ) if k == self.k => {
                self.need.clear();
                for t in triggered {
                    if let Ok(i) = self
                        .by_id
                        .binary_search_by_key(&(t as usize), |&(id, _)| id)
                    {
                        if let Some(&(_, pos)) = self.by_id.get(i) {
                            self.need.push((pos, (k, true)));
                        }
                    }
                }
                self.need.sort_unstable();
                self.need.dedup();
                self.phase = Phase::Samples { target_epoch };
                self.since = Instant::now();
                self.try_advance();
            }
            // A restarted agent may see the end of an instant it was not in.
            (Phase::Step, Control::Step { k, .. }) if k < self.k => {
                tracing::debug!("ignored Step {k} (resumed at {})", self.k);
            }
            (Phase::Step, other) => self.finish(Err(AgentError::Protocol(format!(
                "expected Step {}, got {other:?}",
                self.k
            )))),
            // Kept for the next instant, as the mailbox does while waiting for samples.
            (Phase::Samples { .. } | Phase::Measurement { .. }, other) => {
                self.deferred.push_back(other)
            }
        }
    }

    /// Ends instant k once `Step{k}` and every needed sample are in: holds the
    /// samples, takes the Euler step, switches epoch and publishes instant k+1.
    fn try_advance(&mut self) {
        let Phase::Samples { target_epoch } = self.phase else {
            return;
        };
        if self.is_finished() || !self.need.iter().all(|&(p, s)| self.files.has(p, s)) {
            return;
        }
        for &(pos, slot) in &self.need {
            if let Some(s) = self.files.take(pos, slot) {
                // Through the channel model, exactly as `sim::Reference` delivers.
                self.core.receive(pos, slot.0, s);
            }
        }
        if let Err(e) = self.core.advance() {
            return self.finish(Err(e));
        }
        if let Some(u) = self.core.plant_input() {
            if let Err(e) = self.out.plant_input_now(self.k, &u) {
                return self.finish(Err(e));
            }
            self.k += 1;
            self.phase = Phase::Measurement { target_epoch };
            self.since = Instant::now();
            return self.try_measured();
        }
        self.k += 1;
        self.next_instant(target_epoch);
    }

    /// With an external plant: once its measurement of instant k is in, applies it
    /// and goes on to instant k (or ends the run after the last one).
    fn try_measured(&mut self) {
        let Phase::Measurement { target_epoch } = self.phase else {
            return;
        };
        let k = self.k;
        let Some(plant) = self.files.plant.as_mut().filter(|p| p.has(k)) else {
            return;
        };
        let Some((_, values)) = plant.take() else {
            return;
        };
        if let Err(e) = self.core.measure(k, &values) {
            return self.finish(Err(e));
        }
        self.next_instant(target_epoch);
    }

    /// Instant k: ends the run after the last one, else switches epoch and decides.
    fn next_instant(&mut self, target_epoch: u32) {
        if self.k >= self.settings.steps {
            self.finish(Ok(Ended::Completed));
            return;
        }
        match self.core.use_epoch(target_epoch) {
            Ok(forced) => self.publish(forced),
            Err(e) => return self.finish(Err(e)),
        }
        self.replay_deferred();
    }

    /// Handles the control messages kept while waiting for samples.
    fn replay_deferred(&mut self) {
        while self.phase == Phase::Step && !self.is_finished() {
            let Some(c) = self.deferred.pop_front() else {
                break;
            };
            self.on_control(c);
        }
    }

    /// The deadline of the current phase, or `None` once the run has an outcome
    /// (given here, as a `Deadline` error, when `now` is past the deadline).
    pub fn check_deadline(&mut self, now: Instant) -> Option<Instant> {
        if self.is_finished() {
            return None;
        }
        let wait = match self.phase {
            Phase::Step => self.settings.idle,
            Phase::Samples { .. } => self.settings.sample_wait,
            Phase::Measurement { .. } => self.settings.plant_wait,
        };
        let deadline = self.since.checked_add(wait)?;
        if now < deadline {
            return Some(deadline);
        }
        let what = match self.phase {
            Phase::Step => "the coordinator's Step".to_owned(),
            Phase::Samples { .. } => self.files.describe_missing(&self.need),
            Phase::Measurement { .. } => {
                let last = self.files.plant.as_ref().and_then(|p| p.last_instant());
                self.finish(Err(AgentError::PlantSilent {
                    id: self.core.id(),
                    what: format!(
                        "no measurement of instant {} (the last was of {last:?})",
                        self.k
                    ),
                    ms: wait.as_millis() as u64,
                }));
                return None;
            }
        };
        self.finish(Err(AgentError::Deadline {
            what,
            ms: wait.as_millis() as u64,
        }));
        None
    }

    /// Gives everything back, with the outcome (a protocol error if there is none).
    pub fn into_parts(
        self,
    ) -> (
        Core,
        Outbox,
        Filer,
        VecDeque<Control>,
        Result<Ended, AgentError>,
    ) {
        let result = self
            .outcome
            .unwrap_or_else(|| Err(AgentError::Protocol("the lockstep run did not end".into())));
        (self.core, self.out, self.files, self.deferred, result)
    }
}
