//! Building a [`Report`] from what a run knows of each agent: the errors computed
//! here from the final states, so every mode measures them the same way.

use std::collections::BTreeMap;

use control::reference::AgentOutcome;
use design::config::{Plan, Swarm};
use nalgebra::DVector;
use wire::Role;

use crate::shape::{
    AgentNetwork, AgentReport, AgentWire, ControlTotals, Errors, NetworkSummary, Report,
};

impl Errors {
    /// Errors of the true states `p` against the targets `targets` (Γaᵢ + b).
    pub fn of(swarm: &Swarm, p: &[DVector<f64>], targets: &[DVector<f64>]) -> Errors {
        let mut e = Errors {
            leader: 0.0,
            follower: 0.0,
            stress: 0.0,
        };
        for i in 0..swarm.n {
            let off = (&p[i] - &targets[i]).norm();
            match swarm.roles[i] {
                Role::Leader => e.leader = e.leader.max(off),
                Role::Follower => {
                    e.follower = e.follower.max(off);
                    let mut xi = DVector::zeros(p[i].len());
                    for nb in &swarm.neighbours[i] {
                        xi += nb.weight * (&p[i] - &p[nb.index]);
                    }
                    e.stress = e.stress.max(xi.norm());
                }
            }
        }
        e
    }
}

/// Builds the common part of a report. `wire` is per agent, `run` only.
pub fn build_report(
    swarm: &Swarm,
    plan: &Plan,
    mode: &str,
    outcomes: &[AgentOutcome],
    wire: Option<Vec<AgentWire>>,
    control: Option<ControlTotals>,
    wall_s: f64,
) -> Report {
    let first = &swarm.scenarios[plan.segments[0].scenario];
    let last = &swarm.scenarios[plan.final_scenario()];
    let p0: Vec<DVector<f64>> = swarm.initial.iter().map(|s| s.p.clone()).collect();
    let initial_error = Errors::of(swarm, &p0, &first.targets);
    let p_final: Vec<DVector<f64>> = outcomes.iter().map(|o| o.p_final.clone()).collect();
    let fin = Errors::of(swarm, &p_final, &last.targets);
    let paper = if plan.segments.len() == 1 {
        first.paper_events.as_ref()
    } else {
        None
    };
    let mut wire = wire.map(|w| w.into_iter());
    let lossy = !swarm.network.is_perfect();
    let agents = outcomes
        .iter()
        .enumerate()
        .map(|(i, o)| AgentReport {
            id: i + 1,
            role: swarm.roles[i],
            events: o.events.len() as u64,
            event_rate: o.events.len() as f64 / plan.steps as f64,
            paper_events: paper.map(|p| p[i]),
            min_inter_event_s: min_inter_event(&o.events).map(|k| k as f64 * swarm.dt),
            adaptive: o.adaptive,
            final_state: o.p_final.iter().copied().collect(),
            network: lossy.then(|| AgentNetwork::of(&o.links)),
            vehicle: (!o.plant_extras.is_empty())
                .then(|| o.plant_extras.iter().cloned().collect::<BTreeMap<_, _>>()),
            wire: wire.as_mut().and_then(|w| w.next()),
        })
        .collect();
    Report {
        scenario: plan.name.clone(),
        mode: mode.to_owned(),
        rule: swarm.trigger_rule.name().to_owned(),
        scheme: match swarm.scheme {
            wire::Scheme::State => "state".to_owned(),
            wire::Scheme::Output => "output".to_owned(),
        },
        dt: swarm.dt,
        steps: plan.steps,
        duration_s: plan.steps as f64 * swarm.dt,
        final_leader_error: fin.leader,
        final_follower_error: fin.follower,
        final_stress_error: fin.stress,
        initial_error,
        formed: None,
        plant: swarm.plant.name().to_owned(),
        linear_plant: None,
        agents,
        control,
        network: lossy.then(|| network_summary(swarm)),
        latency_by_host_pair: Vec::new(),
        pace: None,
        wall_s,
    }
}

fn network_summary(swarm: &Swarm) -> NetworkSummary {
    let net = &swarm.network;
    let overridden_links = (0..swarm.n)
        .map(|to| {
            swarm.neighbours[to]
                .iter()
                .filter(|nb| net.model(nb.index, to) != net.base)
                .count()
        })
        .sum();
    NetworkSummary {
        seed: net.seed,
        base: net.base,
        overridden_links,
    }
}

/// Shortest gap, in instants, between consecutive broadcasts (t₀ counts as one).
fn min_inter_event(events: &[u64]) -> Option<u64> {
    let mut prev = 0u64;
    let mut best: Option<u64> = None;
    for &k in events {
        let gap = k - prev;
        best = Some(best.map_or(gap, |b| b.min(gap)));
        prev = k;
    }
    best
}
