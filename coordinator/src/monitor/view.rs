//! The monitor's table: one line per agent with its event count, its rate over the
//! last second, the age of its last sample and whether it is alive.

use std::fmt::Write;
use std::time::Instant;

use super::state::RunView;

/// The table for one run, as text.
pub fn table(run: &str, view: &RunView, now: Instant) -> String {
    let mut s = String::new();
    let total: u64 = view.agents.values().map(|a| a.events).sum();
    let alive = view.agents.values().filter(|a| a.alive).count();
    let _ = writeln!(
        s,
        "run {run}: {} agents ({alive} alive), {total} events, coordinator {}{}",
        view.agents.len(),
        if view.coordinator_alive {
            "alive"
        } else {
            "gone"
        },
        if view.malformed > 0 {
            format!(", {} malformed samples", view.malformed)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        s,
        "{:>6} {:>8} {:>10} {:>14} {:>10} {:>6}",
        "agent", "events", "rate/s", "last sample", "instant", "alive"
    );
    for (id, a) in &view.agents {
        let age = a
            .last_sample
            .map(|t| format!("{:.2} s ago", now.duration_since(t).as_secs_f64()))
            .unwrap_or_else(|| "never".to_owned());
        let _ = writeln!(
            s,
            "{:>6} {:>8} {:>10.1} {:>14} {:>10} {:>6}",
            id,
            a.events,
            a.rate(now),
            age,
            a.last_instant,
            if a.alive { "yes" } else { "no" }
        );
    }
    s
}

/// The final counts as JSON: `{"run": .., "agents": [{"id", "events", "samples_seen"}]}`.
pub fn final_json(run: &str, view: &RunView) -> String {
    let agents: Vec<serde_json::Value> = view
        .agents
        .iter()
        .map(|(id, a)| {
            serde_json::json!({
                "id": id,
                "events": a.events,
                "samples_seen": a.samples_seen,
                "alive": a.alive,
            })
        })
        .collect();
    serde_json::json!({ "run": run, "agents": agents, "malformed": view.malformed }).to_string()
}
