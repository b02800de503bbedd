//! Everything the coordinator hears during a plan, in one queue: what the agents
//! publish (samples and status, one subscriber on `keys.all_agents()`, so an agent's
//! samples are seen before its later status), their liveliness, and child exits.
//!
//! Samples are counted here, per agent, apart from control traffic, and never acted
//! on: the coordinator does not relay or compute state. Only members speak
//! (`wire::members`): a sample counts only if it comes from the session bound to
//! its agent id ([`super::slices::Bindings`]) and is newer than the last one counted
//! from it; foreign and stale samples are counted apart, as are malformed ones, and
//! a status from another session is ignored and counted. In real time the samples
//! and heartbeats counted also feed the overload watch (`pace.rs`).

use std::process::ExitStatus;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Result};
use tokio::sync::mpsc;
use tokio::time::Instant;
use wire::keys::{parse_agent_key, parse_alive_agent, RunKeys};
use wire::members::{Gate, SourceId};
use wire::{self, SampleMsg, Status};
use zenoh::pubsub::Subscriber;
use zenoh::sample::SampleKind;

use super::pace::PaceWatch;
use super::slices::Bindings;
use crate::recording::live::Tap;

/// Raw inputs, as pushed by the zenoh callbacks and the child poller.
#[derive(Debug)]
pub enum Raw {
    Agent {
        id: usize,
        sample: bool,
        bytes: Vec<u8>,
        recv_ns: u64,
        /// The publishing session (its source info).
        source: Option<SourceId>,
    },
    /// A message on an agent key that is neither a sample nor a status.
    Stray {
        key: String,
    },
    /// Agent `id`'s token, declared by `session` (from its key).
    Alive {
        id: usize,
        session: Option<SourceId>,
        up: bool,
    },
    Exited {
        id: usize,
        status: ExitStatus,
    },
    /// A host daemon's liveliness token went away (with its agents).
    HostLost {
        host: String,
    },
    /// A host daemon's liveliness token appeared again (restarted, or reachable
    /// again after an outage longer than the link lease).
    HostBack {
        host: String,
    },
}

/// What the run logic sees (samples are consumed by the counters).
#[derive(Debug)]
pub enum Event {
    Status { id: usize, status: Status },
    Alive { id: usize, up: bool },
    Exited { id: usize, status: ExitStatus },
    HostLost { host: String },
    HostBack { host: String },
}

/// Samples seen on the wire, per agent (index = id − 1).
#[derive(Debug, Clone)]
pub struct WireCounts {
    /// Instants of the event samples seen (initial broadcasts excluded).
    pub events: Vec<Vec<u64>>,
    /// Whether the initial broadcast was seen.
    pub initial: Vec<bool>,
    /// Payload bytes seen on each sample key.
    pub sample_bytes: Vec<u64>,
    pub malformed_samples: u64,
    /// Samples on each agent's key not from its session (index id − 1; keys of ids
    /// beyond the swarm in `foreign_elsewhere`).
    pub foreign_on_key: Vec<u64>,
    /// Samples of each agent's session not newer than the last one counted: replays,
    /// out of order.
    pub stale_on_key: Vec<u64>,
    /// Samples on the keys of agent ids that are not in the swarm.
    pub foreign_elsewhere: u64,
    /// Status messages on agents' keys not from their sessions (ignored).
    pub foreign_status: u64,
    pub status_received: u64,
    pub status_bytes: u64,
    /// Publish-to-receive latency at the coordinator of every valid sample of the run.
    /// Initial samples are not counted: they are the `Init` handshake, exchanged all
    /// at once before the clock starts, with every agent waiting for all of them.
    pub latencies: control::stats::Latencies,
}

/// When anything last arrived on each agent's keys (sample or status), stamped in
/// the Zenoh callback itself: a sample proves an agent alive as well as a heartbeat
/// does, and the stamp stays true even when the run loop lags behind its queue on
/// an overloaded machine.
#[derive(Debug, Clone)]
pub struct Heard {
    base: std::time::Instant,
    /// ns since `base`, per agent (index = id − 1).
    at: Arc<Vec<AtomicU64>>,
}

impl Heard {
    fn new(n: usize) -> Heard {
        Heard {
            base: std::time::Instant::now(),
            at: Arc::new((0..n).map(|_| AtomicU64::new(0)).collect()),
        }
    }

    fn stamp(&self, id: usize) {
        if let Some(slot) = id.checked_sub(1).and_then(|i| self.at.get(i)) {
            slot.store(self.base.elapsed().as_nanos() as u64, Ordering::Relaxed);
        }
    }

    /// Marks every agent heard now (nobody is late before the run starts).
    pub fn reset(&self, at: Instant) {
        let ns = at
            .into_std()
            .saturating_duration_since(self.base)
            .as_nanos() as u64;
        for slot in self.at.iter() {
            slot.fetch_max(ns, Ordering::Relaxed);
        }
    }

