//! The agent's Zenoh declarations: subscribers to its neighbours' sample keys, to the
//! coordinator's control keys and liveliness (all delivering to the [`Hub`]);
//! senders for its samples and status (declared keys, not publishers: see
//! `net::Sender`);
//! its own liveliness token, declared last (once the subscribers are known to the
//! router, the coordinator may start the run).

use std::sync::Arc;

use control::Sample;
use wire::keys::RunKeys;
use wire::{self, SampleMsg, Status};
use net::Sender;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::SampleKind;
use zenoh::Wait;

use crate::hub::{Hub, Incoming};
use crate::AgentError;

/// Subscriptions held for the life of the run (dropping them undeclares).
pub(crate) struct Subscriptions {
    _subs: Vec<Subscriber<()>>,
}

/// Declares every subscriber of agent `id` whose neighbours are `neighbour_ids`
/// (1-based, in neighbour order); everything is delivered to `hub`.
pub(crate) async fn subscribe(
    session: &zenoh::Session,
    keys: &RunKeys,
    id: usize,
    neighbour_ids: &[usize],
    hub: &Arc<Hub>,
) -> Result<Subscriptions, AgentError> {
    let mut subs = Vec::new();
    for (pos, &nb) in neighbour_ids.iter().enumerate() {
        let hub = Arc::clone(hub);
        let key = keys.sample(nb);
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s| {
                let bytes = s.payload().to_bytes();
                hub.deliver(Incoming::Sample {
                    pos,
                    bytes: &bytes,
                    recv_ns: net::unix_ns(),
                    source: net::source_of(&s),
                });
            })
            .await
            .map_err(|e| AgentError::zenoh(format!("subscribing to {key}"), e))?;
        subs.push(sub);
    }
    for key in [keys.control(), keys.control_for(id)] {
        let hub = Arc::clone(hub);
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s| {
                hub.deliver(Incoming::Control(
                    &s.payload().to_bytes(),
                    net::source_of(&s),
                ))
            })
            .await
            .map_err(|e| AgentError::zenoh(format!("subscribing to {key}"), e))?;
        subs.push(sub);
    }
    let key = keys.alive_coordinator();
    let hub = Arc::clone(hub);
    let sub = session
        .liveliness()
        .declare_subscriber(key.clone())
        .history(true)
        .callback(move |s| hub.deliver(Incoming::Coordinator(s.kind() == SampleKind::Put)))
        .await
        .map_err(|e| AgentError::zenoh(format!("watching the liveliness of {key}"), e))?;
    subs.push(sub);
    Ok(Subscriptions { _subs: subs })
}

/// The agent's publishers, counting what they send. Its puts are synchronous
/// (`zenoh::Wait`): the lockstep state machine publishes from inside a callback.
pub(crate) struct Outbox {
    sample: Sender,
    /// The same key, not express: a lockstep sample rides in one write with the
    /// `StepDone` (express, same priority) that always follows it at once.
    sample_batched: Sender,
    /// A declared publisher: the router caches its route (no subscriber has this
    /// exact key, so an undeclared key is routed afresh at every put).
    status: Publisher<'static>,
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
    ) -> Result<Outbox, AgentError> {
        let sample = Sender::declare(session, keys.sample(id), true).await?;
        Ok(Outbox {
            sample_batched: sample.with_express(false),
            sample,
            status: net::declare_publisher(session, keys.status(id)).await?,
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

    /// `batched` when an express put follows at once (see `sample_batched`).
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

    /// [`Outbox::sample_now`] for the async phases.
    pub async fn sample(&mut self, k: u64, initial: bool, s: &Sample) -> Result<(), AgentError> {
        self.sample_now(k, initial, s, false)
    }

    /// [`Outbox::status_now`] for the async phases.
    pub async fn status(&self, s: &Status) -> Result<(), AgentError> {
        self.status_now(s)
    }
}

/// Declares the liveliness token that tells the coordinator this agent is ready.
pub(crate) async fn declare_ready(
    session: &zenoh::Session,
    keys: &RunKeys,
    id: usize,
) -> Result<zenoh::liveliness::LivelinessToken, AgentError> {
    let key = keys.alive_agent(id);
    session
        .liveliness()
        .declare_token(key.clone())
        .await
        .map_err(|e| AgentError::zenoh(format!("declaring the liveliness token {key}"), e))
}
