//! Per-step traces: what every agent's states were at every instant.
//!
//! One [`AgentTrace`] per agent, recorded by whoever runs that agent (the simulator
//! for all of them, an agent process for itself), written as CSV and read back for
//! the figures. Columns of an agent's CSV: `k, t, p0..p{d-1}, z0.., y0.., gamma |
//! varphi, phi, d, [theta, speed,] event`; `z` only in the output-based scheme, `y`
//! only for followers, `theta` and `speed` (heading θ and speed v̄) only on the
//! unicycle plant; `event` is the number of events since the previous row (0 or 1 when
//! every instant is recorded). The swarm CSV puts every agent's columns side by
//! side, prefixed `a<id>.`.
//!
//! Long runs stream their rows to disk (`trace/record.rs`) and keep only a
//! decimated copy in memory for the figures, so memory does not grow with the run.

mod record;

use std::io::Read;

use crate::config::{Role, Scheme, Swarm};
use crate::control::Agent;
use crate::plant::PlantModel;
use crate::slice::AgentSlice;

pub use record::{merge_agent_csvs, AgentCsv, Recorder, SwarmCsv, FIGURE_ROWS};

/// Who a trace belongs to and the shape of its rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceMeta {
    /// 1-based id.
    pub id: usize,
    pub role: Role,
    pub scheme: Scheme,
    pub d: usize,
    pub m: usize,
    pub dt: f64,
    /// The unicycle plant: heading and speed columns.
    pub vehicle: bool,
}

impl TraceMeta {
    pub fn of_swarm(swarm: &Swarm, index: usize) -> TraceMeta {
        TraceMeta {
            id: index + 1,
            role: swarm.roles[index],
            scheme: swarm.scheme,
            d: swarm.system.dim(),
            m: swarm.system.inputs(),
            dt: swarm.dt,
            vehicle: swarm.plant != PlantModel::Linear,
        }
    }

    pub fn of_slice(slice: &AgentSlice) -> TraceMeta {
        TraceMeta {
            id: slice.id as usize,
            role: slice.role,
            scheme: slice.scheme,
            d: slice.dim(),
            m: slice.inputs(),
            dt: slice.dt,
            vehicle: slice.plant != PlantModel::Linear,
        }
    }

    fn adaptive_width(&self) -> usize {
        match self.role {
            Role::Leader => 1,
            Role::Follower => 3,
        }
    }

    /// Names of the value columns (without `k`, `t`).
    pub fn columns(&self, prefix: &str) -> Vec<String> {
        let mut c: Vec<String> = (0..self.d).map(|j| format!("{prefix}p{j}")).collect();
        if self.scheme == Scheme::Output {
            c.extend((0..self.d).map(|j| format!("{prefix}z{j}")));
        }
        if self.role == Role::Follower {
            c.extend((0..self.m).map(|j| format!("{prefix}y{j}")));
            c.extend(
                ["varphi", "phi", "d"]
                    .iter()
                    .map(|n| format!("{prefix}{n}")),
            );
        } else {
            c.push(format!("{prefix}gamma"));
        }
        if self.vehicle {
            c.push(format!("{prefix}theta"));
            c.push(format!("{prefix}speed"));
        }
        c.push(format!("{prefix}event"));
        c
    }

    /// The value columns of `agent` now, with `events` in the last one.
    pub fn row_of(&self, agent: &Agent, events: u64, out: &mut Vec<String>) {
        out.extend(agent.p().iter().map(|x| x.to_string()));
        if self.scheme == Scheme::Output {
            out.extend(agent.z().iter().map(|x| x.to_string()));
        }
        if let Some(y) = agent.y() {
            out.extend(y.iter().map(|x| x.to_string()));
        }
        let a = agent.adaptive();
        match self.role {
            Role::Leader => out.push(a.gamma.unwrap_or(f64::NAN).to_string()),
            Role::Follower => {
                for x in [a.varphi, a.phi, a.d] {
                    out.push(x.unwrap_or(f64::NAN).to_string());
                }
            }
        }
        if self.vehicle {
            let (h, v) = vehicle_of(agent);
            out.push(h.to_string());
            out.push(v.to_string());
        }
        out.push(events.to_string());
    }
}

/// θ and v̄ of a unicycle agent (NaN for a linear plant).
fn vehicle_of(agent: &Agent) -> (f64, f64) {
    agent
        .vehicle()
        .map_or((f64::NAN, f64::NAN), |v| (v.heading, v.speed))
}

#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("trace CSV: {0}")]
    Csv(#[from] csv::Error),
    #[error("trace CSV: {0}")]
    Format(String),
}

