//! The coordinator's control messages (targets, init, start, steps, stop): one
//! broadcast publisher on `ctl` and one per leader on `ctl/agent/<id>`, counted apart
//! from the samples. Every put names this session (source info): agents accept
//! control only from it.

use anyhow::{Context, Result};
use common::config::Swarm;
use common::keys::RunKeys;
use common::wire::{self, Control};
use zenoh::pubsub::Publisher;

pub struct ControlOut {
    broadcast: Publisher<'static>,
    /// Index id − 1; leaders only.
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

    /// To agent `id` (1-based), which must be a leader.
    pub async fn send_to(&mut self, id: usize, c: &Control) -> Result<()> {
        let publisher = self
            .direct
            .get(id.wrapping_sub(1))
            .and_then(Option::as_ref)
            .with_context(|| format!("agent {id} has no control key (not a leader)"))?;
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
