//! The messages of a run: an agent's samples, the coordinator's control, an agent's
//! status and final figures, and their decoders with the checks each applies.
//!
//! Why this exists: every message that crosses Zenoh is declared here (the host
//! daemons' in `host.rs`) and only through `codec.rs`; call sites never name the
//! codec. Decoding rejects unknown versions, trailing bytes, wrong vector lengths and
//! non-finite numbers: a peer never acts on a malformed message.

use serde::{Deserialize, Serialize};

use crate::codec::{decode, finite, length, WireError};
use crate::link::LinkStats;
use crate::slice::AgentSlice;
use crate::vocab::{Adaptive, Extras, SourceId};

/// An agent's broadcast at an event (or its initial broadcast, instant 0 with
/// `initial` set).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleMsg {
    /// 1-based id of the sender.
    pub agent: u32,
    /// Instant k of the broadcast.
    pub instant: u64,
    /// The initial broadcast at t₀ (not an event).
    pub initial: bool,
    /// The sender's event count including this sample (0 for the initial broadcast):
    /// lets an observer that attached mid-run (`monitor`) show the total.
    pub events: u64,
    /// Sender's wall clock at publication, ns since the Unix epoch (latency figures).
    pub sent_unix_ns: u64,
    /// p̂ᵢ or ẑᵢ (length d).
    pub state: Vec<f64>,
    /// vᵢ or ŷᵢ (length m).
    pub comp: Vec<f64>,
}

/// Decodes a sample of a swarm with state dimension `d` and input dimension `m`.
pub fn decode_sample(bytes: &[u8], d: usize, m: usize) -> Result<SampleMsg, WireError> {
    let s: SampleMsg = decode(bytes)?;
    length("state", &s.state, d)?;
    length("comp", &s.comp, m)?;
    finite("state", &s.state)?;
    finite("comp", &s.comp)?;
    if s.agent == 0 {
        return Err(WireError::Invalid("agent id 0".into()));
    }
    Ok(s)
}

/// Decodes a sample without knowing the swarm's dimensions (for observers such as
/// `monitor`): the version, trailing bytes and finiteness are still checked.
pub fn decode_sample_any(bytes: &[u8]) -> Result<SampleMsg, WireError> {
    let s: SampleMsg = decode(bytes)?;
    finite("state", &s.state)?;
    finite("comp", &s.comp)?;
    if s.agent == 0 {
        return Err(WireError::Invalid("agent id 0".into()));
    }
    Ok(s)
}

/// How a run is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Virtual time paced by the coordinator; deterministic.
    Lockstep,
    /// Each agent on its own clock, one tick per `period_ns` of wall time.
    Realtime,
}

/// Coordinator → agents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Control {
    /// To one leader: hold p*ᵢ = `target` with compensation vᵢ = `v` (Remark 3)
    /// from instant `from_instant` on. `epoch` counts the target switches of the run
    /// (0 = the first targets).
    Target {
        epoch: u32,
        from_instant: u64,
        target: Vec<f64>,
        v: Vec<f64>,
    },
    /// Broadcast: publish the initial sample and report `Initialized` once every
    /// neighbour's initial sample is held.
    Init,
    /// Broadcast: run `steps` instants. Real-time: tick k is due at
    /// `start_unix_ns + k·period_ns`.
    Start {
        mode: Mode,
        steps: u64,
        start_unix_ns: u64,
        period_ns: u64,
    },
    /// Lockstep broadcast: instant `k` is decided; `triggered` (1-based ids) are the
    /// agents that broadcast at k. Each agent waits for those of its neighbours'
    /// samples, takes its Euler step (c) of instant k, then decides instant k+1 with
    /// the targets of `target_epoch`.
    Step {
        k: u64,
        triggered: Vec<u32>,
        target_epoch: u32,
    },
    /// Broadcast: stop now and send the final status.
    Stop,
    /// To one restarted agent (`--restart on-failure`), instead of `Init`: carry on
    /// from the last sample its predecessor published (`own`; `None`: it had
    /// published none yet, start from the slice's initial state) with the latest
    /// samples of its neighbours as the coordinator saw them on the wire, its events
    /// so far, and the run's timing; its first instant is `from_instant`, where it
    /// broadcasts (forced: its neighbours must learn its new state).
    Resume {
        mode: Mode,
        steps: u64,
        start_unix_ns: u64,
        period_ns: u64,
        from_instant: u64,
        own: Option<SampleMsg>,
        neighbours: Vec<SampleMsg>,
        events: Vec<u64>,
    },
    /// Broadcast, before `Init` (and again whenever an agent's session changes): the
    /// Zenoh session id of every agent, index id − 1 (`common::members`). An agent
    /// accepts a neighbour's sample only from that neighbour's session.
    Members { sources: Vec<SourceId> },
}

