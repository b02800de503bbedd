//! The agent's Zenoh subscriptions: its neighbours' sample keys, an external plant's
//! measurement key, the coordinator's
//! control keys and liveliness (all delivering to the [`Hub`]), and its own liveliness
//! token, declared last (once the subscribers are known to the router, the
//! coordinator may start the run). Its senders are `outbox.rs`.

use std::sync::Arc;

use wire::keys::RunKeys;
use zenoh::pubsub::Subscriber;
use zenoh::sample::SampleKind;

use crate::hub::Hub;
use crate::incoming::Incoming;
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
    external_plant: bool,
    hub: &Arc<Hub>,
) -> Result<Subscriptions, AgentError> {
    let mut subs = Vec::new();
    if external_plant {
        let hub = Arc::clone(hub);
        let key = keys.plant_measurement(id);
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s| {
                hub.deliver(Incoming::Measurement(
                    &s.payload().to_bytes(),
                    net::source_of(&s),
                ))
            })
            .await
            .map_err(|e| AgentError::zenoh(format!("subscribing to {key}"), e))?;
        subs.push(sub);
    }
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

/// Declares the liveliness token that tells the coordinator this agent is ready.
pub(crate) async fn declare_ready(
    session: &zenoh::Session,
    keys: &RunKeys,
    id: usize,
) -> Result<zenoh::liveliness::LivelinessToken, AgentError> {
    let session_hex = wire::listener::source_hex(&net::session_source(session));
    let key = keys.alive_agent(id, &session_hex);
    session
        .liveliness()
        .declare_token(key.clone())
        .await
        .map_err(|e| AgentError::zenoh(format!("declaring the liveliness token {key}"), e))
}
