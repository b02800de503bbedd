//! What the live page draws that does not change while a plan runs: the agents'
//! roles and the paper's counts, the graph's edges, the nominal formation and the
//! target formation of every segment, all projected on the plane the page shows.
//! Built from a validated `Swarm` and one `Plan`; plain data, sent to the page once
//! per plan (the `layout` event), so that frames carry only what moves.

use design::config::{Plan, Role, Scheme, Swarm};
use serde::Serialize;

/// The plane the page shows: two 0-based state components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Axes {
    pub x: usize,
    pub y: usize,
}

impl Axes {
    /// The first two position components (`formation.position_components`); a swarm
    /// with a single position component is drawn against component 0 twice.
    pub fn of(swarm: &Swarm) -> Axes {
        let pc = &swarm.position_components;
        let x = pc.first().copied().unwrap_or(0);
        let y = pc.get(1).copied().unwrap_or(x);
        Axes { x, y }
    }

    /// A state vector projected on the plane (`None` if it is too short).
    pub fn project(&self, v: &[f64]) -> Option<[f64; 2]> {
        Some([*v.get(self.x)?, *v.get(self.y)?])
    }
}

/// One stretch of the plan during which one scenario's targets hold.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentView {
    pub scenario: String,
    pub start_step: usize,
    /// Γaᵢ + b of every agent, projected.
    pub targets: Vec<[f64; 2]>,
}

/// The static part of the page for one plan.
#[derive(Debug, Clone, Serialize)]
pub struct Layout {
    /// The run id in the plan's keys.
    pub run: String,
    pub config: String,
    /// The plan's name (a scenario, a maneuver or `a+b`).
    pub scenario: String,
    /// "lockstep", "realtime", or a replay's description.
    pub mode: String,
    pub rule: String,
    pub scheme: String,
    pub plan_index: usize,
    pub plans: Vec<String>,
    pub n: usize,
    pub dt: f64,
    pub steps: usize,
    /// State dimension d.
    pub dim: usize,
    pub axes: Axes,
    /// What the plane shows, in words.
    pub axes_label: String,
    /// What the positions are (the broadcast samples live, the true states in a replay).
    pub positions: String,
    pub leader: Vec<bool>,
    /// The paper's count per agent (Tables 2 and 3): a single-scenario plan with
    /// `paper_events`, as `report.json` has it.
    pub paper: Option<Vec<u32>>,
    /// 1-based undirected edges.
    pub edges: Vec<[usize; 2]>,
    pub nominal: Vec<[f64; 2]>,
    pub segments: Vec<SegmentView>,
}

/// Where a layout's text comes from.
pub struct LayoutInfo<'a> {
    pub run: &'a str,
    pub config: &'a str,
    pub mode: &'a str,
    pub plan_index: usize,
    pub plans: &'a [String],
    pub positions: &'a str,
}

