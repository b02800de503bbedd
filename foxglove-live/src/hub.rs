//! The state every connection and the publisher share: the advertised channels,
//! who subscribes to each, the connected clients' queues and the counters.
//!
//! `publish` is the hot path and never waits: it takes a read lock held for a few
//! `try_send`s and hands each subscriber's queue a reference-counted payload; a full
//! queue drops the frame and counts it. Everything else (advertising, subscribing,
//! connecting) is rare and takes the write lock. Locks are always taken channels
//! first, clients second.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, RwLock};

use axum::body::Bytes;
use tokio::sync::{mpsc, watch};

use crate::protocol::{self, Channel, ChannelId, SubscriptionId};

/// A connection's id, for the log.
pub type ClientId = u64;

/// Room for `advertise`/`unadvertise` messages a client has not been sent yet; a
/// client this far behind is disconnected.
const CONTROL_QUEUE: usize = 256;

/// A frame waiting for a client's writer.
#[derive(Debug)]
pub struct Data {
    pub subscription: SubscriptionId,
    pub channel: ChannelId,
    pub log_ns: u64,
    pub payload: Bytes,
}

/// The server's counters, as `Server::stats` reports them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Clients connected now.
    pub clients: usize,
    /// Subscriptions open now, over all clients.
    pub subscriptions: usize,
    /// `publish` calls on an advertised channel.
    pub published: u64,
    /// Frames put in a subscriber's queue.
    pub queued: u64,
    /// Frames dropped because a subscriber's queue was full (a slow client).
    pub dropped: u64,
    /// Frames written to a client's socket.
    pub sent: u64,
}

struct Subscriber {
    client: ClientId,
    subscription: SubscriptionId,
    data: mpsc::Sender<Data>,
    dropped: Arc<AtomicU64>,
}

struct Entry {
    channel: Channel,
    subscribers: Vec<Subscriber>,
}

/// The hub's end of one connection; dropping it tells the connection to close.
struct Link {
    control: mpsc::Sender<String>,
    data: mpsc::Sender<Data>,
    dropped: Arc<AtomicU64>,
    _alive: watch::Sender<()>,
}

/// The connection's end: what it sends and when to stop.
pub struct Connection {
    pub id: ClientId,
    /// Text messages to send (`advertise`, `unadvertise`), in order.
    pub control: mpsc::Receiver<String>,
    /// Frames of its subscriptions.
    pub data: mpsc::Receiver<Data>,
    /// Changes (with an error) when the hub lets the connection go.
    pub stop: watch::Receiver<()>,
    /// Frames dropped for this client so far.
    pub dropped: Arc<AtomicU64>,
}

pub struct Hub {
    queue: usize,
    channels: RwLock<BTreeMap<ChannelId, Entry>>,
    clients: Mutex<HashMap<ClientId, Link>>,
    closed: AtomicBool,
    /// Connection tasks still running (`connect` to the end of `disconnect`).
    live: AtomicUsize,
    next_channel: AtomicU64,
    next_client: AtomicU64,
    published: AtomicU64,
    queued: AtomicU64,
    dropped: AtomicU64,
    sent: AtomicU64,
}

impl Hub {
    /// A hub whose clients each queue at most `queue` frames.
    pub fn new(queue: usize) -> Self {
        Hub {
            queue: queue.max(1),
            channels: RwLock::default(),
            clients: Mutex::default(),
            closed: AtomicBool::new(false),
            live: AtomicUsize::new(0),
            next_channel: AtomicU64::new(1),
            next_client: AtomicU64::new(1),
            published: AtomicU64::new(0),
            queued: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            sent: AtomicU64::new(0),
        }
    }

