//! `coordinator simulate`: the in-process reference run of every agent on the
//! control core, one scenario (or maneuver) after another, with the results on disk.

use std::path::PathBuf;

use anyhow::Result;
use report::event_table;

use super::flags::ScenarioFlags;
use crate::output;

/// Arguments of `coordinator simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioFlags,
    #[arg(long, value_name = "RULE", help = crate::scenario::trigger_help())]
    pub trigger: Option<String>,
    /// Output directory (default: out/<config name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write every K-th instant to trace.csv (the final state always); figures are
    /// drawn from at most about 4000 rows per agent whatever the length.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub trace_every: u64,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// The formation counts as formed when every agent is within this fraction of the
    /// target formation's diameter (report.json's `formed`).
    #[arg(long, default_value_t = report::DEFAULT_TOLERANCE, value_parser = super::flags::tolerance)]
    pub tolerance: f64,
}

/// Simulates every selected plan and writes its results under `--out`.
pub fn run(args: Args) -> Result<()> {
    let (swarm, plans) = args.scenario.load(args.trigger.as_deref())?;
    if !args.quiet {
        crate::scenario::print_warnings(&swarm);
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| output::default_out(&swarm.name));
    let mut entries = Vec::new();
    for plan in &plans {
        let bar = crate::progress::bar(plan.steps as u64, &plan.name, args.quiet);
        let dir = output::scenario_dir(&out, &plan.name)?;
        let trace = dir.join("trace.csv");
        let mut sim = crate::in_process::simulate_plan_with(
            &swarm,
            plan,
            &bar,
            Some((&trace, args.trace_every)),
            args.tolerance,
        )?;
        let linear = crate::in_process::linear_comparison(&swarm, plan, &mut sim.report)?;
        output::write_report(&dir, &sim.report)?;
        output::write_events(&dir, &sim.events, swarm.dt)?;
        let figures = crate::figures::write_scenario_figures_with(
            &dir,
            &swarm,
            plan,
            &sim.report,
            &sim.traces,
            linear.as_deref(),
        )?;
        if !args.quiet {
            println!("{}", event_table(&sim.report));
        }
        entries.push(crate::figures::SummaryEntry {
            report: sim.report,
            figures,
        });
    }
    let summary = crate::figures::write_summary(&out, &swarm, &entries)?;
    if !args.quiet {
        println!(
            "results in {} (summary: {})",
            out.display(),
            summary.display()
        );
    }
    Ok(())
}