/// The recorded history of one agent. Row r holds the values at instant `ks[r]` (the
/// state before that instant's Euler step; the last row is the final state, at
/// instant N). Every instant is a row unless the trace was decimated.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentTrace {
    pub id: usize,
    pub role: Role,
    pub scheme: Scheme,
    pub d: usize,
    pub m: usize,
    pub dt: f64,
    /// The instant of every row.
    pub ks: Vec<u64>,
    /// steps × d, row-major.
    pub p: Vec<f64>,
    /// steps × d (output-based scheme), else empty.
    pub z: Vec<f64>,
    /// steps × m (followers), else empty.
    pub y: Vec<f64>,
    /// Leaders: γ. Followers: φ, ϕ, d (steps × 3).
    pub adaptive: Vec<f64>,
    /// Unicycle plant: θ, v̄ (steps × 2), else empty.
    pub vehicle: Vec<f64>,
    /// Whether the agent broadcast an event at that instant (decimated: since the
    /// previous row).
    pub event: Vec<bool>,
    /// Whether `vehicle` is recorded (the unicycle plant).
    pub has_vehicle: bool,
}

impl AgentTrace {
    pub fn new(meta: &TraceMeta) -> AgentTrace {
        AgentTrace {
            id: meta.id,
            role: meta.role,
            scheme: meta.scheme,
            d: meta.d,
            m: meta.m,
            dt: meta.dt,
            ks: Vec::new(),
            p: Vec::new(),
            z: Vec::new(),
            y: Vec::new(),
            adaptive: Vec::new(),
            vehicle: Vec::new(),
            event: Vec::new(),
            has_vehicle: meta.vehicle,
        }
    }

    pub fn meta(&self) -> TraceMeta {
        TraceMeta {
            id: self.id,
            role: self.role,
            scheme: self.scheme,
            d: self.d,
            m: self.m,
            dt: self.dt,
            vehicle: self.has_vehicle,
        }
    }

    /// Number of recorded instants.
    pub fn len(&self) -> usize {
        self.event.len()
    }

    pub fn is_empty(&self) -> bool {
        self.event.is_empty()
    }

    fn adaptive_width(&self) -> usize {
        match self.role {
            Role::Leader => 1,
            Role::Follower => 3,
        }
    }

    /// Records the agent's values at instant `k`.
    pub fn record(&mut self, k: u64, agent: &Agent, event: bool) {
        self.ks.push(k);
        self.p.extend(agent.p().iter());
        if self.scheme == Scheme::Output {
            self.z.extend(agent.z().iter());
        }
        if let Some(y) = agent.y() {
            self.y.extend(y.iter());
        }
        let a = agent.adaptive();
        match self.role {
            Role::Leader => self.adaptive.push(a.gamma.unwrap_or(f64::NAN)),
            Role::Follower => {
                self.adaptive.push(a.varphi.unwrap_or(f64::NAN));
                self.adaptive.push(a.phi.unwrap_or(f64::NAN));
                self.adaptive.push(a.d.unwrap_or(f64::NAN));
            }
        }
        if self.has_vehicle {
            let (h, v) = vehicle_of(agent);
            self.vehicle.extend([h, v]);
        }
        self.event.push(event);
    }

    pub fn p_at(&self, r: usize) -> &[f64] {
        &self.p[r * self.d..(r + 1) * self.d]
    }

    pub fn z_at(&self, r: usize) -> Option<&[f64]> {
        (!self.z.is_empty()).then(|| &self.z[r * self.d..(r + 1) * self.d])
    }

    pub fn y_at(&self, r: usize) -> Option<&[f64]> {
        (!self.y.is_empty()).then(|| &self.y[r * self.m..(r + 1) * self.m])
    }

    /// (θ, v̄) of row r on the unicycle plant.
    pub fn vehicle_at(&self, r: usize) -> Option<&[f64]> {
        self.vehicle.get(2 * r..2 * r + 2)
    }

    pub fn adaptive_at(&self, r: usize) -> &[f64] {
        let w = self.adaptive_width();
        &self.adaptive[r * w..(r + 1) * w]
    }

    /// Names of this agent's value columns (without `k`, `t`).
    pub fn columns(&self, prefix: &str) -> Vec<String> {
        self.meta().columns(prefix)
    }

