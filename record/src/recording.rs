//! The live recording: a [`Recording`] owns the writer thread, a [`Recorder`] is the
//! cheap, cloneable handle the run's threads feed it through a bounded queue.
//!
//! Why this exists: a run must not wait on a disk. Producers only copy plain data
//! into the queue; the thread serializes, compresses and writes. Backpressure policy:
//! the queue holds at most [`RecordOptions::queue`] messages; the droppable messages
//! (positions and state rows, redrawn at the next frame anyway) are dropped and
//! counted once the bytes waiting in the queue reach [`RecordOptions::plot_bytes`]
//! or the queue is full; the lossless ones (raw samples, events, targets, edges)
//! are never dropped: when the queue is full their producer waits for room (counted
//! in `blocked`). With the defaults the queue is full only if the disk stalls.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::error::RecordError;
use crate::meta::{Point, RecordMeta, RecordStats, StateRow};
use crate::writer::Sink;

/// The queue's bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordOptions {
    /// Messages the queue holds at most (default 65 536).
    pub queue: usize,
    /// Bytes (estimated) waiting in the queue beyond which droppable messages are
    /// dropped (default 16 MiB).
    pub plot_bytes: usize,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            queue: 1 << 16,
            plot_bytes: 16 << 20,
        }
    }
}

enum Item {
    Sample {
        agent: u32,
        key: String,
        payload: Vec<u8>,
        log_ns: u64,
        publish_ns: u64,
    },
    Positions(u64, Vec<(u32, Point)>),
    Targets(u64, Vec<(u32, Point)>),
    Edges(u64, Vec<(u32, u32)>, Vec<(u32, Point)>),
    Event {
        agent: u32,
        k: u64,
        t: f64,
        log_ns: u64,
    },
    State(u32, u64, Box<StateRow>),
    Finish,
}

/// Counters shared by every handle and the writer thread.
#[derive(Default)]
struct Shared {
    pending_bytes: AtomicUsize,
    dropped: AtomicU64,
    blocked: AtomicU64,
}

/// The producer's handle: cheap to clone and to send to another thread. Its methods
/// never fail: a write error stops the writer, and [`Recording::finish`] reports it.
#[derive(Clone)]
pub struct Recorder {
    tx: SyncSender<(Item, usize)>,
    shared: Arc<Shared>,
    plot_bytes: usize,
}

/// Bytes of a message's own data plus a fixed overhead, for the queue's byte bound.
const OVERHEAD: usize = 64;

/// How long a lossless producer waits before it tries a full queue again, and the
/// writer an empty one before it blocks.
const WAIT: Duration = Duration::from_micros(200);

/// Tries a lossless producer makes by yielding its time slice before it sleeps.
const YIELDS: u32 = 4;

impl Recorder {
    fn lossless(&self, item: Item, bytes: usize) {
        self.shared
            .pending_bytes
            .fetch_add(bytes, Ordering::Relaxed);
        let mut item = match self.tx.try_send((item, bytes)) {
            Ok(()) => return,
            Err(TrySendError::Full(item)) => item,
            Err(TrySendError::Disconnected(_)) => return,
        };
        self.shared.blocked.fetch_add(1, Ordering::Relaxed);
        // Wait for room by polling (yielding, then sleeping), not in `send`: a blocked sender would be woken for
        // every slot the writer frees, and the two threads would spend their time
        // waking each other. The writer stops only after `Finish` or an error.
        for tries in 0u32.. {
            if tries < YIELDS {
                std::thread::yield_now();
            } else {
                std::thread::sleep(WAIT);
            }
            item = match self.tx.try_send(item) {
                Ok(()) | Err(TrySendError::Disconnected(_)) => return,
                Err(TrySendError::Full(item)) => item,
            };
        }
    }