impl Layout {
    pub fn of(swarm: &Swarm, plan: &Plan, info: &LayoutInfo<'_>) -> Layout {
        let axes = Axes::of(swarm);
        let d = swarm.system.dim();
        let row = |i: usize| -> [f64; 2] {
            let r: Vec<f64> = swarm.nominal.row(i).iter().copied().collect();
            axes.project(&r).unwrap_or([0.0, 0.0])
        };
        let hidden: Vec<String> = swarm
            .position_components
            .iter()
            .filter(|&&c| c != axes.x && c != axes.y)
            .map(|c| format!("p{c}"))
            .collect();
        let mut axes_label = format!("horizontal p{}, vertical p{}", axes.x, axes.y);
        if !hidden.is_empty() {
            axes_label += &format!(" ({} not shown)", hidden.join(", "));
        }
        let paper = match plan.segments.as_slice() {
            [only] => swarm.scenarios[only.scenario].paper_events.clone(),
            _ => None,
        };
        let segments = plan
            .segments
            .iter()
            .map(|s| {
                let sc = &swarm.scenarios[s.scenario];
                SegmentView {
                    scenario: sc.name.clone(),
                    start_step: s.start_step,
                    targets: sc
                        .targets
                        .iter()
                        .map(|t| axes.project(t.as_slice()).unwrap_or([0.0, 0.0]))
                        .collect(),
                }
            })
            .collect();
        Layout {
            run: info.run.to_owned(),
            config: info.config.to_owned(),
            scenario: plan.name.clone(),
            mode: info.mode.to_owned(),
            rule: swarm.trigger_rule.name().to_owned(),
            scheme: match swarm.scheme {
                Scheme::State => "state".to_owned(),
                Scheme::Output => "output".to_owned(),
            },
            plan_index: info.plan_index,
            plans: info.plans.to_vec(),
            n: swarm.n,
            dt: swarm.dt,
            steps: plan.steps,
            dim: d,
            axes,
            axes_label,
            positions: info.positions.to_owned(),
            leader: swarm.roles.iter().map(|r| *r == Role::Leader).collect(),
            paper,
            edges: swarm.edges.iter().map(|&(a, b)| [a + 1, b + 1]).collect(),
            nominal: (0..swarm.n).map(row).collect(),
            segments,
        }
    }

    /// The index of the segment in force at instant `k`.
    pub fn segment_at(&self, k: u64) -> usize {
        self.segments
            .iter()
            .rposition(|s| s.start_step as u64 <= k)
            .unwrap_or(0)
    }
}

/// A plan by the name `run.json` and `report.json` give it: a scenario, a maneuver, or
/// a chain written `a+b+c`.
pub fn plan_named(swarm: &Swarm, name: &str) -> anyhow::Result<Plan> {
    let plans = swarm
        .plans(name)
        .or_else(|_| swarm.plans(&name.replace('+', ",")))?;
    plans
        .into_iter()
        .next()
        .ok_or_else(|| anyhow::anyhow!("no plan named {name:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swarm(name: &str) -> Swarm {
        let path = format!("{}/../configs/{name}", env!("CARGO_MANIFEST_DIR"));
        Swarm::load(std::path::Path::new(&path)).unwrap()
    }

    fn info<'a>(plans: &'a [String]) -> LayoutInfo<'a> {
        LayoutInfo {
            run: "r",
            config: "c.toml",
            mode: "realtime",
            plan_index: 0,
            plans,
            positions: "samples",
        }
    }

    #[test]
    fn case1_projects_on_its_first_two_position_components() {
        let s = swarm("case1-state.toml");
        let plan = plan_named(&s, "nominal").unwrap();
        let plans = vec!["nominal".to_owned()];
        let l = Layout::of(&s, &plan, &info(&plans));
        assert_eq!(l.axes, Axes { x: 0, y: 1 });
        assert!(l.axes_label.contains("p2 not shown"), "{}", l.axes_label);
        assert_eq!(l.nominal[0], [2.0, 4.0]);
        assert_eq!(l.edges[0], [1, 3]);
        assert_eq!(l.leader.iter().filter(|x| **x).count(), 4);
        assert_eq!(l.paper.as_ref().map(|p| p[0]), Some(26));
        assert_eq!(l.segments.len(), 1);
        // The nominal scenario's targets are the nominal formation.
        assert_eq!(l.segments[0].targets, l.nominal);
    }

    #[test]
    fn case2_shows_x_and_y_and_a_chain_has_no_paper_counts() {
        let s = swarm("case2-output.toml");
        let plan = plan_named(&s, "nominal+rotation").unwrap();
        let plans = vec![plan.name.clone()];
        let l = Layout::of(&s, &plan, &info(&plans));
        assert_eq!(l.axes, Axes { x: 0, y: 2 });
        assert_eq!(l.segments.len(), 2);
        assert!(l.paper.is_none());
        assert_eq!(l.segment_at(0), 0);
        assert_eq!(l.segment_at(l.segments[1].start_step as u64), 1);
        assert!(plan_named(&s, "no-such").is_err());
    }
}
