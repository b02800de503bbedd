//! The plans of one `run` command, one after the other, each on a fresh swarm of
//! agent processes with its own keys (`<run>` alone, or `<run>-<k>` when there are
//! several): `run.json` for other tools, the table against the paper, the timings.

use std::path::Path;

use anyhow::{Context, Result};
use report::{event_table, Report};

use super::plan::{self, Timings};
use super::router::RunInfo;
use super::Prepared;
use crate::output;

pub async fn run_plans(
    prepared: &Prepared,
    session: &zenoh::Session,
    endpoint: &str,
) -> Result<Vec<Report>> {
    let out = &prepared.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut opts = prepared.options.clone();
    opts.endpoint = endpoint.to_owned();
    let plans = &prepared.plans;
    let names: Vec<String> = plans.iter().map(|p| p.name.clone()).collect();
    let mut reports = Vec::with_capacity(plans.len());
    let mut entries = Vec::with_capacity(plans.len());
    for (idx, p) in plans.iter().enumerate() {
        let run_id = if plans.len() == 1 {
            prepared.base_run_id.clone()
        } else {
            format!("{}-{}", prepared.base_run_id, idx + 1)
        };
        let dir = output::scenario_dir(out, &p.name)?;
        let mut info = RunInfo {
            run_id,
            base_run_id: prepared.base_run_id.clone(),
            endpoint: endpoint.to_owned(),
            pid: std::process::id(),
            config: opts.config.clone(),
            scenario: p.name.clone(),
            mode: prepared.mode_name(),
            plan_index: idx,
            plans: names.clone(),
            dir: dir.clone(),
            state: "starting",
            agent_pids: Vec::new(),
            agent_incarnations: Vec::new(),
            coordinator_source: wire::listener::source_hex(&net::session_source(session)),
            agent_sources: Vec::new(),
            agent_hosts: Vec::new(),
            web: prepared.web.clone(),
            foxglove: prepared.foxglove.clone(),
        };
        let (report, figures, t) =
            plan::execute(session, &opts, &prepared.swarm, p, &mut info, out)
                .await
                .with_context(|| format!("scenario {}", p.name))?;
        write_timings(&dir, &t)?;
        if !prepared.quiet {
            println!("{}", event_table(&report));
            println!("{}", summary(&report, &t));
            if let Some(pace) = &report.pace {
                println!("{}", report::pace_line(pace));
            }
            for p in &report.latency_by_host_pair {
                println!(
                    "sample latency {} → {}: p50 {:.0} µs, p99 {:.0} µs ({} samples)",
                    p.from_host, p.to_host, p.p50_us, p.p99_us, p.samples
                );
            }
            println!();
        }
        entries.push(crate::figures::SummaryEntry {
            report: report.clone(),
            figures,
        });
        reports.push(report);
    }
    let summary = crate::figures::write_summary(out, &prepared.swarm, &entries)?;
    if !prepared.quiet {
        println!(
            "results in {} (summary: {})",
            out.display(),
            summary.display()
        );
    }
    Ok(reports)
}

/// One line: processes, readiness, pace, traffic.
fn summary(report: &Report, t: &Timings) -> String {
    let samples: u64 = report
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref().map(|w| w.events_counted))
        .sum();
    let control = report.control.as_ref().map_or(0, |c| c.sent + c.received);
    let wires: Vec<_> = report
        .agents
        .iter()
        .filter_map(|a| a.wire.as_ref())
        .collect();
    let cpu_ms = 1e3 * wires.iter().map(|w| w.cpu_s).sum::<f64>() / wires.len().max(1) as f64;
    let mut private: Vec<u64> = wires.iter().filter_map(|w| w.private_kib).collect();
    private.sort_unstable();
    let private = private.get(private.len() / 2).map_or(String::new(), |p| {
        format!(", {:.1} MB private memory (median)", *p as f64 / 1024.0)
    });
    format!(
        "{} agent processes ready in {:.0} ms (spawned in {:.0}); {} instants in {:.3} s \
         ({:.0} steps/s); \
         {samples} samples and {control} control messages on the wire; per agent \
         {cpu_ms:.0} ms CPU (mean){private}",
        report.agents.len(),
        t.ready.as_secs_f64() * 1e3,
        t.spawn.as_secs_f64() * 1e3,
        report.steps,
        t.run.as_secs_f64(),
        report.steps as f64 / t.run.as_secs_f64().max(1e-9),
    )
}

/// `runtime.json` beside the report: how long the swarm took to be ready and to run,
/// and the samples' latency at the coordinator.
fn write_timings(dir: &Path, t: &Timings) -> Result<()> {
    let v = serde_json::json!({
        "spawn_ms": t.spawn.as_secs_f64() * 1e3,
        "ready_ms": t.ready.as_secs_f64() * 1e3,
        "run_s": t.run.as_secs_f64(),
        "wall_s": t.wall.as_secs_f64(),
        "coordinator_latency_p50_us": t.latency_us.map(|l| l.0),
        "coordinator_latency_p99_us": t.latency_us.map(|l| l.1),
    });
    let path = dir.join("runtime.json");
    std::fs::write(&path, format!("{v:#}\n")).with_context(|| format!("writing {}", path.display()))
}
