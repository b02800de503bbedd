//! Who a trace belongs to and the shape of its rows: the columns of an agent's CSV
//! (`k, t, p0..p{d-1}, z0.., y0.., gamma | varphi, phi, d, [the plant's own columns,]
//! event`) and one row of values.
//!
//! Why apart from `series.rs`: the CSV writers and readers need the shape, the
//! in-memory series needs it too, and neither needs the other.

use wire::{AgentSlice, Role, Scheme};

use crate::law::Agent;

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
    /// The plant's own columns after the state (`PlantKind::TRACE_COLUMNS`: a
    /// unicycle's heading and speed; none for the linear plant).
    pub extras: &'static [&'static str],
}

impl TraceMeta {
    pub fn of_slice(slice: &AgentSlice) -> TraceMeta {
        TraceMeta {
            id: slice.id as usize,
            role: slice.role,
            scheme: slice.scheme,
            d: slice.dim(),
            m: slice.inputs(),
            dt: slice.dt,
            extras: crate::plant::columns_of(&slice.plant.name),
        }
    }

    pub fn adaptive_width(&self) -> usize {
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
        c.extend(self.extras.iter().map(|n| format!("{prefix}{n}")));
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
        out.extend(agent.plant.trace_values().iter().map(|x| x.to_string()));
        out.push(events.to_string());
    }
}
