//! The `vehicles` figure, for runs on the unicycle plant (56): every agent's
//! formation error ‖pᵢ − (Γaᵢ + b)‖ on the unicycles beside the same on the linear
//! plant (1) (same design, initial states and targets), and the vehicles' headings
//! θᵢ and speeds v̄ᵢ. Drawn by the time-series renderer; this file only extracts.
//!
//! Why this exists: the linearization promises the linear plant's errors; the
//! vehicles reach theirs only where the singularity guard (|v̄ᵢ| < v_min, at rest)
//! lets them, and this figure shows where the two part.

use control::trace::AgentTrace;
use design::config::{Plan, Swarm};

use super::model::{Curve, Panel};

/// The figure written beside the paper's five for runs on the unicycle plant.
pub const VEHICLE_FIGURE: &str = "vehicles";

/// Per agent (by trace), its formation error at every recorded row against the
/// target of the segment in force.
fn error_curves(swarm: &Swarm, plan: &Plan, traces: &[AgentTrace]) -> Vec<Curve> {
    traces
        .iter()
        .filter(|tr| (1..=swarm.n).contains(&tr.id) && tr.d > 0)
        .map(|tr| {
            let i = tr.id - 1;
            let rows = tr.event.len().min(tr.p.len() / tr.d);
            let points = (0..rows)
                .map(|r| {
                    let k = tr.ks.get(r).copied().unwrap_or(r as u64);
                    let seg = (!plan.segments.is_empty()).then(|| plan.segment_at(k as usize));
                    let target = seg
                        .and_then(|s| swarm.scenarios.get(s.scenario))
                        .and_then(|s| s.targets.get(i));
                    let e = match (tr.p.get(r * tr.d..(r + 1) * tr.d), target) {
                        (Some(p), Some(t)) => p
                            .iter()
                            .zip(t.iter())
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum::<f64>()
                            .sqrt(),
                        _ => f64::NAN,
                    };
                    (k as f64 * tr.dt, e)
                })
                .collect();
            Curve { agent: i, points }
        })
        .collect()
}

/// The unicycle plant's trace columns the figure draws (`control::plant::unicycle`).
pub(super) const HEADING: &str = "theta";
const SPEED: &str = "speed";

/// The plant's column `name` (a unicycle's `theta` or `speed`) of every trace that has it.
fn vehicle_curves(swarm: &Swarm, traces: &[AgentTrace], name: &str) -> Vec<Curve> {
    traces
        .iter()
        .filter(|tr| tr.extras.contains(&name) && (1..=swarm.n).contains(&tr.id))
        .map(|tr| Curve {
            agent: tr.id - 1,
            points: (0..tr.event.len())
                .map(|r| {
                    let k = tr.ks.get(r).copied().unwrap_or(r as u64);
                    let v = tr.extra_named(r, name);
                    (k as f64 * tr.dt, v.unwrap_or(f64::NAN))
                })
                .collect(),
        })
        .collect()
}

/// A heading curve without the jumps of 2π where θ wraps at ±π.
fn unwrapped(mut c: Curve) -> Curve {
    use std::f64::consts::PI;
    let mut offset = 0.0;
    let mut prev: Option<f64> = None;
    for (_, th) in c.points.iter_mut() {
        if !th.is_finite() {
            continue;
        }
        if let Some(p) = prev {
            let jump = *th + offset - p;
            offset -= 2.0 * PI * (jump / (2.0 * PI)).round();
        }
        *th += offset;
        prev = Some(*th);
    }
    c
}

/// The panels of the `vehicles` figure; empty unless some trace has a vehicle.
pub fn panels(
    swarm: &Swarm,
    plan: &Plan,
    traces: &[AgentTrace],
    linear: Option<&[AgentTrace]>,
) -> Vec<Panel> {
    if !traces.iter().any(|t| t.extras.contains(&HEADING)) {
        return Vec::new();
    }
    let mut panels = vec![Panel {
        title: "unicycles: ‖pᵢ − (Γaᵢ + b)‖".to_owned(),
        y_label: "‖pᵢ − (Γaᵢ + b)‖".to_owned(),
        log: true,
        curves: error_curves(swarm, plan, traces),
    }];
    if let Some(linear) = linear {
        panels.push(Panel {
            title: "linear plant (1): ‖pᵢ − (Γaᵢ + b)‖".to_owned(),
            y_label: "‖pᵢ − (Γaᵢ + b)‖".to_owned(),
            log: true,
            curves: error_curves(swarm, plan, linear),
        });
    }
    panels.push(Panel {
        title: "headings θᵢ (unwrapped)".to_owned(),
        y_label: "θᵢ (rad)".to_owned(),
        log: false,
        curves: vehicle_curves(swarm, traces, HEADING)
            .into_iter()
            .map(unwrapped)
            .collect(),
    });
    panels.push(Panel {
        title: "signed forward speeds".to_owned(),
        y_label: "speed (m/s)".to_owned(),
        log: false,
        curves: vehicle_curves(swarm, traces, SPEED),
    });
    panels
}
