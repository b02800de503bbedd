//! `run --record`: the live recording of one plan. The engine's inbox hands every
//! sample it counts to a [`Tap`] (its payload as received, the key, its send time),
//! which queues it without blocking the run; after the run, the decoded channels
//! and the state rows are written from the agents' traces ([`Live::finish`]).
//!
//! Why this exists: the tap must sit where the samples are counted (so that a
//! channel's messages are the report's `events_counted` plus the initial
//! broadcast), yet the engine should know nothing of MCAP; and the true states are
//! in the agents' traces, not on the wire. Only samples that passed the gate are
//! recorded: foreign, stale and malformed ones are counted in the report, not here.
//! The trace pass reads one row of every agent at a time: memory does not grow with
//! the run's length. Its messages come after the samples in the file (log times
//! interleave; readers order them by the chunk indexes).

use std::fs::File;
use std::io::{BufRead, BufReader, Lines};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use control::trace::AgentTrace;
use design::config::{Plan, Swarm};
use record::{RecordMeta, RecordStats, Recorder, Recording, StateRow};
use wire::keys::RunKeys;
use wire::{Mode, SampleMsg};

use super::files::instant_ns;
use super::frames::{Frames, Paced};
use super::in_process::clear;

/// The sample side of a live recording, for the inbox: cheap to clone, never blocks
/// for long (samples and events are queued losslessly; the queue is full only if
/// the disk stalls).
#[derive(Clone)]
pub struct Tap {
    rec: Recorder,
    /// Agent i + 1's sample key.
    keys: Arc<Vec<String>>,
    dt: f64,
    /// Real time: log time is the receive wall clock (else k·dt).
    wall: bool,
}

impl Tap {
    /// A sample the inbox counted (after the gate): `bytes` as received, `msg`
    /// decoded from them, `recv_ns` when it arrived (Unix ns).
    pub fn sample(&self, id: usize, bytes: &[u8], msg: &SampleMsg, recv_ns: u64) {
        let Some(key) = id.checked_sub(1).and_then(|i| self.keys.get(i)) else {
            return;
        };
        let log = if self.wall {
            recv_ns
        } else {
            instant_ns(msg.instant, self.dt, 1.0)
        };
        self.rec
            .sample(id as u32, key, bytes, log, msg.sent_unix_ns);
        if !msg.initial {
            self.rec
                .event(id as u32, msg.instant, msg.instant as f64 * self.dt, log);
        }
    }
}

/// A plan's live recording. Dropped without [`Live::finish`] (the run failed), it
/// still closes the file with the samples and events heard so far.
pub struct Live {
    recording: Option<Recording>,
    path: PathBuf,
    tap: Tap,
    mode: Mode,
}

impl Live {
    /// Creates `path` (the error names it) for a plan with the keys of `run_id`.
    pub fn create(
        path: &Path,
        swarm: &Swarm,
        meta: RecordMeta,
        run_id: &str,
        mode: Mode,
    ) -> Result<Live> {
        let recording = Recording::create(path, meta)?;
        let keys = RunKeys::new(run_id).map_err(anyhow::Error::msg)?;
        let tap = Tap {
            rec: recording.recorder(),
            keys: Arc::new((1..=swarm.n).map(|id| keys.sample(id)).collect()),
            dt: swarm.dt,
            wall: mode == Mode::Realtime,
        };
        Ok(Live {
            path: recording.path().to_path_buf(),
            recording: Some(recording),
            tap,
            mode,
        })
    }

