//! The end checks of a chaos run, each a name, a verdict and what it saw:
//!
//! - `run`: the run finished (no fault ended it);
//! - `injected`: every planned fault struck an agent;
//! - `detected`: every kill and every hang detected within its deadline (the hang
//!   timeout + [`DETECT_SLACK`] after it struck), and no short stop detected at all;
//! - `rejoined`: every restarted agent resumed within the ready timeout;
//! - `unplanned`: the engine restarted nobody that no fault explains;
//! - `counts`: for every agent, events counted on the wire = events it reported over
//!   all its lives, its restarts = the faults that restarted it, and the instants on
//!   the wire strictly increasing (no sample counted twice, none of a dead
//!   incarnation counted after its successor's resume point);
//! - `orphans`: no agent pid the run ever had still exists (alive or unreaped);
//! - `memory`: the coordinator's resident memory grew by at most
//!   [`MEMORY_BASE_KIB`] + [`MEMORY_PER_SAMPLE_B`] per counted sample (the engine
//!   keeps every counted sample's instant and latency, 16 bytes, by design);
//! - `converged`: final leader and follower errors within 2× of the undisturbed
//!   reference's (with a floor of 1e-3).

use std::time::Duration;

use report::Report;

use super::record::{Check, Errors, FaultRecord, Memory, Unplanned};
use super::spec::FaultKind;

/// Slack on top of the hang timeout for a detection (the run loop's 50 ms tick, a
/// loaded machine's scheduling).
pub const DETECT_SLACK: Duration = Duration::from_secs(2);
/// The memory growth allowed whatever the run's length, KiB.
pub const MEMORY_BASE_KIB: u64 = 32 * 1024;
/// The memory growth allowed per sample counted, bytes.
pub const MEMORY_PER_SAMPLE_B: u64 = 16;

/// What the checks look at.
pub struct Inputs<'a> {
    pub faults: &'a [FaultRecord],
    pub unplanned: &'a [Unplanned],
    pub run_error: Option<&'a str>,
    pub report: Option<&'a Report>,
    /// The instants counted on the wire per agent (events.csv), if read.
    pub wire_events: Option<&'a [Vec<u64>]>,
    pub left_pids: &'a [u32],
    pub memory: Memory,
    pub errors: Errors,
    pub hang: Duration,
    pub ready_timeout: Duration,
}

fn check(name: &'static str, problems: Vec<String>, ok_detail: String) -> Check {
    Check {
        name,
        ok: problems.is_empty(),
        detail: if problems.is_empty() {
            ok_detail
        } else {
            problems.join("; ")
        },
    }
}

pub fn run_all(x: &Inputs<'_>) -> Vec<Check> {
    let mut out = vec![check(
        "run",
        x.run_error
            .map(|e| format!("ended early: {e}"))
            .into_iter()
            .collect(),
        "finished".to_owned(),
    )];
    let injected: Vec<&FaultRecord> = x.faults.iter().filter(|f| f.injected_s.is_some()).collect();
    out.push(check(
        "injected",
        x.faults
            .iter()
            .filter(|f| f.injected_s.is_none())
            .map(|f| {
                format!(
                    "{} planned at {:.1} s: {}",
                    f.kind.name(),
                    f.planned_s,
                    f.note.as_deref().unwrap_or("the run ended first")
                )
            })
            .collect(),
        format!("{} of {} faults", injected.len(), x.faults.len()),
    ));
    let deadline_ms = (x.hang + DETECT_SLACK).as_secs_f64() * 1e3;
    let mut late = Vec::new();
    for f in &injected {
        let who = format!("{} of agent {}", f.kind.name(), f.agent.unwrap_or(0));
        match (f.kind, f.detection_ms()) {
            (FaultKind::Stop, None) => {}
            (FaultKind::Stop, Some(_)) => late.push(format!(
                "{who} at {:.1} s: {}",
                f.injected_s.unwrap_or(0.0),
                f.note.as_deref().unwrap_or("detected")
            )),
            (_, None) => late.push(format!(
                "{who} at {:.1} s not detected",
                f.injected_s.unwrap_or(0.0)
            )),
            (_, Some(ms)) if ms > deadline_ms => late.push(format!(
                "{who} detected after {ms:.0} ms > {deadline_ms:.0} ms"
            )),
            _ => {}
        }
    }
    out.push(check(
        "detected",
        late,
        format!("every kill and hang within {deadline_ms:.0} ms, no short stop taken for a hang"),
    ));
    let ready_ms = x.ready_timeout.as_secs_f64() * 1e3;
    let mut stuck = Vec::new();
    for f in injected.iter().filter(|f| f.restarted_pid.is_some()) {
        match f.rejoin_ms() {
            None => stuck.push(format!("agent {} never resumed", f.agent.unwrap_or(0))),
            Some(ms) if ms > ready_ms => stuck.push(format!(
                "agent {} resumed after {ms:.0} ms",
                f.agent.unwrap_or(0)
            )),
            _ => {}
        }
    }
    out.push(check(
        "rejoined",
        stuck,
        format!("every restarted agent within {ready_ms:.0} ms"),
    ));
    out.push(check(
        "unplanned",
        x.unplanned
            .iter()
            .map(|u| format!("agent {} at {:.1} s: {}", u.agent, u.at_s, u.what))
            .collect(),
        "none".to_owned(),
    ));
    out.push(counts(x, &injected));
    out.push(check(
        "orphans",
        x.left_pids
            .iter()
            .map(|p| format!("pid {p} still exists"))
            .collect(),
        "every agent process reaped".to_owned(),
    ));
    out.push(memory(x));
    out.push(converged(&x.errors));
    out
}