    fn channels_read(&self) -> std::sync::RwLockReadGuard<'_, BTreeMap<ChannelId, Entry>> {
        self.channels.read().unwrap_or_else(|e| e.into_inner())
    }

    fn channels_write(&self) -> std::sync::RwLockWriteGuard<'_, BTreeMap<ChannelId, Entry>> {
        self.channels.write().unwrap_or_else(|e| e.into_inner())
    }

    fn clients(&self) -> std::sync::MutexGuard<'_, HashMap<ClientId, Link>> {
        self.clients.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Sends `text` to every client; one whose control queue is full is let go.
    fn broadcast(&self, channels: &mut BTreeMap<ChannelId, Entry>, text: &str) {
        let mut clients = self.clients();
        let behind: Vec<ClientId> = clients
            .iter()
            .filter(|(_, link)| link.control.try_send(text.to_owned()).is_err())
            .map(|(id, _)| *id)
            .collect();
        for id in behind {
            tracing::warn!(
                client = id,
                "foxglove: client too far behind, disconnecting it"
            );
            clients.remove(&id);
            for entry in channels.values_mut() {
                entry.subscribers.retain(|s| s.client != id);
            }
        }
    }

    /// Adds a channel (its `id` is chosen here) and tells every client.
    pub fn advertise(&self, mut channel: Channel) -> ChannelId {
        let id = self.next_channel.fetch_add(1, Ordering::Relaxed) as ChannelId;
        channel.id = id;
        let mut channels = self.channels_write();
        let text = protocol::advertise([&channel]);
        channels.insert(
            id,
            Entry {
                channel,
                subscribers: Vec::new(),
            },
        );
        self.broadcast(&mut channels, &text);
        id
    }

    /// Removes a channel and its subscriptions and tells every client; false if
    /// there was no such channel.
    pub fn unadvertise(&self, id: ChannelId) -> bool {
        let mut channels = self.channels_write();
        if channels.remove(&id).is_none() {
            return false;
        }
        self.broadcast(&mut channels, &protocol::unadvertise(&[id]));
        true
    }

    /// A new connection, its queue primed with the `advertise` of every channel;
    /// `None` once the hub is closed.
    pub fn connect(&self) -> Option<Connection> {
        let channels = self.channels_read();
        let mut clients = self.clients();
        if self.closed.load(Ordering::Acquire) {
            return None;
        }
        let id = self.next_client.fetch_add(1, Ordering::Relaxed);
        let (control_tx, control) = mpsc::channel(CONTROL_QUEUE);
        let (data_tx, data) = mpsc::channel(self.queue);
        let (alive, stop) = watch::channel(());
        if !channels.is_empty() {
            let text = protocol::advertise(channels.values().map(|e| &e.channel));
            // A fresh queue has room for one message.
            let _ = control_tx.try_send(text);
        }
        let dropped = Arc::new(AtomicU64::new(0));
        let link = Link {
            control: control_tx,
            data: data_tx,
            dropped: dropped.clone(),
            _alive: alive,
        };
        clients.insert(id, link);
        self.live.fetch_add(1, Ordering::AcqRel);
        Some(Connection {
            id,
            control,
            data,
            stop,
            dropped,
        })
    }

    /// Forgets a connection and its subscriptions.
    pub fn disconnect(&self, client: ClientId) {
        let mut channels = self.channels_write();
        for entry in channels.values_mut() {
            entry.subscribers.retain(|s| s.client != client);
        }
        self.clients().remove(&client);
        self.live.fetch_sub(1, Ordering::AcqRel);
    }

    /// Connections not yet disconnected.
    pub fn live(&self) -> usize {
        self.live.load(Ordering::Acquire)
    }

    /// Subscribes `client` to `channel` as `subscription`; the reason when refused.
    pub fn subscribe(
        &self,
        client: ClientId,
        subscription: SubscriptionId,
        channel: ChannelId,
    ) -> Result<(), String> {
        let mut channels = self.channels_write();
        let Some(entry) = channels.get_mut(&channel) else {
            return Err(format!("subscribe: no channel {channel}"));
        };
        let clients = self.clients();
        let Some(link) = clients.get(&client) else {
            return Err("subscribe: connection is closing".into());
        };
        entry.subscribers.push(Subscriber {
            client,
            subscription,
            data: link.data.clone(),
            dropped: link.dropped.clone(),
        });
        Ok(())
    }

    /// Ends one subscription of `client` (on `channel`, if it still exists).
    pub fn unsubscribe(&self, client: ClientId, subscription: SubscriptionId, channel: ChannelId) {
        if let Some(entry) = self.channels_write().get_mut(&channel) {
            entry
                .subscribers
                .retain(|s| !(s.client == client && s.subscription == subscription));
        }
    }

    /// Hands one message to every subscriber of `channel` without waiting: a full
    /// queue drops it (counted). An unknown channel is ignored.
    pub fn publish(&self, channel: ChannelId, log_ns: u64, payload: &[u8]) {
        let channels = self.channels_read();
        let Some(entry) = channels.get(&channel) else {
            return;
        };
        self.published.fetch_add(1, Ordering::Relaxed);
        if entry.subscribers.is_empty() {
            return;
        }
        let payload = Bytes::copy_from_slice(payload);
        for s in &entry.subscribers {
            let data = Data {
                subscription: s.subscription,
                channel,
                log_ns,
                payload: payload.clone(),
            };
            match s.data.try_send(data) {
                Ok(()) => {
                    self.queued.fetch_add(1, Ordering::Relaxed);
                }
                Err(mpsc::error::TrySendError::Full(_)) => {
                    s.dropped.fetch_add(1, Ordering::Relaxed);
                    self.dropped.fetch_add(1, Ordering::Relaxed);
                }
                // The connection is going away; its subscriptions go with it.
                Err(mpsc::error::TrySendError::Closed(_)) => {}
            }
        }
    }

    /// Counts a frame written to a socket.
    pub fn count_sent(&self) {
        self.sent.fetch_add(1, Ordering::Relaxed);
    }

    /// Refuses new connections and lets every connection go.
    pub fn close(&self) {
        let mut channels = self.channels_write();
        self.closed.store(true, Ordering::Release);
        for entry in channels.values_mut() {
            entry.subscribers.clear();
        }
        self.clients().clear();
    }

    pub fn stats(&self) -> Stats {
        let subscriptions = self
            .channels_read()
            .values()
            .map(|e| e.subscribers.len())
            .sum();
        Stats {
            clients: self.clients().len(),
            subscriptions,
            published: self.published.load(Ordering::Relaxed),
            queued: self.queued.load(Ordering::Relaxed),
            dropped: self.dropped.load(Ordering::Relaxed),
            sent: self.sent.load(Ordering::Relaxed),
        }
    }
}
