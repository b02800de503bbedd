//! The agent's Zenoh declarations: subscribers to its neighbours' sample keys, to the
//! coordinator's control keys and liveliness; publishers for its samples and status;
//! its own liveliness token, declared last (once the subscribers are known to the
//! router, the coordinator may start the run).

use common::control::Sample;
use common::keys::RunKeys;
use common::wire::{self, SampleMsg, Status};
use tokio::sync::mpsc;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::SampleKind;

use crate::mailbox::Input;
use crate::AgentError;

/// Subscriptions held for the life of the run (dropping them undeclares).
pub(crate) struct Subscriptions {
    _subs: Vec<Subscriber<()>>,
}

fn payload(s: &zenoh::sample::Sample) -> Vec<u8> {
    s.payload().to_bytes().into_owned()
}

/// Declares every subscriber of agent `id` whose neighbours are `neighbour_ids`
/// (1-based, in neighbour order); everything is pushed into `tx`.
pub(crate) async fn subscribe(
    session: &zenoh::Session,
    keys: &RunKeys,
    id: usize,
    neighbour_ids: &[usize],
    tx: &mpsc::UnboundedSender<Input>,
) -> Result<Subscriptions, AgentError> {
    let mut subs = Vec::new();
    for (pos, &nb) in neighbour_ids.iter().enumerate() {
        let tx = tx.clone();
        let key = keys.sample(nb);
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s| {
                let _ = tx.send(Input::Sample {
                    pos,
                    bytes: payload(&s),
                    recv_ns: net::unix_ns(),
                });
            })
            .await
            .map_err(|e| AgentError::zenoh(format!("subscribing to {key}"), e))?;
        subs.push(sub);
    }
    for key in [keys.control(), keys.control_for(id)] {
        let tx = tx.clone();
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s| {
                let _ = tx.send(Input::Control(payload(&s)));
            })
            .await
            .map_err(|e| AgentError::zenoh(format!("subscribing to {key}"), e))?;
        subs.push(sub);
    }
    let key = keys.alive_coordinator();
    let tx = tx.clone();
    let sub = session
        .liveliness()
        .declare_subscriber(key.clone())
        .history(true)
        .callback(move |s| {
            let _ = tx.send(Input::Coordinator(s.kind() == SampleKind::Put));
        })
        .await
        .map_err(|e| AgentError::zenoh(format!("watching the liveliness of {key}"), e))?;
    subs.push(sub);
    Ok(Subscriptions { _subs: subs })
}

/// The agent's publishers, counting what they send.
pub(crate) struct Outbox {
    id: usize,
    sample: Publisher<'static>,
    status: Publisher<'static>,
    /// Payload bytes published on the sample key.
    pub bytes_sent: u64,
    /// Events published so far (the initial broadcast excluded).
    events: u64,
}

impl Outbox {
    pub async fn declare(
        session: &zenoh::Session,
        keys: &RunKeys,
        id: usize,
    ) -> Result<Outbox, AgentError> {
        Ok(Outbox {
            id,
            sample: net::declare_publisher(session, keys.sample(id)).await?,
            status: net::declare_publisher(session, keys.status(id)).await?,
            bytes_sent: 0,
            events: 0,
        })
    }

    /// Publishes this agent's sample of instant k (`initial` for the t₀ broadcast).
    pub async fn sample(&mut self, k: u64, initial: bool, s: &Sample) -> Result<(), AgentError> {
        let msg = SampleMsg {
            agent: u32::try_from(self.id).unwrap_or(u32::MAX),
            instant: k,
            initial,
            events: self.events + u64::from(!initial),
            sent_unix_ns: net::unix_ns(),
            state: s.state.iter().copied().collect(),
            comp: s.comp.iter().copied().collect(),
        };
        let bytes = wire::encode(&msg);
        self.bytes_sent += bytes.len() as u64;
        self.events = msg.events;
        self.sample
            .put(bytes)
            .await
            .map_err(|e| AgentError::zenoh(format!("publishing the sample of instant {k}"), e))
    }

    pub async fn status(&self, s: &Status) -> Result<(), AgentError> {
        self.status
            .put(wire::encode(s))
            .await
            .map_err(|e| AgentError::zenoh("publishing a status", e))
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
