//! `report.json`: the result of one run, the same shape for every mode.
//!
//! `simulate` fills the common part; `run` (lockstep or real-time) adds the wire
//! figures per agent (`events_counted`, `events_reported`, bytes, pid, latency) and
//! the control-message totals. The final errors are computed here, from final
//! states, so every mode measures them the same way.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::channel::{LinkModel, LinkStats};
use crate::config::{Role, Swarm};
use crate::control::Adaptive;
use crate::plant::Vehicle;

mod formed;
mod hosts;
mod table;

pub use formed::{diameter, max_error, targets_at, Formed, Tracker, DEFAULT_TOLERANCE};
pub use hosts::{host_pair_latency, HostPairLatency};
pub use table::{event_table, formed_line, network_line};

/// Formation errors at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Errors {
    /// max over leaders of ‖pᵢ − p*ᵢ‖.
    pub leader: f64,
    /// max over followers of ‖pᵢ − (Γaᵢ + b)‖, the true affine target.
    pub follower: f64,
    /// max over followers of ‖ξᵢ‖, ξᵢ = Σⱼ wᵢⱼ(pᵢ − pⱼ).
    pub stress: f64,
}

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

/// Per-agent figures of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentReport {
    /// 1-based, as in the paper.
    pub id: usize,
    pub role: Role,
    /// Events (broadcasts after t₀; the initial broadcast is not counted).
    pub events: u64,
    /// events / steps.
    pub event_rate: f64,
    /// The paper's count for this row (Tables 2 and 3), if known.
    pub paper_events: Option<u32>,
    /// Shortest time between two consecutive broadcasts (t₀ included); null
    /// without events.
    pub min_inter_event_s: Option<f64>,
    /// Final adaptive parameters.
    pub adaptive: Adaptive,
    /// Final true state pᵢ(T).
    pub final_state: Vec<f64>,
    /// What the channel model did to the samples this agent received; present when
    /// the swarm has a `[network]` model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<AgentNetwork>,
    /// Unicycle plant only: final heading and speed, and how often the singularity
    /// guard was active.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleReport>,
    /// Wire figures, `run` only.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub wire: Option<AgentWire>,
}

/// The samples one agent received from its neighbours, through the channel model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentNetwork {
    /// Held by the agent (delayed ones included).
    pub delivered: u64,
    /// Lost by the model.
    pub dropped: u64,
    /// Delayed by the model (delivered later, superseded or still in flight).
    pub delayed: u64,
    /// Arrived after a newer sample of the same neighbour had been held.
    pub superseded: u64,
    /// Still on their way at the end.
    pub in_flight: u64,
    /// Per incoming link, neighbour ascending.
    pub links: Vec<LinkStats>,
}

impl AgentNetwork {
    pub fn of(links: &[LinkStats]) -> AgentNetwork {
        let sum = |f: fn(&LinkStats) -> u64| links.iter().map(f).sum();
        AgentNetwork {
            delivered: sum(|l| l.delivered),
            dropped: sum(|l| l.dropped),
            delayed: sum(|l| l.delayed),
            superseded: sum(|l| l.superseded),
            in_flight: sum(|l| l.in_flight),
            links: links.to_vec(),
        }
    }
}

/// The channel model of a run, as `report.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkSummary {
    pub seed: u64,
    /// The model of every link without a `[[network.link]]` override.
    pub base: LinkModel,
    /// Links whose model differs from `base`.
    pub overridden_links: usize,
}

/// One unicycle at the end of a run (`crate::plant::unicycle`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleReport {
    /// θᵢ(T), rad, in [−π, π).
    pub final_heading_rad: f64,
    /// v̄ᵢ(T), signed.
    pub final_speed: f64,
    /// Euler steps with |v̄ᵢ| below the minimum speed (the guard replaced v̄ᵢ in the
    /// inverse of the decoupling matrix).
    pub guard_steps: u64,
    /// guard_steps / steps.
    pub guard_fraction: f64,
    /// Times the guard switched on.
    pub guard_entries: u64,
    /// When the guard episode still in force at the end began, s: the vehicle at
    /// rest from then on (null if it ended moving). `guard_steps` minus the steps
    /// since then were spent passing through low speed on the way.
    pub at_rest_from_s: Option<f64>,
    /// Largest turn rate |ωᵢ| commanded, rad/s.
    pub max_turn_rate: f64,
}

/// The same plan on the linear plant (1), for a run on another plant: the errors
/// the linearization promised, beside those the vehicles reached.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearComparison {
    pub final_leader_error: f64,
    pub final_follower_error: f64,
    pub final_stress_error: f64,
    /// Total events of the linear run.
    pub events: u64,
}

