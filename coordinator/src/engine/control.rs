//! The coordinator's control messages (targets, init, start, steps, stop): one
//! broadcast publisher on `ctl` and one per leader on `ctl/agent/<id>`, counted apart
//! from the samples. Every put names this session (source info): agents accept
//! control only from it.

use anyhow::{Context, Result};
use design::config::Swarm;
use wire::keys::RunKeys;
use wire::{self, Control};
use zenoh::pubsub::Publisher;

pub struct ControlOut {
    session: zenoh::Session,
    keys: RunKeys,
    broadcast: Publisher<'static>,
    /// Index id − 1; leaders from the start, others when first needed (a restart).
    direct: Vec<Option<Publisher<'static>>>,
    pub sent: u64,
    pub bytes: u64,
}

impl ControlOut {
    pub async fn declare(session: &zenoh::Session, keys: &RunKeys, swarm: &Swarm) -> Result<Self> {
        let broadcast = net::declare_publisher(session, keys.control()).await?;
        let mut direct = Vec::with_capacity(swarm.n);
        for i in 0..swarm.n {
            direct.push(if swarm.leaders().any(|l| l == i) {
                Some(net::declare_publisher(session, keys.control_for(i + 1)).await?)
            } else {
                None
            });
        }
        Ok(ControlOut {
            session: session.clone(),
            keys: keys.clone(),
            broadcast,
            direct,
            sent: 0,
            bytes: 0,
        })
    }

    pub async fn broadcast(&mut self, c: &Control) -> Result<()> {
        let bytes = wire::encode(c);
        self.sent += 1;
        self.bytes += bytes.len() as u64;
        self.broadcast
            .put(bytes)
            .source_info(net::source_info(&self.broadcast, 0))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))
            .context("publishing a control message")
    }

    /// To agent `id` (1-based) alone.
    pub async fn send_to(&mut self, id: usize, c: &Control) -> Result<()> {
        let slot = self
            .direct
            .get_mut(id.wrapping_sub(1))
            .with_context(|| format!("agent {id} does not exist"))?;
        if slot.is_none() {
            *slot = Some(net::declare_publisher(&self.session, self.keys.control_for(id)).await?);
        }
        let publisher = slot.as_ref().context("a declared publisher")?;
        let bytes = wire::encode(c);
        self.sent += 1;
        self.bytes += bytes.len() as u64;
        publisher
            .put(bytes)
            .source_info(net::source_info(publisher, 0))
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("sending a control message to agent {id}"))
    }
}
