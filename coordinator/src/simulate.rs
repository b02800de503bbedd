//! `coordinator simulate`: the in-process reference run of every agent on the
//! control core, one scenario (or maneuver) after another.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use common::config::{Plan, Swarm};
use common::report::{build_report, event_table, Report};
use common::sim::Reference;
use common::trace::AgentTrace;

use crate::output;

/// Arguments of `coordinator simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML), e.g. configs/case1-state.toml.
    pub config: PathBuf,
    /// Which scenario: a name, `all`, a maneuver name, or a comma-separated chain.
    #[arg(long, default_value = "all")]
    pub scenario: String,
    /// Output directory (default: out/<config name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// The result of simulating one plan, in memory.
pub struct Simulated {
    pub report: Report,
    pub traces: Vec<AgentTrace>,
    pub events: Vec<Vec<u64>>,
}

/// Runs one plan on the reference simulator, recording every agent's trace.
pub fn simulate_plan(swarm: &Swarm, plan: &Plan) -> Result<Simulated> {
    simulate_plan_with(swarm, plan, &indicatif::ProgressBar::hidden())
}

/// [`simulate_plan`], advancing `progress` by one per instant.
pub fn simulate_plan_with(
    swarm: &Swarm,
    plan: &Plan,
    progress: &indicatif::ProgressBar,
) -> Result<Simulated> {
    let started = Instant::now();
    let mut sim = Reference::new(swarm, plan).context("setting the leader targets")?;
    let mut traces: Vec<AgentTrace> = (0..swarm.n)
        .map(|i| AgentTrace::with_capacity(swarm, i, plan.steps + 1))
        .collect();
    while !sim.done() {
        // Row k: the state at tₖ and whether the agent broadcast at tₖ.
        let triggered = sim.decide().context("running an instant")?.to_vec();
        for (i, t) in traces.iter_mut().enumerate() {
            t.record(&sim.agents[i], triggered[i]);
        }
        sim.advance();
        if sim.k % 64 == 0 {
            progress.set_position(sim.k as u64);
        }
    }
    progress.finish_and_clear();
    for (i, t) in traces.iter_mut().enumerate() {
        t.record(&sim.agents[i], false);
    }
    let outcomes = sim.outcomes();
    let report = build_report(
        swarm,
        plan,
        "in-process",
        &outcomes,
        None,
        None,
        started.elapsed().as_secs_f64(),
    );
    Ok(Simulated {
        report,
        traces,
        events: sim.events.clone(),
    })
}

/// Simulates every selected plan and writes its results under `out`.
pub fn simulate_command(args: &SimulateArgs) -> Result<Vec<Report>> {
    let swarm = Swarm::load(&args.config)?;
    let plans = swarm.plans(&args.scenario)?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&swarm.name));
    let mut reports = Vec::new();
    let mut entries = Vec::new();
    for plan in &plans {
        let bar = crate::progress::bar(plan.steps as u64, &plan.name, args.quiet);
        let sim = simulate_plan_with(&swarm, plan, &bar)?;
        let dir = output::scenario_dir(&out, &plan.name)?;
        output::write_report(&dir, &sim.report)?;
        output::write_trace(&dir, &sim.traces, swarm.dt)?;
        output::write_events(&dir, &sim.events, swarm.dt)?;
        let figures =
            crate::figures::write_scenario_figures(&dir, &swarm, plan, &sim.report, &sim.traces)?;
        entries.push(crate::figures::SummaryEntry {
            report: sim.report.clone(),
            figures,
        });
        if !args.quiet {
            println!("{}", event_table(&sim.report));
        }
        reports.push(sim.report);
    }
    let summary = crate::figures::write_summary(&out, &swarm, &entries)?;
    if !args.quiet {
        println!(
            "results in {} (summary: {})",
            out.display(),
            summary.display()
        );
    }
    Ok(reports)
}

/// `out/<config name>`.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
