//! The recorded history of one agent in memory: its states, estimates, adaptive
//! parameters, the plant's own columns and its events, row by row.
//!
//! Why this exists: the figures and the convergence verdict read traces as series;
//! the streamed CSV (`write.rs`) is what goes to disk, this is what a caller keeps.

use wire::{Role, Scheme};

use super::meta::TraceMeta;
use crate::law::Agent;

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
    /// The plant's own columns (steps × `extras.len()`; a unicycle's θ, v̄), else empty.
    pub extra: Vec<f64>,
    /// Whether the agent broadcast an event at that instant (decimated: since the
    /// previous row).
    pub event: Vec<bool>,
    /// The names of the plant's own columns (`TraceMeta::extras`).
    pub extras: &'static [&'static str],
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
            extra: Vec::new(),
            event: Vec::new(),
            extras: meta.extras,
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
            extras: self.extras,
        }
    }

    /// Number of recorded instants.
    pub fn len(&self) -> usize {
        self.event.len()
    }

    pub fn is_empty(&self) -> bool {
        self.event.is_empty()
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
        self.extra.extend(agent.plant.trace_values());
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

    /// The plant's own columns of row r (empty for the linear plant).
    pub fn extra_at(&self, r: usize) -> &[f64] {
        let w = self.extras.len();
        self.extra.get(w * r..w * (r + 1)).unwrap_or(&[])
    }

    /// The plant's column `name` at row r, if the plant has one so named.
    pub fn extra_named(&self, r: usize, name: &str) -> Option<f64> {
        let c = self.extras.iter().position(|n| *n == name)?;
        self.extra_at(r).get(c).copied()
    }

    pub fn adaptive_at(&self, r: usize) -> &[f64] {
        let w = self.meta().adaptive_width();
        &self.adaptive[r * w..(r + 1) * w]
    }

    /// Names of this agent's value columns (without `k`, `t`).
    pub fn columns(&self, prefix: &str) -> Vec<String> {
        self.meta().columns(prefix)
    }

    /// Appends one parsed CSV row (`k, t, values…`).
    pub fn push_values(&mut self, vals: &[f64], event: bool) {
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
        self.extra.extend(it.by_ref().take(self.extras.len()));
        self.event.push(event);
    }
}
