//! `report.json`: the result of one run, the same shape for every mode.
//!
//! `simulate` fills the common part; `run` (lockstep or real-time) adds the wire
//! figures per agent (`events_counted`, `events_reported`, bytes, pid, latency) and
//! the control-message totals. The final errors are computed here, from final
//! states, so every mode measures them the same way.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::config::{Role, Swarm};
use crate::control::Adaptive;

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
    /// Wire figures, `run` only.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub wire: Option<AgentWire>,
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
    /// Real-time mode: ticks that started later than one period after their due time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tick_overruns: Option<u64>,
    /// Real-time mode: publish-to-receive latency of the samples this agent received.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency_p50_us: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency_p99_us: Option<f64>,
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
    pub scheme: String,
    pub dt: f64,
    pub steps: usize,
    pub duration_s: f64,
    pub final_leader_error: f64,
    pub final_follower_error: f64,
    pub final_stress_error: f64,
    pub initial_error: Errors,
    pub agents: Vec<AgentReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub control: Option<ControlTotals>,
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
            wire: wire.as_mut().and_then(|w| w.next()),
        })
        .collect();
    Report {
        scenario: plan.name.clone(),
        mode: mode.to_owned(),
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
        agents,
        control,
        wall_s,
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

/// The table of events per agent beside the paper's, as printed by `simulate` and `run`.
pub fn event_table(report: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "scenario {} ({}, {} steps of {} s)",
        report.scenario, report.mode, report.steps, report.dt
    );
    let _ = write!(s, "{:<10}", "agent");
    for a in &report.agents {
        let _ = write!(
            s,
            "{:>7}",
            format!("{}{}", a.id, if a.role == Role::Leader { "L" } else { "" })
        );
    }
    let _ = writeln!(s);
    let _ = write!(s, "{:<10}", "events");
    for a in &report.agents {
        let _ = write!(s, "{:>7}", a.events);
    }
    let _ = writeln!(s);
    if report.agents.iter().any(|a| a.paper_events.is_some()) {
        let _ = write!(s, "{:<10}", "paper");
        for a in &report.agents {
            match a.paper_events {
                Some(p) => {
                    let _ = write!(s, "{:>7}", p);
                }
                None => {
                    let _ = write!(s, "{:>7}", "-");
                }
            }
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "{:<10}", "rate %");
    for a in &report.agents {
        let _ = write!(s, "{:>7.1}", 100.0 * a.event_rate);
    }
    let _ = writeln!(s);
    if report.agents.iter().any(|a| a.wire.is_some()) {
        let _ = write!(s, "{:<10}", "on wire");
        for a in &report.agents {
            match &a.wire {
                Some(w) => {
                    let _ = write!(s, "{:>7}", w.events_counted);
                }
                None => {
                    let _ = write!(s, "{:>7}", "-");
                }
            }
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "final error: leaders {:.2e}, followers {:.2e}, stress {:.2e} (initial {:.2e} / {:.2e})",
        report.final_leader_error,
        report.final_follower_error,
        report.final_stress_error,
        report.initial_error.leader,
        report.initial_error.follower
    );
    s
}