    /// Reads an agent CSV (as written by [`AgentCsv`]),
    /// keeping every `keep_every`-th row and the last one; the event flag of a kept
    /// row says whether any event happened since the previous kept row.
    pub fn read_csv<R: Read>(
        meta: &TraceMeta,
        keep_every: usize,
        r: R,
    ) -> Result<AgentTrace, TraceError> {
        let keep_every = keep_every.max(1);
        let mut t = AgentTrace::new(meta);
        let mut rd = csv::Reader::from_reader(r);
        let expected = 2 + meta.columns("").len();
        let mut pending = false;
        let mut last: Option<Vec<f64>> = None;
        let mut kept_last = true;
        for (line, rec) in rd.records().enumerate() {
            let rec = rec?;
            if rec.len() != expected {
                return Err(TraceError::Format(format!(
                    "row {line}: {} columns, expected {expected}",
                    rec.len()
                )));
            }
            let vals: Result<Vec<f64>, _> = rec.iter().map(str::parse::<f64>).collect();
            let vals = vals.map_err(|e| TraceError::Format(format!("row {line}: {e}")))?;
            pending |= vals[expected - 1] > 0.0;
            kept_last = line % keep_every == 0;
            if kept_last {
                t.push_values(&vals, pending);
                pending = false;
            }
            last = Some(vals);
        }
        if let (false, Some(vals)) = (kept_last, last) {
            t.push_values(&vals, pending);
        }
        Ok(t)
    }

    /// Appends one parsed CSV row (`k, t, values…`).
    fn push_values(&mut self, vals: &[f64], event: bool) {
        self.ks.push(vals[0] as u64);
        let mut it = vals[2..].iter().copied();
        self.p.extend(it.by_ref().take(self.d));
        if self.scheme == Scheme::Output {
            self.z.extend(it.by_ref().take(self.d));
        }
        if self.role == Role::Follower {
            self.y.extend(it.by_ref().take(self.m));
        }
        let w = self.meta().adaptive_width();
        self.adaptive.extend(it.by_ref().take(w));
        if self.has_vehicle {
            self.vehicle.extend(it.by_ref().take(2));
        }
        self.event.push(event);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::Node;

    #[test]
    fn a_streamed_trace_reads_back_decimated() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/case1-state.toml");
        let swarm = Swarm::load(std::path::Path::new(path)).unwrap();
        let node = Node::new(&AgentSlice::of(&swarm, 6));
        let meta = TraceMeta::of_swarm(&swarm, 6);
        let mut bytes = Vec::new();
        let mut csv = AgentCsv::new(meta, 2, &mut bytes).unwrap();
        for k in 0..7 {
            csv.record(k, node.agent(), k == 3, false).unwrap();
        }
        csv.record(7, node.agent(), false, true).unwrap();
        csv.finish().unwrap();
        // Written every 2nd instant and the final one: k = 0, 2, 4, 6, 7.
        let all = AgentTrace::read_csv(&meta, 1, bytes.as_slice()).unwrap();
        assert_eq!(all.ks, vec![0, 2, 4, 6, 7]);
        assert_eq!(all.event, vec![false, false, true, false, false]);
        assert_eq!(all.p_at(0), node.agent().p().as_slice());
        // Keeping every 3rd row (and the last): rows 0 and 3 (k = 0, 6), then k = 7;
        // the event of k = 3 is carried to the next kept row.
        let kept = AgentTrace::read_csv(&meta, 3, bytes.as_slice()).unwrap();
        assert_eq!(kept.ks, vec![0, 6, 7]);
        assert_eq!(kept.event, vec![false, true, false]);
    }

    #[test]
    fn a_unicycle_trace_carries_heading_and_speed() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../configs/case2-unicycle.toml"
        );
        let swarm = Swarm::load(std::path::Path::new(path)).unwrap();
        let mut node = Node::new(&AgentSlice::of(&swarm, 0));
        let meta = TraceMeta::of_swarm(&swarm, 0);
        assert!(meta
            .columns("")
            .ends_with(&["theta".into(), "speed".into(), "event".into()]));
        let mut bytes = Vec::new();
        let mut csv = AgentCsv::new(meta, 1, &mut bytes).unwrap();
        for k in 0..3 {
            csv.record(k, node.agent(), false, k == 2).unwrap();
            node.advance().unwrap();
        }
        csv.finish().unwrap();
        let t = AgentTrace::read_csv(&meta, 1, bytes.as_slice()).unwrap();
        assert_eq!(t.ks, vec![0, 1, 2]);
        // Every row's heading and speed give its p's velocity components.
        for r in 0..3 {
            let (p, hv) = (t.p_at(r), t.vehicle_at(r).unwrap());
            assert!((hv[1] * hv[0].cos() - p[1]).abs() < 1e-12);
            assert!((hv[1] * hv[0].sin() - p[3]).abs() < 1e-12);
        }
    }
}