fn counts(x: &Inputs<'_>, injected: &[&FaultRecord]) -> Check {
    let Some(report) = x.report else {
        return check("counts", vec!["no report".to_owned()], String::new());
    };
    let mut problems = Vec::new();
    let mut total = 0u64;
    for a in &report.agents {
        let Some(w) = &a.wire else {
            problems.push(format!("agent {}: no wire figures", a.id));
            continue;
        };
        total += w.events_counted;
        if w.events_counted != w.events_reported {
            problems.push(format!(
                "agent {}: {} events on the wire, {} reported",
                a.id, w.events_counted, w.events_reported
            ));
        }
        let want = injected
            .iter()
            .filter(|f| f.agent == Some(a.id) && f.restarted_pid.is_some())
            .count()
            + x.unplanned.iter().filter(|u| u.agent == a.id).count();
        if w.restarts as usize != want {
            problems.push(format!(
                "agent {}: {} restarts in the report, {want} seen",
                a.id, w.restarts
            ));
        }
        if let Some(ev) = x.wire_events.and_then(|e| e.get(a.id - 1)) {
            if let Some(p) = ev.windows(2).position(|w| w[0] >= w[1]) {
                problems.push(format!(
                    "agent {}: instant {} counted after {}",
                    a.id,
                    ev[p + 1],
                    ev[p]
                ));
            }
        }
    }
    check(
        "counts",
        problems,
        format!("{total} events, counted = reported for every agent over all its lives"),
    )
}

fn memory(x: &Inputs<'_>) -> Check {
    let m = x.memory;
    match (m.rss_start_kib, m.rss_end_kib) {
        (Some(a), Some(b)) => {
            let growth = b.saturating_sub(a);
            check(
                "memory",
                (growth > m.bound_kib)
                    .then(|| format!("grew {growth} KiB ({a} → {b}) > {} KiB", m.bound_kib))
                    .into_iter()
                    .collect(),
                format!("grew {growth} KiB ({a} → {b}), bound {} KiB", m.bound_kib),
            )
        }
        _ => check(
            "memory",
            vec!["VmRSS not read from /proc/self/status".to_owned()],
            String::new(),
        ),
    }
}

fn converged(e: &Errors) -> Check {
    let mut problems = Vec::new();
    let mut seen = Vec::new();
    for (got, reference, what) in [
        (e.leader, e.reference_leader, "leader"),
        (e.follower, e.reference_follower, "follower"),
    ] {
        let bound = 2.0 * reference.max(1e-3);
        match got {
            Some(g) if g <= bound => seen.push(format!("{what} {g:.2e} ≤ {bound:.2e}")),
            Some(g) => problems.push(format!(
                "{what} error {g:.3e} > 2× the undisturbed {reference:.3e}"
            )),
            None => problems.push(format!("no {what} error (no report)")),
        }
    }
    check("converged", problems, seen.join(", "))
}