    fn droppable(&self, item: Item, bytes: usize) {
        let pending = self.shared.pending_bytes.load(Ordering::Relaxed);
        if pending + bytes > self.plot_bytes {
            self.shared.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.shared
            .pending_bytes
            .fetch_add(bytes, Ordering::Relaxed);
        match self.tx.try_send((item, bytes)) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.shared
                    .pending_bytes
                    .fetch_sub(bytes, Ordering::Relaxed);
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// A sample's payload exactly as published on `key` (lossless). `log_ns`: run
    /// time; `publish_ns`: when the sample was sent.
    pub fn sample(&self, agent: u32, key: &str, payload: &[u8], log_ns: u64, publish_ns: u64) {
        let bytes = payload.len() + key.len() + OVERHEAD;
        let item = Item::Sample {
            agent,
            key: key.to_owned(),
            payload: payload.to_vec(),
            log_ns,
            publish_ns,
        };
        self.lossless(item, bytes);
    }

    /// Every agent's position in the swarm's frame (droppable).
    pub fn positions(&self, log_ns: u64, points: &[(u32, Point)]) {
        let bytes = points.len() * 32 + OVERHEAD;
        self.droppable(Item::Positions(log_ns, points.to_vec()), bytes);
    }

    /// The target formation in force (lossless; send it on a change of targets).
    pub fn targets(&self, log_ns: u64, points: &[(u32, Point)]) {
        let bytes = points.len() * 32 + OVERHEAD;
        self.lossless(Item::Targets(log_ns, points.to_vec()), bytes);
    }

    /// The graph's edges (1-based ids) drawn between the points `at` (lossless; send
    /// it once, or when it changes, or with the positions at a low rate).
    pub fn edges(&self, log_ns: u64, edges: &[(u32, u32)], at: &[(u32, Point)]) {
        let bytes = edges.len() * 8 + at.len() * 32 + OVERHEAD;
        self.lossless(Item::Edges(log_ns, edges.to_vec(), at.to_vec()), bytes);
    }

    /// Agent `agent`'s event at instant `k`, time `t` s (lossless).
    pub fn event(&self, agent: u32, k: u64, t: f64, log_ns: u64) {
        self.lossless(
            Item::Event {
                agent,
                k,
                t,
                log_ns,
            },
            OVERHEAD,
        );
    }

    /// Agent `agent`'s state row (droppable).
    pub fn state(&self, agent: u32, log_ns: u64, row: &StateRow) {
        let bytes = (row.p.len() + row.z.len() + row.y.len() + 2 * row.named.len()) * 8 + OVERHEAD;
        self.droppable(Item::State(agent, log_ns, Box::new(row.clone())), bytes);
    }

    /// Droppable messages dropped so far.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// Bytes (estimated) waiting in the queue now.
    pub fn pending_bytes(&self) -> usize {
        self.shared.pending_bytes.load(Ordering::Relaxed)
    }
}

/// A recording being written: the file, its writer thread and a handle to feed it.
pub struct Recording {
    path: PathBuf,
    handle: Recorder,
    thread: JoinHandle<Result<RecordStats, RecordError>>,
}

impl Recording {
    /// Creates `path` (an error names it if it cannot be written) with the default
    /// queue bounds and starts the writer thread.
    pub fn create(path: impl AsRef<Path>, meta: RecordMeta) -> Result<Recording, RecordError> {
        Recording::with_options(path, meta, RecordOptions::default())
    }

    /// As [`Recording::create`], with the queue's bounds.
    pub fn with_options(
        path: impl AsRef<Path>,
        meta: RecordMeta,
        options: RecordOptions,
    ) -> Result<Recording, RecordError> {
        let path = path.as_ref().to_owned();
        let sink = Sink::create(&path, meta)?;
        let (tx, rx) = sync_channel(options.queue.max(1));
        let shared = Arc::new(Shared::default());
        let handle = Recorder {
            tx,
            shared: Arc::clone(&shared),
            plot_bytes: options.plot_bytes,
        };
        let thread = std::thread::Builder::new()
            .name("mcap-writer".to_owned())
            .spawn(move || run(sink, &rx, &shared))
            .map_err(|source| RecordError::Io {
                path: path.clone(),
                source,
            })?;
        Ok(Recording {
            path,
            handle,
            thread,
        })
    }

    /// A handle for a producer thread.
    pub fn recorder(&self) -> Recorder {
        self.handle.clone()
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes what the queue still holds, the summary section, and closes the file.
    /// Messages sent through other handles after this are ignored.
    pub fn finish(self) -> Result<RecordStats, RecordError> {
        self.handle.lossless(Item::Finish, 0);
        drop(self.handle);
        match self.thread.join() {
            Ok(result) => result,
            Err(_) => Err(RecordError::WriterGone { path: self.path }),
        }
    }
}

impl std::ops::Deref for Recording {
    type Target = Recorder;
    fn deref(&self) -> &Recorder {
        &self.handle
    }
}

/// The writer thread: until `Finish`, each message into the file; after an error,
/// the queue is still drained (its producers must never wait for nothing) and the
/// first error returned.
fn run(
    mut sink: Sink,
    rx: &Receiver<(Item, usize)>,
    shared: &Shared,
) -> Result<RecordStats, RecordError> {
    let mut failed: Option<RecordError> = None;
    while let Some((item, bytes)) = next(rx) {
        shared.pending_bytes.fetch_sub(bytes, Ordering::Relaxed);
        if matches!(item, Item::Finish) {
            break;
        }
        if failed.is_some() {
            continue;
        }
        if let Err(e) = write(&mut sink, item) {
            failed = Some(e);
        }
    }
    if let Some(e) = failed {
        return Err(e);
    }
    sink.finish(
        shared.dropped.load(Ordering::Relaxed),
        shared.blocked.load(Ordering::Relaxed),
    )
}

/// The next message, or `None` once every handle is gone. On an empty queue the
/// writer first sleeps a little, then blocks: one wake-up per burst of messages
/// rather than one per message.
fn next(rx: &Receiver<(Item, usize)>) -> Option<(Item, usize)> {
    match rx.try_recv() {
        Ok(m) => return Some(m),
        Err(TryRecvError::Disconnected) => return None,
        Err(TryRecvError::Empty) => {}
    }
    std::thread::sleep(WAIT);
    rx.recv().ok()
}

fn write(sink: &mut Sink, item: Item) -> Result<(), RecordError> {
    match item {
        Item::Sample {
            agent,
            key,
            payload,
            log_ns,
            publish_ns,
        } => sink.sample(agent, &key, &payload, log_ns, publish_ns),
        Item::Positions(log_ns, points) => sink.positions(log_ns, &points),
        Item::Targets(log_ns, points) => sink.targets(log_ns, &points),
        Item::Edges(log_ns, edges, at) => sink.edges(log_ns, &edges, &at),
        Item::Event {
            agent,
            k,
            t,
            log_ns,
        } => sink.event(agent, k, t, log_ns),
        Item::State(agent, log_ns, row) => sink.state(agent, log_ns, &row),
        Item::Finish => Ok(()),
    }
}
