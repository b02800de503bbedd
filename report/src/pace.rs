//! `report.json`'s `pace`: whether a real-time run kept the rate it was asked for,
//! judged window by window by the coordinator's overload watch
//! (`coordinator/src/engine/pace.rs`), and the line the summary prints of it.
//!
//! Why this exists: a machine that cannot keep the rate must say so — the run stops
//! with a message naming the rate it reached, or (`--allow-overload`) carries on and
//! the report keeps the lag. These are the plain data of that verdict, beside the
//! rest of the report; the watch that fills them lives with the run engine.

use serde::{Deserialize, Serialize};

/// One window of the watch (2 s of the coordinator's clock).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaceWindow {
    /// Window bounds, s from the run's first tick.
    pub from_s: f64,
    pub to_s: f64,
    /// Ticks per second the swarm reached (its agents' instants advanced, as seen in
    /// their messages), averaged over the agents heard.
    pub rate: f64,
    /// `rate` over the rate asked.
    pub rate_fraction: f64,
    /// Samples and heartbeats heard in the window.
    pub messages: u64,
    /// Share of them that reached the coordinator later than `late_after_ms` after
    /// their instant was due.
    pub late_share: f64,
    /// p99 of how long after its instant was due a message reached the coordinator, ms.
    pub lag_p99_ms: f64,
    /// p99 of the samples' publish-to-receive latency, ms (none without samples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency_p99_ms: Option<f64>,
    /// The window counts as overloaded (the rule is in [`Pace`]).
    pub overloaded: bool,
}

/// The pace of a real-time run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pace {
    /// Ticks per second asked (1 / period).
    pub target_rate: f64,
    pub period_ms: f64,
    /// A message is late when it arrives more than this after its instant was due.
    pub late_after_ms: f64,
    /// A window is overloaded when its rate is below `min_fraction` of the target
    /// and either more than `max_late_share` of its messages are late or their p99
    /// lag exceeds `lag_limit_ms`; or, at any rate, when most of its messages are
    /// late and their p99 lag exceeds `lag_limit_ms` (a backlog).
    pub min_fraction: f64,
    pub max_late_share: f64,
    pub lag_limit_ms: f64,
    /// Overloaded windows in a row that make an overload.
    pub sustain: usize,
    pub windows: Vec<PaceWindow>,
    /// Index in `windows` of the window with the lowest rate fraction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst: Option<usize>,
    /// Whether there was an overload: `sustain` overloaded windows in a row, or
    /// agents silent for the hang timeout while the swarm was behind.
    pub overloaded: bool,
    /// `--allow-overload`: the run carried on through an overload.
    pub allowed: bool,
    /// The run was stopped early for an overload.
    pub stopped: bool,
    /// The rate reached over the overload's windows, ticks/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sustained_rate: Option<f64>,
    /// The fewest and most instants an agent ran (below `steps` when stopped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instants_run: Option<(u64, u64)>,
    /// The overload, said as the run's error says it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

impl Pace {
    /// The window with the lowest rate fraction.
    pub fn worst_window(&self) -> Option<&PaceWindow> {
        self.worst.and_then(|i| self.windows.get(i))
    }
}

/// One line for the run's summary: the rate asked, the worst window, and the
/// overload if there was one.
pub fn pace_line(p: &Pace) -> String {
    let asked = if p.target_rate.fract() == 0.0 {
        format!("{:.0}", p.target_rate)
    } else {
        format!("{:.1}", p.target_rate)
    };
    let mut s = format!("pace: {asked} ticks/s asked");
    if p.windows.is_empty() {
        s.push_str(", no whole window judged (the run was shorter)");
    } else {
        let over = p.windows.iter().filter(|w| w.overloaded).count();
        s.push_str(&format!(
            "; {} windows of {:.0} s, {over} overloaded",
            p.windows.len(),
            (p.windows[0].to_s - p.windows[0].from_s).max(0.0)
        ));
        if let (Some(i), Some(w)) = (p.worst, p.worst_window()) {
            s.push_str(&format!(
                "; worst window {} ({:.1}–{:.1} s): {:.1} ticks/s ({:.0} %), {:.0} % late, \
                 p99 lag {:.0} ms",
                i + 1,
                w.from_s,
                w.to_s,
                w.rate,
                100.0 * w.rate_fraction,
                100.0 * w.late_share,
                w.lag_p99_ms
            ));
        }
    }
    if let Some(m) = &p.message {
        s.push_str(&format!("\n{m}"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_names_the_worst_window_and_the_overload() {
        let w = |rate: f64, overloaded| PaceWindow {
            from_s: 0.0,
            to_s: 2.0,
            rate,
            rate_fraction: rate / 100.0,
            messages: 10,
            late_share: 0.5,
            lag_p99_ms: 300.0,
            latency_p99_ms: None,
            overloaded,
        };
        let p = Pace {
            target_rate: 100.0,
            period_ms: 10.0,
            late_after_ms: 50.0,
            min_fraction: 0.9,
            max_late_share: 0.25,
            lag_limit_ms: 250.0,
            sustain: 2,
            windows: vec![w(99.0, false), w(41.3, true)],
            worst: Some(1),
            overloaded: false,
            allowed: true,
            stopped: false,
            sustained_rate: None,
            instants_run: Some((10, 12)),
            message: Some("overloaded".into()),
        };
        let line = pace_line(&p);
        assert!(line.contains("worst window 2"), "{line}");
        assert!(line.contains("41.3 ticks/s (41 %)"), "{line}");
        assert!(line.ends_with("\noverloaded"), "{line}");
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<Pace>(&json).unwrap(), p);
    }
}
