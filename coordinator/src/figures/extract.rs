//! From a run (swarm, plan, report, traces) to the plain data of the figures: the
//! agents, the positions, the event times, the counts, and the error and adaptive
//! curves of the paper's Figs. 4/8 and 5/9. Every lookup is checked, so short,
//! missing or mismatched traces give shorter curves, never a panic.

use super::vehicles::HEADING;
use control::trace::AgentTrace;
use design::config::{Plan, Role, Scheme, Swarm};
use report::Report;

use super::model::{AgentKey, Counts, Curve, Events, Meta, Panel, Positions};

/// Everything the figures of one scenario draw.
pub struct Extracted {
    pub meta: Meta,
    pub positions: Positions,
    pub events: Events,
    pub counts: Counts,
    pub errors: Vec<Panel>,
    pub adaptive: Vec<Panel>,
}

/// Row `r` of a row-major table of width `w`.
fn row(v: &[f64], w: usize, r: usize) -> Option<&[f64]> {
    if w == 0 {
        return None;
    }
    v.get(r * w..(r + 1) * w)
}

/// One agent's recorded values, with checked access.
struct View<'a> {
    tr: &'a AgentTrace,
    dt: f64,
}

impl<'a> View<'a> {
    fn new(tr: &'a AgentTrace, fallback_dt: f64) -> View<'a> {
        let dt = if tr.dt.is_finite() && tr.dt > 0.0 {
            tr.dt
        } else {
            fallback_dt
        };
        View { tr, dt }
    }

    fn rows(&self) -> usize {
        let by_p = self.tr.p.len().checked_div(self.tr.d).unwrap_or(0);
        self.tr.event.len().min(by_p)
    }

    /// Time of row r (its instant; rows may be decimated).
    fn t(&self, r: usize) -> f64 {
        let k = self.tr.ks.get(r).copied().unwrap_or(r as u64);
        k as f64 * self.dt
    }

    fn p(&self, r: usize) -> Option<&'a [f64]> {
        row(&self.tr.p, self.tr.d, r)
    }

    fn z(&self, r: usize) -> Option<&'a [f64]> {
        row(&self.tr.z, self.tr.d, r)
    }

    fn adaptive(&self, r: usize, k: usize) -> f64 {
        let w = match self.tr.role {
            Role::Leader => 1,
            Role::Follower => 3,
        };
        row(&self.tr.adaptive, w, r)
            .and_then(|a| a.get(k).copied())
            .unwrap_or(f64::NAN)
    }
}

