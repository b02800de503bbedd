//! Per-step traces: what every agent's states were at every instant.
//!
//! One [`AgentTrace`] per agent, recorded by whoever runs that agent (the simulator
//! for all of them, an agent process for itself), written as CSV and read back for
//! the figures. Columns of an agent's CSV: `k, t, p0..p{d-1}, z0.., y0.., gamma |
//! varphi, phi, d, event`; `z` only in the output-based scheme, `y` only for
//! followers. The swarm CSV puts every agent's columns side by side, prefixed
//! `a<id>.`.

use std::io::{Read, Write};

use crate::config::{Role, Scheme, Swarm};
use crate::control::Agent;

#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("trace CSV: {0}")]
    Csv(#[from] csv::Error),
    #[error("trace CSV: {0}")]
    Format(String),
}

/// The recorded history of one agent. Row r holds the values at instant r (the
/// state at tᵣ before that instant's Euler step; the last row is the final state).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentTrace {
    pub id: usize,
    pub role: Role,
    pub scheme: Scheme,
    pub d: usize,
    pub m: usize,
    pub dt: f64,
    /// steps × d, row-major.
    pub p: Vec<f64>,
    /// steps × d (output-based scheme), else empty.
    pub z: Vec<f64>,
    /// steps × m (followers), else empty.
    pub y: Vec<f64>,
    /// Leaders: γ. Followers: φ, ϕ, d (steps × 3).
    pub adaptive: Vec<f64>,
    /// Whether the agent broadcast an event at that instant.
    pub event: Vec<bool>,
}

impl AgentTrace {
    pub fn new(swarm: &Swarm, index: usize) -> AgentTrace {
        AgentTrace {
            id: index + 1,
            role: swarm.roles[index],
            scheme: swarm.scheme,
            d: swarm.system.dim(),
            m: swarm.system.inputs(),
            dt: swarm.dt,
            p: Vec::new(),
            z: Vec::new(),
            y: Vec::new(),
            adaptive: Vec::new(),
            event: Vec::new(),
        }
    }

    pub fn with_capacity(swarm: &Swarm, index: usize, rows: usize) -> AgentTrace {
        let mut t = AgentTrace::new(swarm, index);
        t.p.reserve(rows * t.d);
        t.event.reserve(rows);
        t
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

    /// Records the agent's values at the current instant.
    pub fn record(&mut self, agent: &Agent, event: bool) {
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

    pub fn adaptive_at(&self, r: usize) -> &[f64] {
        let w = self.adaptive_width();
        &self.adaptive[r * w..(r + 1) * w]
    }

    /// Names of this agent's value columns (without `k`, `t`).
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
        c.push(format!("{prefix}event"));
        c
    }

    fn row_values(&self, r: usize, out: &mut Vec<String>) {
        out.extend(self.p_at(r).iter().map(|x| x.to_string()));
        if let Some(z) = self.z_at(r) {
            out.extend(z.iter().map(|x| x.to_string()));
        }
        if let Some(y) = self.y_at(r) {
            out.extend(y.iter().map(|x| x.to_string()));
        }
        out.extend(self.adaptive_at(r).iter().map(|x| x.to_string()));
        out.push(if self.event[r] { "1" } else { "0" }.to_owned());
    }

    /// Writes this agent's CSV (`k, t`, then its columns).
    pub fn write_csv<W: Write>(&self, w: W) -> Result<(), TraceError> {
        let mut wr = csv::Writer::from_writer(w);
        let mut header = vec!["k".to_owned(), "t".to_owned()];
        header.extend(self.columns(""));
        wr.write_record(&header)?;
        let mut row = Vec::new();
        for r in 0..self.len() {
            row.clear();
            row.push(r.to_string());
            row.push((r as f64 * self.dt).to_string());
            self.row_values(r, &mut row);
            wr.write_record(&row)?;
        }
        wr.flush().map_err(csv::Error::from)?;
        Ok(())
    }

    /// Reads a CSV written by [`AgentTrace::write_csv`] for agent `index` of `swarm`.
    pub fn read_csv<R: Read>(swarm: &Swarm, index: usize, r: R) -> Result<AgentTrace, TraceError> {
        let mut t = AgentTrace::new(swarm, index);
        let mut rd = csv::Reader::from_reader(r);
        let expected = 2 + t.columns("").len();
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
            let mut it = vals[2..].iter().copied();
            t.p.extend(it.by_ref().take(t.d));
            if t.scheme == Scheme::Output {
                t.z.extend(it.by_ref().take(t.d));
            }
            if t.role == Role::Follower {
                t.y.extend(it.by_ref().take(t.m));
            }
            t.adaptive.extend(it.by_ref().take(t.adaptive_width()));
            t.event.push(it.next() == Some(1.0));
        }
        Ok(t)
    }
}

/// Writes the whole swarm's trace as one CSV: `k, t`, then every agent's columns.
pub fn write_swarm_csv<W: Write>(traces: &[AgentTrace], dt: f64, w: W) -> Result<(), TraceError> {
    let rows = traces.iter().map(AgentTrace::len).min().unwrap_or(0);
    let mut wr = csv::Writer::from_writer(w);
    let mut header = vec!["k".to_owned(), "t".to_owned()];
    for t in traces {
        header.extend(t.columns(&format!("a{}.", t.id)));
    }
    wr.write_record(&header)?;
    let mut row = Vec::new();
    for r in 0..rows {
        row.clear();
        row.push(r.to_string());
        row.push((r as f64 * dt).to_string());
        for t in traces {
            t.row_values(r, &mut row);
        }
        wr.write_record(&row)?;
    }
    wr.flush().map_err(csv::Error::from)?;
    Ok(())
}
