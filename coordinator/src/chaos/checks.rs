//! The end checks of a chaos run, each a name, a verdict and what it saw:
//!
//! - `run`: the run finished (no fault ended it);
//! - `injected`: every planned fault struck an agent;
//! - `detected`: every kill and every hang detected within its deadline (the hang
//!   timeout + [`DETECT_SLACK`] after it struck), and no short stop detected at all
//!   (a loss burst is not detected: it is in the channel model, see `channel`); a
//!   killed host within the same deadline (its token goes at once), a link down for
//!   longer than the hang timeout too, one down for less never;
//! - `rejoined`: every restarted agent resumed within the ready timeout (a host's,
//!   from its detection to the last of its agents resumed, within its downtime + the
//!   ready timeout), every host struck up again;
//! - `unplanned`: the engine restarted nobody that no fault explains;
//! - `counts`: for every agent, events counted on the wire = events it reported over
//!   all its lives, its restarts = the faults that restarted it, and the instants on
//!   the wire strictly increasing (no sample counted twice, none of a dead
//!   incarnation counted after its successor's resume point);
//! - `channel`: every link's lost count is what the channel model (with its loss
//!   bursts) says of the samples counted on the wire (`channel.rs`);
//! - `orphans`: no agent pid the run ever had still exists (alive or unreaped), nor
//!   any process in an agent's process group, nor another child of this process
//!   started during the run;
//! - `leftovers`: no `*.tmp` under the output directory, no unix socket (or its
//!   lock file) of the router (`leftovers.rs`), no network namespace of the run
//!   (`--hosts-netns`, `lan.rs`);
//! - `memory`: the coordinator's resident memory grew by at most
//!   [`MEMORY_BASE_KIB`] + [`MEMORY_PER_SAMPLE_B`] per counted sample (the engine
//!   keeps every counted sample's instant and latency, 16 bytes, by design);
//! - `memory-flat`: the coordinator's and every agent incarnation's VmRSS, sampled
//!   through the run, did not keep growing (the criterion is `memory.rs`'s);
//! - `converged`: final leader and follower errors within 2× of the undisturbed
//!   reference's (with a floor of 1e-3).

use std::time::Duration;

use report::Report;

