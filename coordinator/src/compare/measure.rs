//! What `compare` measures of one run (one rule, one seed, one plan): the events per
//! agent, the final errors, the integral of the formation error over the run and the
//! shortest inter-event time.
//!
//! The formation error at tₖ is e(tₖ) = maxᵢ ‖pᵢ(tₖ) − (Γaᵢ + b)‖ over every agent
//! (leaders against p*ᵢ, followers against their true affine target; the targets of
//! the segment in force at tₖ), the norm of the report's final errors. Its integral
//! is the rectangle sum Σₖ e(tₖ)·dt over k = 0 … N−1. In process it is computed
//! while the reference runs; over processes, from the agents' full traces, whose CSV
//! numbers read back to the same bits, so both modes give the same figures.

use std::path::Path;

use anyhow::{Context, Result};
use design::config::{Plan, Role, Swarm};
use report::Report;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// One run of the comparison, as written to `compare.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMeasure {
    pub rule: String,
    pub seed: u64,
    pub scenario: String,
    /// "in-process" or "lockstep".
    pub mode: String,
    pub steps: usize,
    pub dt: f64,
    /// Events of every agent (ids 1..=n in order).
    pub events: Vec<u64>,
    pub events_total: u64,
    pub events_leaders: u64,
    pub events_followers: u64,
    pub final_leader_error: f64,
    pub final_follower_error: f64,
    pub final_stress_error: f64,
    /// Σₖ maxᵢ ‖pᵢ(tₖ) − (Γaᵢ + b)‖ · dt.
    pub error_integral: f64,
    /// Shortest time between two consecutive broadcasts of any agent (t₀ counted).
    pub min_inter_event_s: Option<f64>,
}

/// maxᵢ ‖pᵢ − targetᵢ‖, agents in index order.
fn formation_error<'a>(p: impl Iterator<Item = &'a DVector<f64>>, targets: &[DVector<f64>]) -> f64 {
    p.zip(targets)
        .map(|(p, t)| (p - t).norm())
        .fold(0.0, f64::max)
}

fn targets_at<'a>(swarm: &'a Swarm, plan: &Plan, k: usize) -> &'a [DVector<f64>] {
    &swarm.scenarios[plan.segment_at(k).scenario].targets
}

/// Runs `plan` on the in-process reference with `swarm`'s rule and initial states.
pub fn in_process(swarm: &Swarm, plan: &Plan, seed: u64) -> Result<RunMeasure> {
    let mut sim = design::reference(swarm, plan).context("setting up the reference")?;
    let mut integral = 0.0;
    while !sim.done() {
        let k = sim.k;
        let e = formation_error(
            sim.nodes.iter().map(|n| n.agent().p()),
            targets_at(swarm, plan, k),
        );
        integral += e * swarm.dt;
        sim.decide();
        sim.advance()?;
    }
    let outcomes = sim.outcomes();
    let report = report::build_report(swarm, plan, "in-process", &outcomes, None, None, 0.0);
    Ok(measure(swarm, &report, integral, seed))
}

/// The measure of a finished `run` whose results are in `dir` (its `report.json`
/// and full traces `trace/agent-<id>.csv`).
pub fn from_run(
    swarm: &Swarm,
    plan: &Plan,
    report: &Report,
    dir: &Path,
    seed: u64,
) -> Result<RunMeasure> {
    let mut traces = Vec::with_capacity(swarm.n);
    for i in 0..swarm.n {
        let path = dir.join("trace").join(format!("agent-{}.csv", i + 1));
        let file =
            std::fs::File::open(&path).with_context(|| format!("opening {}", path.display()))?;
        let t = report::read_csv(
            &design::trace_meta(swarm, i),
            1,
            std::io::BufReader::new(file),
        )
        .with_context(|| format!("reading {}", path.display()))?;
        traces.push(t);
    }
    let d = swarm.system.dim();
    let mut integral = 0.0;
    for k in 0..plan.steps {
        let mut p = Vec::with_capacity(swarm.n);
        for t in &traces {
            let row =
                t.ks.binary_search(&(k as u64))
                    .map_err(|_| anyhow::anyhow!("agent {}'s trace has no row {k}", t.id))?;
            p.push(DVector::from_column_slice(&t.p[row * d..(row + 1) * d]));
        }
        integral += formation_error(p.iter(), targets_at(swarm, plan, k)) * swarm.dt;
    }
    Ok(measure(swarm, report, integral, seed))
}

fn measure(swarm: &Swarm, report: &Report, error_integral: f64, seed: u64) -> RunMeasure {
    let counts: Vec<u64> = report.agents.iter().map(|a| a.events).collect();
    let by_role = |role: Role| -> u64 {
        (0..swarm.n)
            .filter(|&i| swarm.roles[i] == role)
            .map(|i| counts[i])
            .sum()
    };
    let min_gap = report
        .agents
        .iter()
        .filter_map(|a| a.min_inter_event_s)
        .reduce(f64::min);
    RunMeasure {
        rule: swarm.trigger_rule.name().to_owned(),
        seed,
        scenario: report.scenario.clone(),
        mode: report.mode.clone(),
        steps: report.steps,
        dt: report.dt,
        events_total: counts.iter().sum(),
        events_leaders: by_role(Role::Leader),
        events_followers: by_role(Role::Follower),
        events: counts,
        final_leader_error: report.final_leader_error,
        final_follower_error: report.final_follower_error,
        final_stress_error: report.final_stress_error,
        error_integral,
        min_inter_event_s: min_gap,
    }
}
