//! What `chaos.json` holds: every fault with when it struck, when and by what it was
//! detected and when the agent was back (a loss burst: its instants and what it
//! lost); anything the engine did that no fault
//! asked for; the totals; the end checks.
//!
//! Why this exists: the injector fills the records, the checks read them, the file
//! and the printed summary show them; one shape for all three.

use serde::Serialize;

use super::memory::MemorySeries;
use super::spec::{FaultKind, FaultRate};

/// One planned fault and what became of it. Times are seconds since the run's
/// instants started (the engine's `Running`); a loss burst's are its instants ×
/// the period (the first instant follows `Running` by the start's lead time).
#[derive(Debug, Clone, Serialize)]
pub struct FaultRecord {
    pub kind: FaultKind,
    /// When the plan had it strike.
    pub planned_s: f64,
    /// The victim (`None`: not injected, see `note`).
    pub agent: Option<usize>,
    pub pid: Option<u32>,
    pub injected_s: Option<f64>,
    /// A short stop's planned length.
    pub stop_ms: Option<f64>,
    /// When SIGCONT went out (a short stop, or a hang nobody detected).
    pub continued_s: Option<f64>,
    pub detected_s: Option<f64>,
    /// What noticed it: the child reaper (an exit status) or the hang timeout.
    pub detected_by: Option<String>,
    /// The replacement's pid, if the engine restarted the agent.
    pub restarted_pid: Option<u32>,
    /// When the agent was back: its replacement resumed, or the stopped process
    /// continued (a short stop).
    pub back_s: Option<f64>,
    /// Anything unusual (not injected, not detected, …).
    pub note: Option<String>,
    /// A loss burst's instants, probability and what it lost.
    pub burst: Option<BurstRecord>,
    /// A `link` or `host` fault: the host struck, and what became of it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub host: Option<HostRecord>,
}

/// What a `link` or `host` fault did: the host, its agents then, how long it was
/// planned down, when it was up again (link up, daemon started again), when its
/// token came back (`host_back_s`: only when it had been lost) and which agents
/// were restarted (their replacements' pids). `back_s` of the fault is when the
/// last of them resumed, or, with none restarted, when the link was up.
#[derive(Debug, Clone, Serialize)]
pub struct HostRecord {
    pub name: String,
    pub agents: Vec<usize>,
    pub daemon_pid: Option<u32>,
    pub down_ms: f64,
    pub up_s: Option<f64>,
    pub host_back_s: Option<f64>,
    pub restarted: Vec<usize>,
    pub restarted_pids: Vec<u32>,
    /// The daemon's pid once started again (a `host` fault).
    pub new_daemon_pid: Option<u32>,
}

/// A loss burst as planned into the channel model, and what it did to the samples
/// counted on the wire (each event × each of its receivers).
#[derive(Debug, Clone, Serialize)]
pub struct BurstRecord {
    pub from_instant: u64,
    /// Exclusive.
    pub to_instant: u64,
    pub loss: f64,
    /// Samples broadcast inside it (per receiver).
    pub samples: Option<u64>,
    /// Of those, lost: in all, and only because of the burst.
    pub lost: Option<u64>,
    pub lost_by_burst: Option<u64>,
}

impl FaultRecord {
    pub fn planned(kind: FaultKind, planned_s: f64, stop_ms: Option<f64>) -> FaultRecord {
        FaultRecord {
            kind,
            planned_s,
            agent: None,
            pid: None,
            injected_s: None,
            stop_ms,
            continued_s: None,
            detected_s: None,
            detected_by: None,
            restarted_pid: None,
            back_s: None,
            note: None,
            burst: None,
            host: None,
        }
    }

    /// Whether the engine restarted agents for it.
    pub fn restarted_any(&self) -> bool {
        self.restarted_pid.is_some() || self.host.as_ref().is_some_and(|h| !h.restarted.is_empty())
    }

    /// Whether it restarted agent `id`.
    pub fn restarted_agent(&self, id: usize) -> bool {
        (self.agent == Some(id) && self.restarted_pid.is_some())
            || self
                .host
                .as_ref()
                .is_some_and(|h| h.restarted.contains(&id))
    }

    /// From the fault to its detection, ms.
    pub fn detection_ms(&self) -> Option<f64> {
        Some((self.detected_s? - self.injected_s?) * 1e3)
    }

    /// From the detection to the agent back, ms (restarted faults).
    pub fn rejoin_ms(&self) -> Option<f64> {
        if !self.restarted_any() {
            return None;
        }
        Some((self.back_s? - self.detected_s?) * 1e3)
    }
}

/// Something the engine did to an agent that no fault explains (a false hang on an
/// overloaded machine, an agent dying by itself).
#[derive(Debug, Clone, Serialize)]
pub struct Unplanned {
    pub at_s: f64,
    pub agent: usize,
    pub what: String,
    pub back_s: Option<f64>,
}

/// One end check.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub name: &'static str,
    pub ok: bool,
    pub detail: String,
}

/// p50 and p99 of some durations, ms.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Spread {
    pub count: usize,
    pub p50_ms: Option<f64>,
    pub p99_ms: Option<f64>,
    pub max_ms: Option<f64>,
}

impl Spread {
    pub fn of(mut xs: Vec<f64>) -> Spread {
        xs.sort_by(f64::total_cmp);
        Spread {
            count: xs.len(),
            p50_ms: control::stats::quantile(&xs, 0.5),
            p99_ms: control::stats::quantile(&xs, 0.99),
            max_ms: xs.last().copied(),
        }
    }
}

/// The totals of a chaos run.
#[derive(Debug, Clone, Serialize)]
pub struct Totals {
    pub planned: usize,
    pub injected: std::collections::BTreeMap<FaultKind, usize>,
    pub detected: usize,
    pub restarts: u32,
    pub faults_per_minute: f64,
    pub detection: Spread,
    pub rejoin: Spread,
    /// Events counted on the wire and reported by the agents, over all their lives.
    pub events_counted: u64,
    pub events_reported: u64,
    /// Samples of dead incarnations (or strangers) rejected on the agents' keys.
    pub foreign_samples_rejected: u64,
}

/// The coordinator's resident memory at the start and the end of the run (its last
/// sample while the instants went on, before the results are drawn), and the series
/// sampled during it (the coordinator's and every agent incarnation's).
#[derive(Debug, Clone, Serialize)]
pub struct Memory {
    pub rss_start_kib: Option<u64>,
    pub rss_end_kib: Option<u64>,
    pub bound_kib: u64,
    pub series: MemorySeries,
}

/// Final errors of the run and of the undisturbed reference (same seed, in process).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Errors {
    pub leader: Option<f64>,
    pub follower: Option<f64>,
    pub reference_leader: f64,
    pub reference_follower: f64,
}

/// `chaos.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ChaosReport {
    pub config: String,
    pub scenario: String,
    pub run_id: String,
    pub seed: u64,
    pub seconds: f64,
    pub speedup: f64,
    pub agents: usize,
    pub hang_timeout_ms: u64,
    pub ready_timeout_ms: u64,
    pub max_restarts: u32,
    pub rates: Vec<FaultRate>,
    pub faults: Vec<FaultRecord>,
    pub unplanned: Vec<Unplanned>,
    pub totals: Totals,
    pub memory: Memory,
    pub errors: Errors,
    /// Why the run ended early, if it did (then the checks that need its report fail).
    pub run_error: Option<String>,
    pub checks: Vec<Check>,
    pub passed: bool,
}