    pub fn tap(&self) -> Tap {
        self.tap.clone()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// After the run: the targets, edges, positions and state rows from the traces
    /// in `dir/trace/` (written every `trace_every`-th instant; skipped, with a
    /// warning, when `traced` is false: a restarted agent's trace is in pieces), then
    /// the file closed. Real time lays row k at `start_ns` + k·dt/`speedup`.
    #[allow(clippy::too_many_arguments)]
    pub fn finish(
        mut self,
        dir: &Path,
        swarm: &Swarm,
        plan: &Plan,
        trace_every: u64,
        traced: bool,
        start_ns: u64,
        speedup: f64,
    ) -> Result<RecordStats> {
        let path = self.path.clone();
        let Some(recording) = self.recording.take() else {
            bail!("{}: finished twice", path.display());
        };
        if traced {
            let rec = recording.recorder();
            let (epoch, scale) = match self.mode {
                Mode::Lockstep => (0, 1.0),
                Mode::Realtime => (start_ns, 1.0 / speedup),
            };
            let mut out = Paced(&rec);
            let rows = plan.steps as u64 / trace_every.max(1) + 1;
            let mut frames = Frames::new(swarm, plan, rows);
            let mut traces = TraceRows::open(dir, swarm)?;
            let mut ahead = Vec::new();
            let mut held: Option<(u64, Vec<StateRow>)> = None;
            while let Some(k) = traces.next(&mut ahead)? {
                if let Some((k0, rows)) = held.take() {
                    let log = epoch + instant_ns(k0, swarm.dt, scale);
                    frames.row(&mut out, k0, log, &rows, false)?;
                }
                held = Some((k, std::mem::take(&mut ahead)));
            }
            if let Some((k, rows)) = held {
                let log = epoch + instant_ns(k, swarm.dt, scale);
                frames.row(&mut out, k, log, &rows, true)?;
            }
        } else {
            tracing::warn!(
                "{}: an agent was restarted: its trace is in pieces, so the recording has \
                 its samples and events but no positions or states",
                path.display()
            );
        }
        let stats = recording.finish()?;
        if stats.dropped > 0 {
            tracing::warn!(
                "{}: {} position or state messages dropped (the disk fell behind)",
                path.display(),
                stats.dropped
            );
        }
        Ok(stats)
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        if let Some(recording) = self.recording.take() {
            match recording.finish() {
                Ok(stats) => tracing::warn!(
                    "{}: the run did not finish; the recording holds the {} samples and \
                     events heard until then",
                    self.path.display(),
                    stats.total()
                ),
                Err(e) => tracing::warn!("{e}"),
            }
        }
    }
}

/// The agents' traces (`trace/agent-<id>.csv`), one row of every agent at a time.
struct TraceRows {
    files: Vec<(PathBuf, Lines<BufReader<File>>, usize)>,
    one: Vec<AgentTrace>,
    vals: Vec<f64>,
}

impl TraceRows {
    fn open(dir: &Path, swarm: &Swarm) -> Result<TraceRows> {
        let mut files = Vec::with_capacity(swarm.n);
        let mut one = Vec::with_capacity(swarm.n);
        for i in 0..swarm.n {
            let path = dir.join("trace").join(format!("agent-{}.csv", i + 1));
            let file = File::open(&path).with_context(|| format!("opening {}", path.display()))?;
            let mut lines = BufReader::new(file).lines();
            // The header.
            lines
                .next()
                .transpose()
                .with_context(|| format!("reading {}", path.display()))?;
            let meta = design::trace_meta(swarm, i);
            let width = 2 + meta.columns("").len();
            files.push((path, lines, width));
            one.push(AgentTrace::new(&meta));
        }
        Ok(TraceRows {
            files,
            one,
            vals: Vec::new(),
        })
    }

    /// The next row of every agent into `rows` (index i: agent i + 1); its instant,
    /// or `None` after the last.
    fn next(&mut self, rows: &mut Vec<StateRow>) -> Result<Option<u64>> {
        rows.clear();
        let mut k0 = None;
        for (i, (path, lines, width)) in self.files.iter_mut().enumerate() {
            let Some(line) = lines.next() else {
                if i == 0 {
                    return Ok(None);
                }
                bail!("{} ends before agent 1's trace", path.display());
            };
            let line = line.with_context(|| format!("reading {}", path.display()))?;
            self.vals.clear();
            for v in line.trim().split(',') {
                let x = v
                    .parse::<f64>()
                    .with_context(|| format!("{}: {v:?} is not a number", path.display()))?;
                self.vals.push(x);
            }
            if self.vals.len() != *width {
                bail!(
                    "{}: a row of {} columns, expected {width}",
                    path.display(),
                    self.vals.len()
                );
            }
            let k = self.vals[0] as u64;
            match k0 {
                None => k0 = Some(k),
                Some(k0) if k0 != k => bail!(
                    "{}: instant {k} where agent 1's trace has {k0}",
                    path.display()
                ),
                Some(_) => {}
            }
            let events = self.vals[*width - 1];
            let t = &mut self.one[i];
            clear(t);
            t.push_values(&self.vals, events > 0.0);
            let mut row = record::export::state_row(t, 0);
            row.events = events.max(0.0) as u64;
            rows.push(row);
        }
        Ok(k0)
    }
}
