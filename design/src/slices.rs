//! What each agent runs, made from a validated swarm: its slice (`wire::AgentSlice`:
//! plant and gains, its row of Ω as neighbour weights, its rule and plant as specs,
//! its trigger and adaptive parameters, its initial state), the leaders' schedule of
//! targets for a plan, and the in-process reference built from both.
//!
//! Why this exists: the coordinator hands every agent process its slice, and
//! `control::Reference` runs the very same slices on the very same schedule, so
//! lockstep equals `simulate` to the bit by construction. The compensation vᵢ of
//! every target (Remark 3) is computed here, once, by whoever holds the design.

use control::reference::{Reference, Schedule, Segment};
use control::slice::{mat, BuildError};
use control::trace::TraceMeta;
use nalgebra::DVector;
use wire::{AdaptiveInit, AgentSlice, Role, SliceNeighbour, TriggerParams};

use crate::compensation::CompensationError;
use crate::config::{Plan, Swarm};

/// A target that a leader could not accept (cannot happen with a validated `Swarm`,
/// whose targets were all checked).
#[derive(Debug, thiserror::Error)]
#[error("leader {leader}: {source}")]
pub struct TargetError {
    /// 1-based leader id.
    pub leader: usize,
    #[source]
    pub source: CompensationError,
}

/// Why the reference of a plan could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error(transparent)]
    Target(#[from] TargetError),
    #[error(transparent)]
    Build(#[from] BuildError),
}

/// Agent `index` (0-based) of a validated swarm.
pub fn slice_of(swarm: &Swarm, index: usize) -> AgentSlice {
    let sys = &swarm.system;
    let role = swarm.roles[index];
    let trigger: TriggerParams = match role {
        Role::Leader => swarm.trigger_leader,
        Role::Follower => swarm.trigger_follower,
    };
    let AdaptiveInit {
        gamma0,
        varphi0,
        phi0,
        d0,
    } = swarm.adaptive;
    let init = &swarm.initial[index];
    AgentSlice {
        id: (index + 1) as u32,
        n: swarm.n as u32,
        role,
        scheme: swarm.scheme,
        dt: swarm.dt,
        a: mat(&sys.a),
        b: mat(&sys.b),
        k_gain: mat(&sys.k_gain),
        c: sys.c.as_ref().map(mat),
        f_gain: sys.f_gain.as_ref().map(mat),
        neighbours: swarm.neighbours[index]
            .iter()
            .map(|nb| SliceNeighbour {
                id: (nb.index + 1) as u32,
                role: nb.role,
                weight: nb.weight,
            })
            .collect(),
        rule: swarm.trigger_rule.spec(),
        mu: trigger.mu,
        varpi: trigger.varpi,
        gamma0,
        varphi0,
        phi0,
        d0,
        p0: init.p.iter().copied().collect(),
        z0: init.z.iter().copied().collect(),
        net: swarm.network.slice(index, &swarm.neighbours[index]),
        plant: swarm.plant.spec(),
    }
}

/// Every agent's slice, in id order.
pub fn slices(swarm: &Swarm) -> Vec<AgentSlice> {
    (0..swarm.n).map(|i| slice_of(swarm, i)).collect()
}

/// vᵢ of leader `i` (0-based) for the target of `scenario` (Remark 3): what the
/// coordinator sends a leader process with its target.
pub fn leader_compensation(
    swarm: &Swarm,
    scenario: usize,
    i: usize,
) -> Result<DVector<f64>, TargetError> {
    swarm
        .system
        .compensation
        .v_for(&swarm.scenarios[scenario].targets[i])
        .map_err(|source| TargetError {
            leader: i + 1,
            source,
        })
}

/// The leaders' targets and compensations over `plan`: one segment per scenario of
/// the plan, each listing every leader (a leader whose target does not change keeps
/// it, and is not forced to broadcast).
pub fn schedule(swarm: &Swarm, plan: &Plan) -> Result<Schedule, TargetError> {
    let mut segments = Vec::with_capacity(plan.segments.len());
    for seg in &plan.segments {
        let mut targets = Vec::new();
        for i in swarm.leaders() {
            let v = leader_compensation(swarm, seg.scenario, i)?;
            targets.push((i, swarm.scenarios[seg.scenario].targets[i].clone(), v));
        }
        segments.push(Segment {
            start_step: seg.start_step,
            targets,
        });
    }
    Ok(Schedule {
        steps: plan.steps,
        segments,
    })
}

/// The in-process reference of `plan`: the swarm's slices on the plan's schedule.
pub fn reference(swarm: &Swarm, plan: &Plan) -> Result<Reference, ReferenceError> {
    Ok(Reference::new(&slices(swarm), schedule(swarm, plan)?)?)
}

/// The shape of agent `index`'s trace rows.
pub fn trace_meta(swarm: &Swarm, index: usize) -> TraceMeta {
    TraceMeta {
        id: index + 1,
        role: swarm.roles[index],
        scheme: swarm.scheme,
        d: swarm.system.dim(),
        m: swarm.system.inputs(),
        dt: swarm.dt,
        extras: swarm.plant.trace_columns(),
    }
}

#[cfg(test)]
#[path = "slices_tests.rs"]
mod tests;
