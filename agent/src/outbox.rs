//! The agent's senders: its samples (on a declared key, not a publisher: see
//! `net::Sender`; express for the initial broadcast, not express for an event's, so
//! that a busy link writes several in one batch) and its status, counting what they
//! send.
//!
//! Why apart from `subscriptions.rs`: the state machines that publish (`instants.rs`, the
//! real-time loop, the set-up) need the senders, and the subscriptions deliver into
//! the hub that drives those machines; a leaf keeps the imports one way.

use control::Sample;
use net::Sender;
use wire::keys::RunKeys;
use wire::{self, SampleMsg, Status};
use zenoh::pubsub::Publisher;
use zenoh::Wait;

use crate::AgentError;

/// The agent's publishers, counting what they send. Its puts are synchronous
/// (`zenoh::Wait`): the lockstep state machine publishes from inside a callback.
pub(crate) struct Outbox {
    sample: Sender,
    /// The same key, not express, for every event's sample. In lockstep it rides in
    /// one write with the `StepDone` (express, same priority) that always follows it
    /// at once. In real time it goes out as soon as the link's TX task runs, and
    /// where a link is busy (the router's fan-out, 300 agents at 100 ticks/s) the
    /// samples queued behind it share one batch instead of a write each: the latency
    /// tail of an overloaded run falls 6–15× (BENCHMARKS.md, "Kept: event samples
    /// not express").
    sample_batched: Sender,
    /// A declared publisher: the router caches its route (no subscriber has this
    /// exact key, so an undeclared key is routed afresh at every put). On a
    /// `Sender` the 1000-agent start-up was 12 s against 17, and the 100-agent
    /// lockstep 92–96 instants/s against 121–127 (BENCHMARKS.md, "Start-up").
    status: Publisher<'static>,
    /// The input to an external plant (`plant/<id>/input`), if the plant is one.
    plant_input: Option<Publisher<'static>>,
    /// Payload bytes published on the sample key.
    pub bytes_sent: u64,
    /// Sample puts so far (the sequence number of their source info).
    sn: u32,
    /// The message reused for every sample (no per-instant vectors); `events` counts
    /// the events published so far (the initial broadcast excluded).
    msg: SampleMsg,
}

impl Outbox {
    pub async fn declare(
        session: &zenoh::Session,
        keys: &RunKeys,
        id: usize,
        external_plant: bool,
    ) -> Result<Outbox, AgentError> {
        let plant_input = match external_plant {
            true => Some(net::declare_publisher(session, keys.plant_input(id)).await?),
            false => None,
        };
        let sample = Sender::declare(session, keys.sample(id), true).await?;
        Ok(Outbox {
            sample_batched: sample.with_express(false),
            sample,
            status: net::declare_publisher(session, keys.status(id)).await?,
            plant_input,
            bytes_sent: 0,
            sn: 0,
            msg: SampleMsg {
                agent: u32::try_from(id).unwrap_or(u32::MAX),
                instant: 0,
                initial: false,
                events: 0,
                sent_unix_ns: 0,
                state: Vec::new(),
                comp: Vec::new(),
            },
        })
    }

    /// Publishes this agent's sample of instant k (`initial` for the t₀ broadcast);
    /// A restarted agent carries on its predecessor's event count.
    pub fn resume_events(&mut self, events: u64) {
        self.msg.events = events;
    }

    /// `batched`: not express (see `sample_batched`).
    pub fn sample_now(
        &mut self,
        k: u64,
        initial: bool,
        s: &Sample,
        batched: bool,
    ) -> Result<(), AgentError> {
        let msg = &mut self.msg;
        msg.instant = k;
        msg.initial = initial;
        msg.events += u64::from(!initial);
        msg.sent_unix_ns = net::unix_ns();
        msg.state.clear();
        msg.state.extend(s.state.iter().copied());
        msg.comp.clear();
        msg.comp.extend(s.comp.iter().copied());
        let bytes = wire::encode(&*msg);
        self.bytes_sent += bytes.len() as u64;
        let publisher = if batched {
            &self.sample_batched
        } else {
            &self.sample
        };
        self.sn = self.sn.wrapping_add(1);
        publisher
            .put_now(bytes, self.sn)
            .map_err(|e| AgentError::zenoh(format!("publishing the sample of instant {k}"), e))
    }

    pub fn status_now(&self, s: &Status) -> Result<(), AgentError> {
        self.status
            .put(wire::encode(s))
            .source_info(net::source_info(&self.status, 0))
            .wait()
            .map_err(|e| AgentError::zenoh("publishing a status", e))
    }

    /// Sends the input `u` of instant `k` to the external plant (`docs/plant.md`);
    /// nothing without one.
    pub fn plant_input_now(&self, k: u64, u: &[f64]) -> Result<(), AgentError> {
        let Some(p) = &self.plant_input else {
            return Ok(());
        };
        p.put(wire::plant::encode_plant(k, u))
            .source_info(net::source_info(p, 0))
            .wait()
            .map_err(|e| AgentError::zenoh(format!("publishing the plant input of instant {k}"), e))
    }

    /// [`Outbox::sample_now`] for the async phases.
    pub async fn sample(&mut self, k: u64, initial: bool, s: &Sample) -> Result<(), AgentError> {
        self.sample_now(k, initial, s, false)
    }

    /// [`Outbox::status_now`] for the async phases.
    pub async fn status(&self, s: &Status) -> Result<(), AgentError> {
        self.status_now(s)
    }
}
