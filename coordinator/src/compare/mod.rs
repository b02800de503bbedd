//! The triggering rules against each other on the same runs.
//!
//! For every seed (the file's `initial.seed`, then the next ones) the initial states
//! are drawn once and every rule runs from them, with the rules' parameters of the
//! file's `[trigger]` table; in process by default (`control::reference::Reference`), or
//! over agent processes in lockstep (the machinery of `run`, which equals the
//! reference to the bit). Writes `compare.json` (every run, and the medians and
//! ranges per rule), `compare.md` (the tables) and the `tradeoff` figure (events
//! against the integrated formation error, one point per rule and seed).

mod measure;
mod summary;

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use design::config::{NetworkOverrides, Role, Swarm};
use serde::Serialize;

pub use measure::RunMeasure;
pub use summary::{RuleSummary, Spread};

use crate::figures::{write_tradeoff, TradeoffPoint};

/// Where the runs happen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CompareMode {
    /// In this process, on the reference engine.
    Simulate,
    /// One process per agent over Zenoh, paced in lockstep.
    Lockstep,
}

/// A comparison: which scenario, which rules, how many seeds, where.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// The scenario file.
    pub config: PathBuf,
    /// A scenario name, `all`, a maneuver name or a comma-separated chain (None: the
    /// file's first scenario).
    pub scenario: Option<String>,
    /// The channel model replacing the file's `[network]` defaults.
    pub network: NetworkOverrides,
    /// The rules (None: every rule of the registry).
    pub rules: Option<Vec<String>>,
    /// The file's `initial.seed` and the `seeds − 1` after it.
    pub seeds: u64,
    pub mode: CompareMode,
    /// Output directory (default: out/<config name>/compare).
    pub out: Option<PathBuf>,
    pub quiet: bool,
}

/// `compare.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareFile {
    pub config: String,
    pub mode: String,
    pub rules: Vec<String>,
    pub seeds: Vec<u64>,
    pub runs: Vec<RunMeasure>,
    pub summary: Vec<RuleSummary>,
}