    /// Agent `id` counts as heard at `at` (a restarted agent rejoining).
    pub fn touch(&self, id: usize, at: Instant) {
        let ns = at
            .into_std()
            .saturating_duration_since(self.base)
            .as_nanos() as u64;
        if let Some(slot) = id.checked_sub(1).and_then(|i| self.at.get(i)) {
            slot.fetch_max(ns, Ordering::Relaxed);
        }
    }

    /// How long agent `id` has been silent at `now`.
    pub fn silence(&self, id: usize, now: Instant) -> Duration {
        let at = id
            .checked_sub(1)
            .and_then(|i| self.at.get(i))
            .map_or(0, |s| s.load(Ordering::Relaxed));
        now.into_std()
            .saturating_duration_since(self.base + Duration::from_nanos(at))
    }
}

/// The coordinator's inbox for one plan.
pub struct Inbox {
    rx: mpsc::UnboundedReceiver<Raw>,
    _subs: Vec<Subscriber<()>>,
    d: usize,
    m: usize,
    n: usize,
    /// Who owns each agent id (bound at the slice query).
    bindings: Arc<Bindings>,
    /// By agent index: the owner's session and the last sample counted.
    gate: Gate,
    pub wire: WireCounts,
    pub heard: Heard,
    /// The last valid sample of each agent (index id − 1): what a restarted agent
    /// resumes from, and its neighbours' latest.
    pub last: Vec<Option<SampleMsg>>,
    /// `--record`: every sample counted, as received.
    pub tap: Option<Tap>,
    /// Real time: the overload watch, fed every counted sample and heartbeat.
    pub pace: Option<PaceWatch>,
}

impl Inbox {
    /// Declares the subscribers (before any agent is spawned). `tx`/`rx` is the queue,
    /// which the child poller shares.
    #[allow(clippy::too_many_arguments)]
    pub async fn open(
        session: &zenoh::Session,
        keys: &RunKeys,
        n: usize,
        d: usize,
        m: usize,
        bindings: Arc<Bindings>,
        tx: mpsc::UnboundedSender<Raw>,
        rx: mpsc::UnboundedReceiver<Raw>,
    ) -> Result<Inbox> {
        let agents = keys.all_agents();
        let t = tx.clone();
        let heard = Heard::new(n);
        let stamps = heard.clone();
        let owners = Arc::clone(&bindings);
        let sub = session
            .declare_subscriber(agents.clone())
            .callback(move |s| {
                let key = s.key_expr().as_str();
                let raw = match parse_agent_key(key) {
                    Some((_, id, kind)) if kind == "sample" || kind == "status" => {
                        let source = net::source_of(&s);
                        // Only the agent's own session proves it alive.
                        if source.is_some() && owners.get(id) == source {
                            stamps.stamp(id);
                        }
                        Raw::Agent {
                            id,
                            sample: kind == "sample",
                            bytes: s.payload().to_bytes().into_owned(),
                            recv_ns: net::unix_ns(),
                            source,
                        }
                    }
                    _ => Raw::Stray {
                        key: key.to_owned(),
                    },
                };
                let _ = t.send(raw);
            })
            .await
            .map_err(|e| anyhow!("subscribing to {agents}: {e}"))?;
        let alive = keys.alive_agents();
        let t = tx;
        let live = session
            .liveliness()
            .declare_subscriber(alive.clone())
            .history(true)
            .callback(move |s| {
                if let Some((id, session)) = parse_alive_agent(s.key_expr().as_str()) {
                    let _ = t.send(Raw::Alive {
                        id,
                        session,
                        up: s.kind() == SampleKind::Put,
                    });
                }
            })
            .await
            .map_err(|e| anyhow!("watching the liveliness of {alive}: {e}"))?;
        Ok(Inbox {
            rx,
            _subs: vec![sub, live],
            d,
            m,
            n,
            bindings,
            gate: Gate::new(n),
            wire: WireCounts {
                events: vec![Vec::new(); n],
                initial: vec![false; n],
                sample_bytes: vec![0; n],
                malformed_samples: 0,
                foreign_on_key: vec![0; n],
                stale_on_key: vec![0; n],
                foreign_elsewhere: 0,
                foreign_status: 0,
                status_received: 0,
                status_bytes: 0,
                latencies: control::stats::Latencies::new(),
            },
            heard,
            last: vec![None; n],
            tap: None,
            pace: None,
        })
    }

    /// Whether `source` owns agent `id` (learning the owner from the bindings).
    fn is_owner(&mut self, id: usize, source: Option<SourceId>) -> bool {
        let Some(i) = id.checked_sub(1).filter(|&i| i < self.n) else {
            return false;
        };
        // A restarted agent is bound to its new session: follow the bindings.
        if let Some(s) = self.bindings.get(id) {
            if self.gate.source(i) != Some(s) {
                self.gate.set_source(i, s);
            }
        }
        self.gate.check_source(i, source)
    }