/// ‖a − b‖ over the common components.
fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// ‖Σⱼ wᵢⱼ (xᵢ − xⱼ)‖ at row `r`, with `x` the true states or the observer states.
fn stress_norm<'a>(
    swarm: &Swarm,
    views: &[Option<View<'a>>],
    i: usize,
    r: usize,
    x: impl Fn(&View<'a>, usize) -> Option<&'a [f64]>,
) -> f64 {
    let Some(Some(vi)) = views.get(i) else {
        return f64::NAN;
    };
    let Some(xi) = x(vi, r) else {
        return f64::NAN;
    };
    let mut acc = vec![0.0; xi.len()];
    for nb in swarm.neighbours.get(i).map(Vec::as_slice).unwrap_or(&[]) {
        let Some(Some(vj)) = views.get(nb.index) else {
            return f64::NAN;
        };
        let Some(xj) = x(vj, r) else {
            return f64::NAN;
        };
        for ((a, p), q) in acc.iter_mut().zip(xi).zip(xj) {
            *a += nb.weight * (p - q);
        }
    }
    acc.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The data of every figure of one scenario.
pub fn extract(swarm: &Swarm, plan: &Plan, report: &Report, traces: &[AgentTrace]) -> Extracted {
    let n = swarm.n;
    let agents: Vec<AgentKey> = (0..n)
        .map(|i| AgentKey {
            id: i + 1,
            leader: swarm.roles.get(i) == Some(&Role::Leader),
        })
        .collect();
    // Traces by agent index (id − 1); unknown ids are ignored.
    let mut views: Vec<Option<View<'_>>> = (0..n).map(|_| None).collect();
    for tr in traces {
        if (1..=n).contains(&tr.id) {
            views[tr.id - 1] = Some(View::new(tr, swarm.dt));
        }
    }
    let duration = if report.duration_s.is_finite() && report.duration_s > 0.0 {
        report.duration_s
    } else {
        plan.steps as f64 * swarm.dt
    };
    let switches = plan
        .segments
        .iter()
        .filter(|s| s.start_step > 0)
        .map(|s| s.start_step as f64 * swarm.dt)
        .collect();
    let meta = Meta {
        title: format!("{} · {}", swarm.name, plan.name),
        agents: agents.clone(),
        duration,
        switches,
    };

    Extracted {
        positions: positions(swarm, plan, &views),
        events: Events {
            times: views
                .iter()
                .map(|v| match v {
                    Some(v) => (0..v.tr.event.len())
                        .filter(|&r| v.tr.event[r])
                        .map(|r| v.t(r))
                        .collect(),
                    None => Vec::new(),
                })
                .collect(),
        },
        counts: counts(swarm, report, &views),
        errors: errors(swarm, plan, &agents, &views),
        adaptive: adaptive(&agents, &views),
        meta,
    }
}

fn positions(swarm: &Swarm, plan: &Plan, views: &[Option<View<'_>>]) -> Positions {
    let d = swarm.system.dim();
    let mut comps: Vec<usize> = swarm
        .position_components
        .iter()
        .copied()
        .filter(|&c| c < d)
        .collect();
    if comps.is_empty() {
        comps = (0..d.min(3)).collect();
    }
    let axes = comps
        .iter()
        .enumerate()
        .map(|(k, &c)| match (comps.len(), k) {
            (1..=3, 0) => "x".to_owned(),
            (1..=3, 1) => "y".to_owned(),
            (1..=3, 2) => "z".to_owned(),
            _ => format!("p{c}"),
        })
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        comps
            .iter()
            .map(|&c| v.get(c).copied().unwrap_or(f64::NAN))
            .collect()
    };
    let paths = views
        .iter()
        .map(|v| match v {
            Some(v) => (0..v.rows()).filter_map(|r| v.p(r)).map(pick).collect(),
            None => Vec::new(),
        })
        .collect();
    let nominal = (0..swarm.n)
        .map(|i| {
            if i < swarm.nominal.nrows() {
                let row: Vec<f64> = swarm.nominal.row(i).iter().copied().collect();
                pick(&row)
            } else {
                Vec::new()
            }
        })
        .collect();
    let last = swarm.scenarios.get(plan.final_scenario());
    let target = (0..swarm.n)
        .map(|i| {
            last.and_then(|s| s.targets.get(i))
                .map(|t| pick(t.as_slice()))
                .unwrap_or_default()
        })
        .collect();
    Positions {
        axes,
        paths,
        nominal,
        target,
        edges: swarm
            .edges
            .iter()
            .copied()
            .filter(|&(i, j)| i < swarm.n && j < swarm.n)
            .collect(),
        target_name: last.map(|s| s.name.clone()).unwrap_or_default(),
        headings: views
            .iter()
            .map(|v| match v {
                Some(v) if v.tr.extras.contains(&HEADING) => (0..v.rows())
                    .filter(|&r| v.p(r).is_some())
                    .map(|r| v.tr.extra_named(r, HEADING).unwrap_or(f64::NAN))
                    .collect(),
                _ => Vec::new(),
            })
            .collect(),
    }
}

fn counts(swarm: &Swarm, report: &Report, views: &[Option<View<'_>>]) -> Counts {
    let reported = |i: usize| report.agents.iter().find(|a| a.id == i + 1);
    let run = (0..swarm.n)
        .map(|i| match reported(i) {
            Some(a) => a.events,
            None => views
                .get(i)
                .and_then(Option::as_ref)
                .map_or(0, |v| v.tr.event.iter().filter(|e| **e).count() as u64),
        })
        .collect();
    let paper: Vec<Option<u32>> = (0..swarm.n)
        .map(|i| reported(i).and_then(|a| a.paper_events))
        .collect();
    let paper = paper.iter().any(Option::is_some).then_some(paper);
    Counts {
        run,
        paper,
        paper_label: paper_label(swarm.scheme),
        steps: report.steps,
    }
}

/// The paper's table of event counts for a scheme.
pub fn paper_table(scheme: Scheme) -> &'static str {
    match scheme {
        Scheme::State => "Table 2",
        Scheme::Output => "Table 3",
    }
}

/// The legend of the paper's bars.
pub fn paper_label(scheme: Scheme) -> String {
    format!("paper ({})", paper_table(scheme))
}

fn errors(
    swarm: &Swarm,
    plan: &Plan,
    agents: &[AgentKey],
    views: &[Option<View<'_>>],
) -> Vec<Panel> {
    let curve = |i: usize, f: &dyn Fn(&View<'_>, usize) -> f64| -> Option<Curve> {
        let v = views.get(i)?.as_ref()?;
        Some(Curve {
            agent: i,
            points: (0..v.rows()).map(|r| (v.t(r), f(v, r))).collect(),
        })
    };
    let leaders: Vec<usize> = (0..agents.len()).filter(|&i| agents[i].leader).collect();
    let followers: Vec<usize> = (0..agents.len()).filter(|&i| !agents[i].leader).collect();
    let mut panels = Vec::new();
    if !leaders.is_empty() {
        panels.push(Panel {
            title: "leaders: distance to the target ‖pᵢ − p*ᵢ‖".to_owned(),
            y_label: "‖pᵢ − p*ᵢ‖".to_owned(),
            log: true,
            curves: leaders
                .iter()
                .filter_map(|&i| {
                    curve(i, &|v, r| {
                        let seg = (!plan.segments.is_empty()).then(|| plan.segment_at(r));
                        let target = seg
                            .and_then(|s| swarm.scenarios.get(s.scenario))
                            .and_then(|s| s.targets.get(i));
                        match (v.p(r), target) {
                            (Some(p), Some(t)) => dist(p, t.as_slice()),
                            _ => f64::NAN,
                        }
                    })
                })
                .collect(),
        });
    }
    let output = swarm.scheme == Scheme::Output;
    if !followers.is_empty() {
        let (title, y_label) = if output {
            (
                "followers: observed stress error ‖ηᵢ‖ = ‖Σⱼ wᵢⱼ(zᵢ − zⱼ)‖",
                "‖ηᵢ‖",
            )
        } else {
            ("followers: stress error ‖ξᵢ‖ = ‖Σⱼ wᵢⱼ(pᵢ − pⱼ)‖", "‖ξᵢ‖")
        };
        panels.push(Panel {
            title: title.to_owned(),
            y_label: y_label.to_owned(),
            log: true,
            curves: followers
                .iter()
                .filter_map(|&i| {
                    curve(i, &|_, r| {
                        if output {
                            stress_norm(swarm, views, i, r, |v, r| v.z(r))
                        } else {
                            stress_norm(swarm, views, i, r, |v, r| v.p(r))
                        }
                    })
                })
                .collect(),
        });
    }
    if output {
        panels.push(Panel {
            title: "observer errors ‖δᵢ‖ = ‖zᵢ − pᵢ‖ (all agents)".to_owned(),
            y_label: "‖δᵢ‖".to_owned(),
            log: true,
            curves: (0..agents.len())
                .filter_map(|i| {
                    curve(i, &|v, r| match (v.z(r), v.p(r)) {
                        (Some(z), Some(p)) => dist(z, p),
                        _ => f64::NAN,
                    })
                })
                .collect(),
        });
    }
    panels
}

fn adaptive(agents: &[AgentKey], views: &[Option<View<'_>>]) -> Vec<Panel> {
    let curves = |leader: bool, k: usize| -> Vec<Curve> {
        (0..agents.len())
            .filter(|&i| agents[i].leader == leader)
            .filter_map(|i| {
                let v = views.get(i)?.as_ref()?;
                Some(Curve {
                    agent: i,
                    points: (0..v.rows()).map(|r| (v.t(r), v.adaptive(r, k))).collect(),
                })
            })
            .collect()
    };
    let mut panels = Vec::new();
    if agents.iter().any(|a| a.leader) {
        panels.push(Panel {
            title: "leaders: γᵢ".to_owned(),
            y_label: "γᵢ".to_owned(),
            log: false,
            curves: curves(true, 0),
        });
    }
    if agents.iter().any(|a| !a.leader) {
        for (k, (title, label)) in [
            ("followers: φᵢ (varphi)", "φᵢ"),
            ("followers: ϕᵢ (phi)", "ϕᵢ"),
            ("followers: dᵢ", "dᵢ"),
        ]
        .into_iter()
        .enumerate()
        {
            panels.push(Panel {
                title: title.to_owned(),
                y_label: label.to_owned(),
                log: false,
                curves: curves(false, k),
            });
        }
    }
    panels
}
