//! `report.json`: the result of one run, the same shape for every mode.
//!
//! `simulate` fills the common part; `run` (lockstep or real-time) adds the wire
//! figures per agent (`events_counted`, `events_reported`, bytes, pid, latency) and
//! the control-message totals. Plain data: `assemble.rs` builds it, `table.rs`
//! prints it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use wire::link::{LinkModel, LinkStats};
use wire::{Adaptive, Role};

use crate::formed::Formed;
use crate::hosts::HostPairLatency;
use crate::pace::Pace;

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
    /// What the plant reports of itself (its registry entry's named figures: on the
    /// unicycle plant the final heading and speed and how often the singularity
    /// guard was active); absent on the linear plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<BTreeMap<String, Option<f64>>>,
    /// Wire figures, `run` only.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub wire: Option<AgentWire>,
}

impl AgentReport {
    /// The plant's figure `name` (`vehicle` in report.json), if it reports one.
    pub fn figure(&self, name: &str) -> Option<f64> {
        self.vehicle.as_ref()?.get(name).copied().flatten()
    }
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
    /// Real time: whether the swarm kept the rate asked, window by window (`pace.rs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<Pace>,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
}

impl Report {
    /// Total events over all agents.
    pub fn total_events(&self) -> u64 {
        self.agents.iter().map(|a| a.events).sum()
    }
}

fn is_zero(x: &u32) -> bool {
    *x == 0
}