pub fn decode_control(bytes: &[u8]) -> Result<Control, WireError> {
    let c: Control = decode(bytes)?;
    if let Control::Target { target, v, .. } = &c {
        finite("target", target)?;
        finite("v", v)?;
    }
    if let Control::Start { period_ns, .. } = &c {
        if *period_ns == 0 {
            return Err(WireError::Invalid("period_ns 0".into()));
        }
    }
    if let Control::Resume {
        period_ns,
        own,
        neighbours,
        events,
        from_instant,
        steps,
        ..
    } = &c
    {
        if *period_ns == 0 || from_instant > steps {
            return Err(WireError::Invalid(format!(
                "resume at instant {from_instant} of {steps}, period {period_ns} ns"
            )));
        }
        for s in own.iter().chain(neighbours) {
            finite("state", &s.state)?;
            finite("comp", &s.comp)?;
        }
        if events.windows(2).any(|w| w[0] >= w[1]) || events.last() >= Some(from_instant) {
            return Err(WireError::Invalid(
                "resumed events are not ascending instants before the first one".into(),
            ));
        }
    }
    Ok(c)
}

/// An agent's final figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinalStatus {
    pub pid: u32,
    /// Instants of the agent's events (the initial broadcast excluded).
    pub event_steps: Vec<u64>,
    /// Payload bytes published on the sample key, initial sample included.
    pub bytes_sent: u64,
    /// Malformed samples received and dropped.
    pub dropped_samples: u64,
    /// Samples rejected as not from the neighbour's own session (`common::members`).
    pub foreign_samples: u64,
    /// Samples of a neighbour's session not newer than the last one held: replays,
    /// out of order.
    pub stale_samples: u64,
    /// Control messages rejected as not from the coordinator's session.
    pub foreign_controls: u64,
    pub p_final: Vec<f64>,
    pub adaptive: Adaptive,
    /// What the agent's plant reports of itself at the end (its registry entry's
    /// named figures, e.g. a unicycle's heading, speed and guard counts; empty for the
    /// linear plant): neutral data, the plant's own names.
    pub plant_extras: Extras,
    /// Instants completed.
    pub steps_done: u64,
    pub tick_overruns: Option<u64>,
    pub latency_p50_us: Option<f64>,
    pub latency_p99_us: Option<f64>,
    /// CPU time of the agent process (user + system), s, from getrusage at the end.
    pub cpu_s: f64,
    /// The part of `cpu_s` used before the first instant (start-up).
    pub cpu_setup_s: f64,
    /// Peak resident memory of the agent process, KiB (getrusage's ru_maxrss; it
    /// counts the executable's pages, which every agent shares).
    pub max_rss_kib: u64,
    /// Memory private to the agent process at its end, KiB (Linux smaps_rollup:
    /// Private_Clean + Private_Dirty), if readable.
    pub private_kib: Option<u64>,
    /// What each incoming link delivered, dropped and delayed (neighbour ascending).
    pub links: Vec<LinkStats>,
    /// Real time: publish-to-receive latencies of the samples from each neighbour
    /// (ascending id), µs, at most [`LATENCY_KEEP`] per neighbour (an even spread when
    /// there were more): the per-host-pair figures of a run over several hosts.
    pub latency_from: Vec<SenderLatency>,
}

/// Latencies kept per neighbour in [`FinalStatus::latency_from`].
pub const LATENCY_KEEP: usize = 512;

/// The latencies of one neighbour's samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SenderLatency {
    /// 1-based id of the sender.
    pub from: u32,
    /// Samples received from it (all of them, also beyond those kept).
    pub count: u64,
    pub us: Vec<u32>,
}

/// An agent's part of the scenario, the coordinator's reply to its query: every
/// shape and number checked (`AgentSlice::check`); the rule and plant it names are
/// checked by the control core's registries when the agent builds its node.
pub fn decode_slice(bytes: &[u8]) -> Result<AgentSlice, WireError> {
    let s: AgentSlice = decode(bytes)?;
    s.check().map_err(|e| WireError::Invalid(e.to_string()))?;
    Ok(s)
}

/// Agent → coordinator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Status {
    /// A leader holds the targets of `epoch`.
    TargetAck {
        epoch: u32,
    },
    /// The initial sample is out and every neighbour's initial sample is held.
    Initialized,
    /// Lockstep: instant k decided (steps (a) and (b)); `triggered` says whether this
    /// agent broadcast at k.
    StepDone {
        k: u64,
        triggered: bool,
    },
    /// Real-time: alive at tick k.
    Heartbeat {
        k: u64,
    },
    Final(Box<FinalStatus>),
    /// The agent gives up; the message says why.
    Failed {
        message: String,
    },
}

pub fn decode_status(bytes: &[u8]) -> Result<Status, WireError> {
    let s: Status = decode(bytes)?;
    if let Status::Final(f) = &s {
        finite("p_final", &f.p_final)?;
        let extras: Vec<f64> = f.plant_extras.iter().filter_map(|e| e.1).collect();
        finite("plant_extras", &extras)?;
    }
    Ok(s)
}

#[cfg(test)]
#[path = "msg_tests.rs"]
mod tests;
