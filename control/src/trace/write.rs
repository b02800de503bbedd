//! Recording traces in bounded memory: rows go to disk as they are made (every
//! `every`-th instant, and always the final state), and only a decimated copy of at
//! most about [`FIGURE_ROWS`] rows per agent stays in memory for the figures.
//!
//! Why this exists: a 10⁶-step run kept in memory costs gigabytes; streamed, its
//! memory does not grow with its length. The CSV is written here by hand (numbers and
//! plain column names only, so no field ever needs quoting): the agent process links
//! no CSV library. Reading traces back is the reports' business (`report::traces`).

use std::io::Write;

use super::meta::TraceMeta;
use super::series::AgentTrace;
use crate::law::Agent;

/// Why a trace could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing the trace: {0}")]
pub struct TraceError(#[from] std::io::Error);

/// Comma-separated rows, `\n`-terminated, as the `csv` crate writes plain fields.
struct Csv<W: Write> {
    w: std::io::BufWriter<W>,
}

impl<W: Write> Csv<W> {
    fn new(w: W) -> Csv<W> {
        Csv {
            w: std::io::BufWriter::new(w),
        }
    }

    fn write_record(&mut self, fields: &[String]) -> Result<(), TraceError> {
        for (i, f) in fields.iter().enumerate() {
            if i > 0 {
                self.w.write_all(b",")?;
            }
            self.w.write_all(f.as_bytes())?;
        }
        self.w.write_all(b"\n")?;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), TraceError> {
        self.w.flush()?;
        Ok(())
    }
}

/// Rows per agent kept in memory for the figures (at most about this many).
pub const FIGURE_ROWS: u64 = 4000;

/// The stride that keeps at most about [`FIGURE_ROWS`] of `steps + 1` rows.
fn figure_stride(steps: u64) -> u64 {
    (steps + 1).div_ceil(FIGURE_ROWS).max(1)
}

/// The in-memory, decimated trace of one agent, for the figures.
#[derive(Debug, Clone)]
pub struct Recorder {
    keep: u64,
    trace: AgentTrace,
    pending: bool,
}

impl Recorder {
    /// For a run of `steps` instants (rows 0..=steps).
    pub fn new(meta: &TraceMeta, steps: u64) -> Recorder {
        Recorder {
            keep: figure_stride(steps),
            trace: AgentTrace::new(meta),
            pending: false,
        }
    }

    /// The agent at instant k (before its Euler step) and whether it broadcast at k;
    /// `last` marks the final row (the state after the last instant).
    pub fn record(&mut self, k: u64, agent: &Agent, event: bool, last: bool) {
        self.pending |= event;
        if last || k.is_multiple_of(self.keep) {
            self.trace.record(k, agent, self.pending);
            self.pending = false;
        }
    }

    pub fn into_trace(self) -> AgentTrace {
        self.trace
    }
}

/// Instants written to disk: every `every`-th, and always the final row.
fn written(k: u64, every: u64, last: bool) -> bool {
    last || k.is_multiple_of(every.max(1))
}

/// One agent's CSV, written row by row (`trace/agent-<id>.csv`).
pub struct AgentCsv<W: Write> {
    wr: Csv<W>,
    meta: TraceMeta,
    every: u64,
    events: u64,
    row: Vec<String>,
}

impl<W: Write> AgentCsv<W> {
    /// Writes the header; rows follow with [`AgentCsv::record`].
    pub fn new(meta: TraceMeta, every: u64, w: W) -> Result<AgentCsv<W>, TraceError> {
        let mut wr = Csv::new(w);
        let mut header = vec!["k".to_owned(), "t".to_owned()];
        header.extend(meta.columns(""));
        wr.write_record(&header)?;
        Ok(AgentCsv {
            wr,
            meta,
            every: every.max(1),
            events: 0,
            row: Vec::new(),
        })
    }

    /// As [`Recorder::record`].
    pub fn record(
        &mut self,
        k: u64,
        agent: &Agent,
        event: bool,
        last: bool,
    ) -> Result<(), TraceError> {
        self.events += u64::from(event);
        if !written(k, self.every, last) {
            return Ok(());
        }
        self.row.clear();
        self.row.push(k.to_string());
        self.row.push((k as f64 * self.meta.dt).to_string());
        self.meta.row_of(agent, self.events, &mut self.row);
        self.events = 0;
        self.wr.write_record(&self.row)?;
        Ok(())
    }

    /// Hands the rows written so far to the writer's sink (an agent's trace then
    /// survives a SIGKILL up to its last row).
    pub fn flush(&mut self) -> Result<(), TraceError> {
        self.wr.flush()
    }

    pub fn finish(mut self) -> Result<(), TraceError> {
        self.wr.flush()
    }
}

/// The whole swarm's `trace.csv`, written row by row by the in-process reference.
pub struct SwarmCsv<W: Write> {
    wr: Csv<W>,
    metas: Vec<TraceMeta>,
    dt: f64,
    every: u64,
    events: Vec<u64>,
    row: Vec<String>,
}

impl<W: Write> SwarmCsv<W> {
    pub fn new(metas: Vec<TraceMeta>, dt: f64, every: u64, w: W) -> Result<Self, TraceError> {
        let mut wr = Csv::new(w);
        let mut header = vec!["k".to_owned(), "t".to_owned()];
        for m in &metas {
            header.extend(m.columns(&format!("a{}.", m.id)));
        }
        wr.write_record(&header)?;
        Ok(SwarmCsv {
            events: vec![0; metas.len()],
            wr,
            metas,
            dt,
            every: every.max(1),
            row: Vec::new(),
        })
    }

    /// Every agent at instant k; `events[i]` whether agent i broadcast at k.
    pub fn record<'a>(
        &mut self,
        k: u64,
        agents: impl Iterator<Item = &'a Agent>,
        events: &[bool],
        last: bool,
    ) -> Result<(), TraceError> {
        for (c, &e) in self.events.iter_mut().zip(events) {
            *c += u64::from(e);
        }
        if !written(k, self.every, last) {
            return Ok(());
        }
        self.row.clear();
        self.row.push(k.to_string());
        self.row.push((k as f64 * self.dt).to_string());
        for ((meta, agent), c) in self.metas.iter().zip(agents).zip(self.events.iter_mut()) {
            meta.row_of(agent, *c, &mut self.row);
            *c = 0;
        }
        self.wr.write_record(&self.row)?;
        Ok(())
    }

    pub fn finish(mut self) -> Result<(), TraceError> {
        self.wr.flush()
    }
}