    fn count_sample(&mut self, id: usize, bytes: &[u8], recv_ns: u64, source: Option<SourceId>) {
        if !self.is_owner(id, source) {
            match id
                .checked_sub(1)
                .and_then(|i| self.wire.foreign_on_key.get_mut(i))
            {
                Some(c) => {
                    *c += 1;
                    if *c == 1 {
                        tracing::warn!(
                            "rejected a sample on agent {id}'s key from another session"
                        );
                    }
                }
                None => self.wire.foreign_elsewhere += 1,
            }
            return;
        }
        let msg = match wire::decode_sample(bytes, self.d, self.m) {
            Ok(msg) if msg.agent as usize == id => msg,
            Ok(msg) => {
                self.wire.malformed_samples += 1;
                tracing::warn!(
                    "dropped a sample from agent {} on agent {id}'s key",
                    msg.agent
                );
                return;
            }
            Err(e) => {
                self.wire.malformed_samples += 1;
                tracing::warn!("dropped a malformed sample on agent {id}'s key: {e}");
                return;
            }
        };
        if !self.gate.fresh(id - 1, &msg) {
            self.wire.stale_on_key[id - 1] += 1;
            tracing::debug!(
                "rejected agent {id}'s sample of instant {} (events {}): not newer",
                msg.instant,
                msg.events
            );
            return;
        }
        let i = id - 1;
        self.wire.sample_bytes[i] += bytes.len() as u64;
        if msg.initial {
            self.wire.initial[i] = true;
        } else {
            // Latency of the run's samples only (see `latencies`).
            let latency = recv_ns.saturating_sub(msg.sent_unix_ns);
            self.wire.latencies.record_ns(latency);
            self.wire.events[i].push(msg.instant);
            if let Some(pace) = &mut self.pace {
                pace.observe(id, msg.instant, recv_ns, Some(latency));
            }
        }
        if let Some(tap) = &self.tap {
            tap.sample(id, bytes, &msg, recv_ns);
        }
        self.last[i] = Some(msg);
    }

    /// The next event before `deadline` (`None` when it passed). Samples are counted
    /// on the way.
    pub async fn next(&mut self, deadline: Instant) -> Option<Event> {
        loop {
            let raw = match tokio::time::timeout_at(deadline, self.rx.recv()).await {
                Ok(Some(raw)) => raw,
                // The queue cannot close while `self` holds a sender's subscriber;
                // treat it like a deadline.
                Ok(None) | Err(_) => return None,
            };
            match raw {
                Raw::Agent {
                    id,
                    sample: true,
                    bytes,
                    recv_ns,
                    source,
                } => self.count_sample(id, &bytes, recv_ns, source),
                Raw::Agent {
                    id,
                    sample: false,
                    bytes,
                    source,
                    recv_ns,
                } => {
                    if !self.is_owner(id, source) {
                        self.wire.foreign_status += 1;
                        tracing::debug!(
                            "ignored a status on agent {id}'s key from another session"
                        );
                        continue;
                    }
                    self.wire.status_received += 1;
                    self.wire.status_bytes += bytes.len() as u64;
                    match wire::decode_status(&bytes) {
                        Ok(status) if id <= self.n => {
                            if let (Status::Heartbeat { k }, Some(pace)) = (&status, &mut self.pace)
                            {
                                pace.observe(id, *k, recv_ns, None);
                            }
                            return Some(Event::Status { id, status });
                        }
                        Ok(_) => {
                            tracing::warn!("status on the key of agent {id}, which does not exist")
                        }
                        Err(e) => tracing::warn!("ignored a malformed status from agent {id}: {e}"),
                    }
                }
                Raw::Stray { key } => tracing::debug!("ignored a message on {key}"),
                // Only the token of the session bound to the agent: a dead
                // incarnation's going away (or a stranger's) says nothing of it.
                Raw::Alive { id, session, up }
                    if id <= self.n && session.is_some() && self.bindings.get(id) == session =>
                {
                    return Some(Event::Alive { id, up })
                }
                Raw::Alive { id, up, .. } => {
                    tracing::debug!("ignored a liveliness token of agent {id} (up: {up}) from a session not bound to it")
                }
                Raw::Exited { id, status } => return Some(Event::Exited { id, status }),
                Raw::HostLost { host } => return Some(Event::HostLost { host }),
                Raw::HostBack { host } => return Some(Event::HostBack { host }),
            }
        }
    }

    /// Like [`Inbox::next`] with a timeout.
    pub async fn next_within(&mut self, wait: Duration) -> Option<Event> {
        self.next(Instant::now() + wait).await
    }
}