/// What `run` measured of one agent on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentWire {
    /// Samples of this agent seen by the coordinator on its sample key (the initial
    /// broadcast excluded).
    pub events_counted: u64,
    /// The agent's own event count at the end.
    pub events_reported: u64,
    /// Payload bytes the agent published on its sample key (initial sample included).
    pub bytes_sent: u64,
    pub pid: u32,
    /// Malformed samples this agent received and dropped.
    pub dropped_samples: u64,
    /// Samples this agent rejected as not from the neighbour's own session
    /// (`common::members`).
    #[serde(default)]
    pub foreign_samples: u64,
    /// Samples this agent rejected as not newer than the last one it held from that
    /// neighbour: replays, out of order.
    #[serde(default)]
    pub stale_samples: u64,
    /// Control messages this agent rejected as not from the coordinator's session.
    #[serde(default)]
    pub foreign_controls: u64,
    /// Messages on this agent's sample key that the coordinator rejected as not from
    /// its session (not counted in `events_counted`).
    #[serde(default)]
    pub foreign_on_key: u64,
    /// This agent's samples the coordinator rejected as not newer than the last one
    /// it counted (replays; not counted in `events_counted`).
    #[serde(default)]
    pub stale_on_key: u64,
    /// CPU time of the agent process (user + system), s, from getrusage at its end.
    pub cpu_s: f64,
    /// The part of `cpu_s` spent before the first instant (process start, session,
    /// slice, set-up).
    pub cpu_setup_s: f64,
    /// Peak resident memory of the agent process, KiB (ru_maxrss; includes the
    /// executable's pages, shared by every agent).
    pub max_rss_kib: u64,
    /// Memory private to the agent process at its end, KiB (Linux only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub private_kib: Option<u64>,
    /// Times this agent's process died mid-run and was restarted.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub restarts: u32,
    /// For each restart, ms from the death noticed to the replacement resumed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rejoin_ms: Vec<f64>,
    /// Real-time mode: ticks that started later than one period after their due time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tick_overruns: Option<u64>,
    /// Real-time mode: publish-to-receive latency of the samples this agent received
    /// during the run (the initial samples of the `Init` handshake, exchanged before
    /// the clock starts, are not counted).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency_p50_us: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency_p99_us: Option<f64>,
    /// The host the agent ran on (`run --hosts`; `local` is the coordinator's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host: Option<String>,
}

/// Control-traffic totals of a `run` (counted apart from samples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlTotals {
    /// Messages the coordinator sent (targets, start, steps, stop).
    pub sent: u64,
    /// Status messages the coordinator received from agents.
    pub received: u64,
    pub bytes_sent: u64,
    pub bytes_received: u64,
    /// Malformed messages seen on sample keys (dropped).
    pub malformed_samples: u64,
    /// Messages on sample keys not from the session of the agent that owns the key,
    /// or on the keys of ids outside the swarm.
    #[serde(default)]
    pub foreign_samples: u64,
    /// Samples of an agent's session not newer than the last one counted (replays).
    #[serde(default)]
    pub stale_samples: u64,
    /// Status messages not from the session of the agent that owns the key (ignored).
    #[serde(default)]
    pub foreign_status: u64,
}

/// The whole `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scenario: String,
    /// "in-process", "lockstep" or "realtime".
    pub mode: String,
    /// The triggering rule every agent ran (`control::trigger`).
    #[serde(default)]
    pub rule: String,
    pub scheme: String,
    pub dt: f64,
    pub steps: usize,
    pub duration_s: f64,
    pub final_leader_error: f64,
    pub final_follower_error: f64,
    pub final_stress_error: f64,
    pub initial_error: Errors,
    /// Whether the formation formed (within `--tolerance` of its diameter) and since
    /// when (t_ε); set by `simulate` and `run`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formed: Option<Formed>,
    /// The true plant: "linear" or "unicycle".
    #[serde(default)]
    pub plant: String,
    /// Non-linear plants: the same plan on the linear plant (set by the coordinator).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_plant: Option<LinearComparison>,
    pub agents: Vec<AgentReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control: Option<ControlTotals>,
    /// The channel model, when the swarm has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkSummary>,
    /// Real time over several hosts (`run --hosts`): sample latency per host pair.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub latency_by_host_pair: Vec<HostPairLatency>,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
}

impl Report {
    /// Total events over all agents.
    pub fn total_events(&self) -> u64 {
        self.agents.iter().map(|a| a.events).sum()
    }
}

/// What a run knows of one agent at its end, whatever the mode.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentOutcome {
    /// Instants k of the agent's events.
    pub events: Vec<u64>,
    /// pᵢ(T).
    pub p_final: DVector<f64>,
    pub adaptive: Adaptive,
    /// What each incoming link did (neighbour ascending).
    pub links: Vec<LinkStats>,
    /// Unicycle plant: θᵢ(T), v̄ᵢ(T) and the guard count.
    pub vehicle: Option<Vehicle>,
}

/// Builds the common part of a report. `wire` is per agent, `run` only.
pub fn build_report(
    swarm: &Swarm,
    plan: &crate::config::Plan,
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
            vehicle: o.vehicle.map(|v| VehicleReport {
                final_heading_rad: v.heading,
                final_speed: v.speed,
                guard_steps: v.guard_steps,
                guard_fraction: v.guard_steps as f64 / plan.steps.max(1) as f64,
                guard_entries: v.guard_entries,
                at_rest_from_s: v.guard_since.map(|k| k as f64 * swarm.dt),
                max_turn_rate: v.max_turn_rate,
            }),
            wire: wire.as_mut().and_then(|w| w.next()),
        })
        .collect();
    Report {
        scenario: plan.name.clone(),
        mode: mode.to_owned(),
        rule: swarm.trigger_rule.name().to_owned(),
        scheme: match swarm.scheme {
            crate::config::Scheme::State => "state".to_owned(),
            crate::config::Scheme::Output => "output".to_owned(),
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

fn is_zero(x: &u32) -> bool {
    *x == 0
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