use super::memory::{MemorySeries, SeriesSummary};
use super::os::Proc;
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
    /// Processes in an agent's process group, or children of this one, still there.
    pub strays: &'a [Proc],
    /// Temporary files and sockets of the run still there.
    pub left_files: &'a [std::path::PathBuf],
    /// Network namespaces of the run still there, and whether it made any.
    pub left_namespaces: &'a [String],
    pub made_namespaces: bool,
    pub memory: &'a Memory,
    pub errors: Errors,
    pub hang: Duration,
    pub ready_timeout: Duration,
    /// The swarm as run (its channel model with the bursts), the plan's instants and
    /// where each agent's last incarnation resumed (the `channel` check).
    pub swarm: &'a design::config::Swarm,
    pub steps: u64,
    pub resumed_from: &'a [u64],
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
        let who = match &f.host {
            Some(h) => format!("{} of host {}", f.kind.name(), h.name),
            None => format!("{} of agent {}", f.kind.name(), f.agent.unwrap_or(0)),
        };
        let short_link = f.kind == FaultKind::Link
            && f.host
                .as_ref()
                .is_some_and(|h| h.down_ms < x.hang.as_secs_f64() * 1e3);
        match (f.kind, f.detection_ms()) {
            // A burst is in the model: nothing detects it (see `channel`).
            (FaultKind::Loss, _) => {}
            (FaultKind::Stop, None) => {}
            (FaultKind::Link, None) if short_link => {}
            (FaultKind::Link, Some(_)) if short_link => late.push(format!(
                "{who} at {:.1} s, down for less than the hang timeout, was detected: {}",
                f.injected_s.unwrap_or(0.0),
                f.detected_by.as_deref().unwrap_or("?")
            )),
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
        format!(
            "every kill, hang, lost host and long link outage within {deadline_ms:.0} ms, no \
             short stop or short outage taken for a hang"
        ),
    ));
    let ready_ms = x.ready_timeout.as_secs_f64() * 1e3;
    let mut stuck = Vec::new();
    for f in injected.iter().filter(|f| f.restarted_any()) {
        let (who, limit) = match &f.host {
            Some(h) => (format!("host {}'s agents", h.name), ready_ms + h.down_ms),
            None => (format!("agent {}", f.agent.unwrap_or(0)), ready_ms),
        };
        match f.rejoin_ms() {
            None => stuck.push(format!("{who} never resumed")),
            Some(ms) if ms > limit => stuck.push(format!("{who} resumed after {ms:.0} ms")),
            _ => {}
        }
    }
    for f in &injected {
        if let Some(h) = f.host.as_ref().filter(|h| h.up_s.is_none()) {
            stuck.push(format!(
                "host {} never up again after its {}",
                h.name,
                f.kind.name()
            ));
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
    out.push(super::channel::check(
        x.swarm,
        x.steps,
        x.report,
        x.wire_events,
        x.resumed_from,
    ));
    out.push(check(
        "orphans",
        x.left_pids
            .iter()
            .map(|p| format!("pid {p} still exists"))
            .chain(x.strays.iter().map(|p| {
                if p.ppid == std::process::id() {
                    format!("pid {} (a child of the coordinator) still exists", p.pid)
                } else {
                    format!(
                        "pid {} in agent pid {}'s process group still exists",
                        p.pid, p.pgid
                    )
                }
            }))
            .collect(),
        "every agent process reaped, nothing left in their process groups, no other child"
            .to_owned(),
    ));
    out.push(check(
        "leftovers",
        x.left_files
            .iter()
            .map(|p| format!("{} left behind", p.display()))
            .chain(
                x.left_namespaces
                    .iter()
                    .map(|n| format!("network namespace {n} left behind")),
            )
            .collect(),
        if x.made_namespaces {
            "no temporary file, socket or network namespace of the run left".to_owned()
        } else {
            "no temporary file or socket left (no network namespace made)".to_owned()
        },
    ));
    out.push(memory(x));
    out.push(memory_flat(&x.memory.series));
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
        let want = injected.iter().filter(|f| f.restarted_agent(a.id)).count()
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

/// Every series long enough to judge stayed flat (see `memory.rs`).
fn memory_flat(m: &MemorySeries) -> Check {
    let mut problems = Vec::new();
    if m.coordinator.is_none() {
        problems.push("the coordinator's VmRSS was never read".to_owned());
    }
    let all: Vec<(String, &SeriesSummary)> = m
        .coordinator
        .iter()
        .map(|s| ("the coordinator".to_owned(), s))
        .chain(
            m.agents
                .iter()
                .flat_map(|a| a.lives.iter().map(move |s| (format!("agent {}", a.id), s))),
        )
        .collect();
    for (who, s) in &all {
        if let (Some(false), Some(a), Some(b), Some(allowed)) = (
            s.flat,
            s.second_third_median_kib,
            s.last_third_median_kib,
            s.allowed_growth_kib,
        ) {
            problems.push(format!(
                "{who} (pid {}) grew from a median of {a} KiB in the second third to {b} \
                 KiB in the last (+{} KiB > {allowed} KiB allowed)",
                s.pid,
                b - a
            ));
        }
    }
    let judged = all.iter().filter(|(_, s)| s.flat.is_some()).count();
    check(
        "memory-flat",
        problems,
        format!(
            "{judged} of {} series long enough to judge, each flat (last third's median \
             ≤ the second's + {:.0} % + {} MiB, the coordinator's + {} MiB)",
            all.len(),
            m.fraction * 100.0,
            m.agent_slack_kib / 1024,
            m.coordinator_slack_kib / 1024
        ),
    )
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
