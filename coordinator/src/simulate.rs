//! `coordinator simulate`: the in-process reference run of every agent on the
//! control core, one scenario (or maneuver) after another.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use control::reference::Reference;
use control::trace::{AgentTrace, Recorder, SwarmCsv, TraceMeta};
use design::config::{Plan, Swarm};
use report::{build_report, event_table, max_error, targets_at, Report, Tracker};

use crate::output;

/// Arguments of `coordinator simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML), e.g. configs/case1-state.toml.
    pub config: PathBuf,
    /// Which scenario: a name, `all`, a maneuver name, or a comma-separated chain.
    #[arg(long, default_value = "all")]
    pub scenario: String,
    /// Triggering rule (adaptive, static, dynamic, periodic, periodic-event,
    /// continuous), with the parameters of the file's [trigger] table; default: the
    /// file's `trigger.rule`.
    #[arg(long, value_name = "RULE")]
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
    #[arg(long, default_value_t = report::DEFAULT_TOLERANCE, value_parser = crate::tolerance::parse)]
    pub tolerance: f64,
    #[command(flatten)]
    pub network: crate::network_args::NetworkArgs,
}

/// The result of simulating one plan. `traces` is the decimated in-memory copy
/// (at most about `FIGURE_ROWS` rows per agent) the figures are drawn from; the full
/// trace, if asked for, was streamed to disk.
pub struct Simulated {
    pub report: Report,
    pub traces: Vec<AgentTrace>,
    pub events: Vec<Vec<u64>>,
}

/// Runs one plan on the reference simulator, recording every agent's trace.
pub fn simulate_plan(swarm: &Swarm, plan: &Plan) -> Result<Simulated> {
    simulate_plan_with(
        swarm,
        plan,
        &indicatif::ProgressBar::hidden(),
        None,
        report::DEFAULT_TOLERANCE,
    )
}

/// [`simulate_plan`], advancing `progress` by one per instant; with `trace`, every
/// `trace.1`-th instant is streamed to the CSV file `trace.0` as it is computed;
/// `tolerance` (relative to the formation's diameter) judges whether it formed.
pub fn simulate_plan_with(
    swarm: &Swarm,
    plan: &Plan,
    progress: &indicatif::ProgressBar,
    trace: Option<(&Path, u64)>,
    tolerance: f64,
) -> Result<Simulated> {
    let started = Instant::now();
    let mut sim = design::reference(swarm, plan).context("setting up the reference")?;
    let steps = plan.steps as u64;
    let metas: Vec<TraceMeta> = (0..swarm.n).map(|i| design::trace_meta(swarm, i)).collect();
    let mut recorders: Vec<Recorder> = metas.iter().map(|m| Recorder::new(m, steps)).collect();
    let mut csv = match trace {
        None => None,
        Some((path, every)) => {
            let file = std::fs::File::create(path)
                .with_context(|| format!("creating {}", path.display()))?;
            Some(SwarmCsv::new(
                metas.clone(),
                swarm.dt,
                every,
                std::io::BufWriter::new(file),
            )?)
        }
    };
    let mut record = |sim: &Reference, k: u64, triggered: &[bool], last: bool| -> Result<()> {
        for (i, r) in recorders.iter_mut().enumerate() {
            r.record(k, sim.nodes[i].agent(), triggered[i], last);
        }
        if let Some(csv) = &mut csv {
            csv.record(k, sim.nodes.iter().map(|n| n.agent()), triggered, last)
                .context("writing the trace")?;
        }
        Ok(())
    };
    let mut formed = Tracker::new(swarm, plan, tolerance);
    while !sim.done() {
        // Row k: the state at tₖ and whether the agent broadcast at tₖ.
        let k = sim.k as u64;
        formed.observe(
            k,
            max_error(
                sim.nodes.iter().map(|n| n.agent().p()),
                targets_at(swarm, plan, sim.k),
            ),
        );
        let triggered = sim.decide().to_vec();
        record(&sim, k, &triggered, false)?;
        sim.advance()?;
        if sim.k % 64 == 0 {
            progress.set_position(sim.k as u64);
        }
    }
    progress.finish_and_clear();
    record(&sim, steps, &vec![false; swarm.n], true)?;
    if let Some(csv) = csv {
        csv.finish().context("writing the trace")?;
    }
    let outcomes = sim.outcomes();
    let mut report = build_report(
        swarm,
        plan,
        "in-process",
        &outcomes,
        None,
        None,
        started.elapsed().as_secs_f64(),
    );
    let end = report.final_leader_error.max(report.final_follower_error);
    report.formed = Some(formed.finish(steps, end, true));
    Ok(Simulated {
        report,
        traces: recorders.into_iter().map(Recorder::into_trace).collect(),
        events: outcomes.into_iter().map(|o| o.events).collect(),
    })
}

/// Simulates every selected plan and writes its results under `out`.
pub fn simulate_command(args: &SimulateArgs) -> Result<Vec<Report>> {
    let mut swarm = Swarm::load(&args.config)?;
    args.network.apply(&mut swarm)?;
    if let Some(rule) = &args.trigger {
        swarm.set_rule(rule)?;
    }
    let plans = swarm.plans(&args.scenario)?;
    if !args.quiet {
        crate::tolerance::print_warnings(&swarm);
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(&swarm.name));
    let mut reports = Vec::new();
    let mut entries = Vec::new();
    for plan in &plans {
        let bar = crate::progress::bar(plan.steps as u64, &plan.name, args.quiet);
        let dir = output::scenario_dir(&out, &plan.name)?;
        let trace = dir.join("trace.csv");
        let mut sim = simulate_plan_with(
            &swarm,
            plan,
            &bar,
            Some((&trace, args.trace_every)),
            args.tolerance,
        )?;
        let linear = crate::linear_plant::compare(&swarm, plan, &mut sim.report)?;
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