/// Runs the comparison and writes its files; returns what `compare.json` holds.
pub fn compare(args: &CompareOptions) -> Result<CompareFile> {
    let mut base = Swarm::load(&args.config)?;
    crate::scenario::apply_network(&mut base, &args.network)?;
    let rules: Vec<String> = match &args.rules {
        Some(r) => r.iter().map(|s| s.trim().to_owned()).collect(),
        None => control::trigger::names()
            .iter()
            .map(|s| (*s).to_owned())
            .collect(),
    };
    if rules.is_empty() {
        bail!("--rules: no rule given");
    }
    for r in &rules {
        base.clone().set_rule(r)?;
    }
    let first_seed = match base.initial_draw {
        Some(d) => d.seed,
        None if args.seeds == 1 => 0,
        None => bail!(
            "--seeds {}: initial.states are explicit, only one seed exists",
            args.seeds
        ),
    };
    let seeds: Vec<u64> = (0..args.seeds)
        .map(|s| first_seed.wrapping_add(s))
        .collect();
    let selector = match &args.scenario {
        Some(s) => s.clone(),
        None => match base.scenarios.first() {
            Some(s) => s.name.clone(),
            None => bail!("{} has no scenario", args.config.display()),
        },
    };
    let plans = base.plans(&selector)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_out(&base.name).join("compare"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;

    let mut runs = Vec::new();
    for &seed in &seeds {
        let mut seeded = base.clone();
        if base.initial_draw.is_some() {
            seeded.reseed(seed)?;
        }
        for rule in &rules {
            let mut swarm = seeded.clone();
            swarm.set_rule(rule)?;
            let measured = match args.mode {
                CompareMode::Simulate => plans
                    .iter()
                    .map(|p| measure::in_process(&swarm, p, seed))
                    .collect::<Result<Vec<_>>>()?,
                CompareMode::Lockstep => lockstep(args, &swarm, &selector, rule, seed, &out)?,
            };
            if !args.quiet {
                for m in &measured {
                    eprintln!(
                        "compare: {} seed {} {}: {} events, ∫ error dt = {:.3}",
                        m.scenario, m.seed, m.rule, m.events_total, m.error_integral
                    );
                }
            }
            runs.extend(measured);
        }
    }

    let mut summaries = Vec::new();
    for p in &plans {
        summaries.extend(summary::summarize(&runs, &rules, Some(&p.name)));
    }
    if plans.len() > 1 {
        summaries.extend(summary::summarize(&runs, &rules, None));
    }
    let file = CompareFile {
        config: base.name.clone(),
        mode: match args.mode {
            CompareMode::Simulate => "in-process",
            CompareMode::Lockstep => "lockstep",
        }
        .to_owned(),
        rules: rules.clone(),
        seeds: seeds.clone(),
        runs,
        summary: summaries,
    };
    write(&out, &base, &plans, &file)?;
    if !args.quiet {
        println!(
            "{}",
            std::fs::read_to_string(out.join("compare.md")).unwrap_or_default()
        );
        println!("results in {}", out.display());
    }
    Ok(file)
}

/// One rule and seed over agent processes in lockstep: the `run` machinery on a
/// router of its own, results under `out/runs/<rule>-seed<seed>/`.
fn lockstep(
    args: &CompareOptions,
    swarm: &Swarm,
    selector: &str,
    rule: &str,
    seed: u64,
    out: &std::path::Path,
) -> Result<Vec<RunMeasure>> {
    let dir = out.join("runs").join(format!("{rule}-seed{seed}"));
    let options = crate::engine::RunOptions {
        config: args.config.clone(),
        scenario: selector.to_owned(),
        out: Some(dir.clone()),
        hang_timeout: std::time::Duration::from_secs(5),
        run_id: Some(format!("cmp{}-{rule}-{seed}", std::process::id())),
        quiet: true,
        ..Default::default()
    };
    let mut prepared = crate::engine::prepare(&options)?;
    prepared.swarm = swarm.clone();
    let rt = net::runtime(2)?;
    let reports = rt.block_on(async {
        let (session, endpoint) =
            crate::engine::open_router("tcp/127.0.0.1:0", swarm.n, None).await?;
        let r = crate::engine::run_on(
            &prepared,
            &session,
            &endpoint,
            crate::process::shutdown_signal(),
        )
        .await;
        let _ = tokio::time::timeout(std::time::Duration::from_secs(1), session.close()).await;
        r
    })?;
    prepared
        .plans
        .iter()
        .zip(&reports)
        .map(|(p, r)| measure::from_run(swarm, p, r, &dir.join(&p.name), seed))
        .collect()
}

fn write(
    out: &std::path::Path,
    swarm: &Swarm,
    plans: &[design::config::Plan],
    file: &CompareFile,
) -> Result<()> {
    let json = serde_json::to_string_pretty(file).context("serializing compare.json")?;
    let path = out.join("compare.json");
    std::fs::write(&path, json + "\n").with_context(|| format!("writing {}", path.display()))?;

    let leader: Vec<bool> = swarm.roles.iter().map(|r| *r == Role::Leader).collect();
    let mut md = format!(
        "# {}: triggering rules compared ({})\n\nSeeds {}; medians over seeds, ranges in \
         parentheses. ∫ error dt = Σₖ maxᵢ ‖pᵢ(tₖ) − (Γaᵢ + b)‖·dt; shortest gap = the \
         shortest time between two broadcasts of one agent.\n\n",
        file.config,
        file.mode,
        file.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    );
    let mut groups: Vec<String> = plans.iter().map(|p| p.name.clone()).collect();
    if plans.len() > 1 {
        groups.push("all".to_owned());
    }
    for g in &groups {
        let rows: Vec<RuleSummary> = file
            .summary
            .iter()
            .filter(|s| &s.scenario == g)
            .cloned()
            .collect();
        md.push_str(&format!("## {g}\n\n{}\n", summary::table(&rows)));
        md.push_str(&format!(
            "Median events per agent (L: leader):\n\n{}\n",
            summary::agent_table(&rows, &leader)
        ));
    }
    md.push_str("![events against the integrated formation error](tradeoff.png)\n");
    let path = out.join("compare.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;

    let points: Vec<TradeoffPoint> = file
        .runs
        .iter()
        .map(|r| TradeoffPoint {
            rule: r.rule.clone(),
            seed: r.seed,
            events: r.events_total as f64,
            error_integral: r.error_integral,
        })
        .collect();
    write_tradeoff(
        out,
        &format!("{}: events against ∫ error dt", file.config),
        &file.rules,
        &points,
    )?;
    Ok(())
}
