//! The decoded channels of a recording written from one row of states at a time:
//! the targets in force (at the first row of every segment), the graph's edges and
//! every agent's position (every `frame_every`-th row and the last), every agent's
//! state row (every row), and the events if the caller has them.
//!
//! Why this exists: `simulate` writes these from the reference as it runs, `run`
//! from the agents' traces after the run; both go through [`Out`], over the
//! synchronous [`record::Sink`] or the live [`record::Recorder`] ([`Paced`]: never a
//! dropped row).

use std::time::Duration;

use design::config::{Plan, Swarm};
use record::{Point, RecordError, Recorder, Sink, StateRow};

/// Scene frames at most (positions and edges), whatever the run's length.
pub const MAX_FRAMES: u64 = 20_000;

/// Where a recording's messages go.
pub trait Out {
    fn sample(
        &mut self,
        agent: u32,
        key: &str,
        payload: &[u8],
        log_ns: u64,
        publish_ns: u64,
    ) -> Result<(), RecordError>;
    fn positions(&mut self, log_ns: u64, points: &[(u32, Point)]) -> Result<(), RecordError>;
    fn targets(&mut self, log_ns: u64, points: &[(u32, Point)]) -> Result<(), RecordError>;
    fn edges(
        &mut self,
        log_ns: u64,
        edges: &[(u32, u32)],
        at: &[(u32, Point)],
    ) -> Result<(), RecordError>;
    fn event(&mut self, agent: u32, k: u64, t: f64, log_ns: u64) -> Result<(), RecordError>;
    fn state(&mut self, agent: u32, log_ns: u64, row: &StateRow) -> Result<(), RecordError>;
}

impl Out for Sink {
    fn sample(&mut self, a: u32, key: &str, p: &[u8], l: u64, pb: u64) -> Result<(), RecordError> {
        Sink::sample(self, a, key, p, l, pb)
    }
    fn positions(&mut self, l: u64, p: &[(u32, Point)]) -> Result<(), RecordError> {
        Sink::positions(self, l, p)
    }
    fn targets(&mut self, l: u64, p: &[(u32, Point)]) -> Result<(), RecordError> {
        Sink::targets(self, l, p)
    }
    fn edges(&mut self, l: u64, e: &[(u32, u32)], at: &[(u32, Point)]) -> Result<(), RecordError> {
        Sink::edges(self, l, e, at)
    }
    fn event(&mut self, a: u32, k: u64, t: f64, l: u64) -> Result<(), RecordError> {
        Sink::event(self, a, k, t, l)
    }
    fn state(&mut self, a: u32, l: u64, r: &StateRow) -> Result<(), RecordError> {
        Sink::state(self, a, l, r)
    }
}

/// The live recorder written to after the run: before every droppable message it
/// waits until the writer has room, so that nothing is dropped (the run is over;
/// nobody else is feeding it).
pub struct Paced<'a>(pub &'a Recorder);

/// Bytes waiting in the recorder's queue beyond which [`Paced`] waits (well below
/// the queue's own bound for droppable messages).
const PACE_BYTES: usize = 2 << 20;

impl Paced<'_> {
    fn room(&self) {
        while self.0.pending_bytes() > PACE_BYTES {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

impl Out for Paced<'_> {
    fn sample(&mut self, a: u32, key: &str, p: &[u8], l: u64, pb: u64) -> Result<(), RecordError> {
        self.0.sample(a, key, p, l, pb);
        Ok(())
    }
    fn positions(&mut self, l: u64, p: &[(u32, Point)]) -> Result<(), RecordError> {
        self.room();
        self.0.positions(l, p);
        Ok(())
    }
    fn targets(&mut self, l: u64, p: &[(u32, Point)]) -> Result<(), RecordError> {
        self.0.targets(l, p);
        Ok(())
    }
    fn edges(&mut self, l: u64, e: &[(u32, u32)], at: &[(u32, Point)]) -> Result<(), RecordError> {
        self.0.edges(l, e, at);
        Ok(())
    }
    fn event(&mut self, a: u32, k: u64, t: f64, l: u64) -> Result<(), RecordError> {
        self.0.event(a, k, t, l);
        Ok(())
    }
    fn state(&mut self, a: u32, l: u64, r: &StateRow) -> Result<(), RecordError> {
        self.room();
        self.0.state(a, l, r);
        Ok(())
    }
}

/// The scene and the state rows of one plan, row by row.
pub struct Frames<'a> {
    swarm: &'a Swarm,
    plan: &'a Plan,
    edges: Vec<(u32, u32)>,
    /// The segment whose targets were last written.
    shown: Option<usize>,
    frame_every: u64,
    rows: u64,
    points: Vec<(u32, Point)>,
}

impl<'a> Frames<'a> {
    /// For about `rows` rows (the scene every `rows / MAX_FRAMES`-th of them).
    pub fn new(swarm: &'a Swarm, plan: &'a Plan, rows: u64) -> Frames<'a> {
        Frames {
            swarm,
            plan,
            edges: swarm
                .edges
                .iter()
                .map(|&(i, j)| (i as u32 + 1, j as u32 + 1))
                .collect(),
            shown: None,
            frame_every: rows.div_ceil(MAX_FRAMES).max(1),
            rows: 0,
            points: Vec::with_capacity(swarm.n),
        }
    }

    /// One row: every agent's state at instant `k` (index i: agent i + 1), written
    /// at `log_ns`; `last`: the run's final row (always framed).
    pub fn row(
        &mut self,
        out: &mut impl Out,
        k: u64,
        log_ns: u64,
        rows: &[StateRow],
        last: bool,
    ) -> Result<(), RecordError> {
        let swarm = self.swarm;
        let seg = self
            .plan
            .segments
            .iter()
            .rposition(|s| s.start_step as u64 <= k)
            .unwrap_or(0);
        if self.shown != Some(seg) {
            self.shown = Some(seg);
            if let Some(s) = self
                .plan
                .segments
                .get(seg)
                .and_then(|s| swarm.scenarios.get(s.scenario))
            {
                let targets: Vec<(u32, Point)> = s
                    .targets
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (i as u32 + 1, record::export::position(swarm, t.as_slice())))
                    .collect();
                out.targets(log_ns, &targets)?;
            }
        }
        for (i, row) in rows.iter().enumerate() {
            out.state(i as u32 + 1, log_ns, row)?;
        }
        if self.rows.is_multiple_of(self.frame_every) || last {
            self.points.clear();
            self.points.extend(
                rows.iter()
                    .enumerate()
                    .map(|(i, r)| (i as u32 + 1, record::export::position(swarm, &r.p))),
            );
            out.positions(log_ns, &self.points)?;
            out.edges(log_ns, &self.edges, &self.points)?;
        }
        self.rows += 1;
        Ok(())
    }
}
