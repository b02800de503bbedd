//! The run's results as text: the event table `simulate` and `run` print (events per
//! agent beside the paper's, errors) and the channel model's one-line totals, which
//! `summary.md` reuses.
//!
//! Why apart from `report.rs`: that file is the shape of `report.json` and how it is
//! built; this one only reads a finished [`Report`] to print it.

use wire::Role;

use crate::shape::{AgentNetwork, Report};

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
    if report
        .agents
        .iter()
        .any(|a| a.figure("guard_fraction").is_some())
    {
        let _ = write!(s, "{:<10}", "guard %");
        for a in &report.agents {
            match a.figure("guard_fraction") {
                Some(v) => {
                    let _ = write!(s, "{:>7.1}", 100.0 * v);
                }
                None => {
                    let _ = write!(s, "{:>7}", "-");
                }
            }
        }
        let _ = writeln!(s);
        let _ = write!(s, "{:<10}", "rest s");
        for a in &report.agents {
            match a.figure("at_rest_from_s") {
                Some(t) => {
                    let _ = write!(s, "{:>7.2}", t);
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
    if let Some(line) = formed_line(report) {
        let _ = writeln!(s, "{line}");
    }
    if let Some(line) = network_line(report) {
        let _ = writeln!(s, "{line}");
    }
    if let Some(l) = &report.linear_plant {
        let guards: Vec<f64> = report
            .agents
            .iter()
            .filter_map(|a| a.figure("guard_steps"))
            .collect();
        let guard = match guards.is_empty() {
            true => String::new(),
            false => format!(
                " (singularity guard on {} of {} agent-steps)",
                guards.iter().sum::<f64>() as u64,
                report.steps * report.agents.len()
            ),
        };
        let _ = writeln!(
            s,
            "{} plant{guard}; the linear plant: \
             leaders {:.2e}, followers {:.2e}, stress {:.2e}, {} events",
            report.plant,
            l.final_leader_error,
            l.final_follower_error,
            l.final_stress_error,
            l.events
        );
    }
    s
}

/// "formed: yes, …" or "formed: NO, …": the verdict of [`super::Formed`].
pub fn formed_line(report: &Report) -> Option<String> {
    let f = report.formed.as_ref()?;
    let within = format!(
        "{:.1e} × diameter {:.3} = {:.3e}",
        f.tolerance_rel, f.diameter, f.tolerance
    );
    Some(if f.converged {
        let since = match f.t_eps_s {
            Some(t) => format!("since t_ε = {t:.2} s"),
            None => "t_ε unknown (no full trace)".to_owned(),
        };
        format!(
            "formed: yes, within {within} {since} (largest error {:.2e} at the end)",
            f.final_error
        )
    } else {
        format!(
            "formed: NO, largest error {:.2e} at the end is above {within}",
            f.final_error
        )
    })
}

/// "network (seed 3: loss 0.2, delay 2+0..=2 instants, 0+[0, 0) ms): …" — what the
/// channel model did over the whole swarm; `None` without a model.
pub fn network_line(report: &Report) -> Option<String> {
    let n = report.network.as_ref()?;
    let b = &n.base;
    let all: Vec<&AgentNetwork> = report
        .agents
        .iter()
        .filter_map(|a| a.network.as_ref())
        .collect();
    let sum = |f: fn(&AgentNetwork) -> u64| all.iter().map(|a| f(a)).sum::<u64>();
    let (delivered, dropped) = (sum(|a| a.delivered), sum(|a| a.dropped));
    let (delayed, superseded, in_flight) = (
        sum(|a| a.delayed),
        sum(|a| a.superseded),
        sum(|a| a.in_flight),
    );
    let received = delivered + dropped + superseded + in_flight;
    let share = if received > 0 {
        100.0 * dropped as f64 / received as f64
    } else {
        0.0
    };
    let overrides = if n.overridden_links > 0 {
        format!(", {} links overridden", n.overridden_links)
    } else {
        String::new()
    };
    Some(format!(
        "network (seed {}: loss {}, delay {}+0..={} instants, {}+[0, {}) ms{overrides}): \
         {received} samples, {delivered} held, {dropped} lost ({share:.1} %), {delayed} delayed, \
         {superseded} superseded, {in_flight} in flight at the end",
        n.seed, b.loss, b.delay, b.jitter, b.delay_ms, b.jitter_ms
    ))
}
