//! The in-process reference run of one plan: every agent's node stepped on the
//! control core in one process ([`control::reference::Reference`]), traces recorded,
//! the report built; and, for a swarm on a non-linear plant, the same plan on the
//! linear plant (1) beside it.
//!
//! Why this exists: `simulate` is this run; `run` and `compare` need the linear
//! plant's comparison after their own runs, and the tests and figures need a plan's
//! reference traces. One module that none of the commands owns serves all of them.
//!
//! The linear comparison: the paper replaces its Case 2 unicycles (56) by the double
//! integrators they are feedback-linearized to. A run on the vehicles themselves is
//! worth reading only beside the run the linearization promised: same design, same
//! initial states, same targets, the linear plant. That run is in process (a few
//! milliseconds for Case 2), in every mode, so `report.json`, the printed table and
//! the `vehicles` figure can put the two side by side.

use std::path::Path;
use std::time::Instant;

use crate::recording::in_process::InProcess;
use anyhow::{Context, Result};
use control::plant::PlantModel;
use control::reference::Reference;
use control::trace::{AgentTrace, Recorder, SwarmCsv, TraceMeta};
use design::config::{Plan, Swarm};
use report::{build_report, max_error, targets_at, LinearComparison, Report, Tracker};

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
        None,
    )
}

/// [`simulate_plan`], advancing `progress` by one per instant; with `trace`, every
/// `trace.1`-th instant is streamed to the CSV file `trace.0` as it is computed;
/// `tolerance` (relative to the formation's diameter) judges whether it formed;
/// `recording` (`simulate --record`) gets every broadcast and every trace row.
pub fn simulate_plan_with(
    swarm: &Swarm,
    plan: &Plan,
    progress: &indicatif::ProgressBar,
    trace: Option<(&Path, u64)>,
    tolerance: f64,
    mut recording: Option<&mut InProcess<'_>>,
) -> Result<Simulated> {
    if swarm.plant.is_external() {
        anyhow::bail!(
            "[plant] model = \"external\": the vehicles live outside this process; \
             run it with `coordinator run` and their plant processes (docs/plant.md)"
        );
    }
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
    if let Some(r) = &mut recording {
        r.initial(&sim)?;
    }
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
        if let Some(r) = &mut recording {
            r.broadcasts(&sim, k)?;
            r.row(&sim, k, false)?;
        }
        sim.advance()?;
        if sim.k % 64 == 0 {
            progress.set_position(sim.k as u64);
        }
    }
    progress.finish_and_clear();
    record(&sim, steps, &vec![false; swarm.n], true)?;
    if let Some(r) = &mut recording {
        r.row(&sim, steps, true)?;
    }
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

/// For a swarm on a non-linear plant: simulates `plan` on the linear plant, records
/// its final errors and events in `report.linear_plant` and returns its traces (for
/// the figures). None, and nothing changed, on the linear plant.
pub fn linear_comparison(
    swarm: &Swarm,
    plan: &Plan,
    report: &mut Report,
) -> Result<Option<Vec<AgentTrace>>> {
    if swarm.plant == PlantModel::default() {
        return Ok(None);
    }
    let linear = swarm.with_plant(PlantModel::default());
    let sim = simulate_plan(&linear, plan).context("simulating the linear plant for comparison")?;
    let r = &sim.report;
    report.linear_plant = Some(LinearComparison {
        final_leader_error: r.final_leader_error,
        final_follower_error: r.final_follower_error,
        final_stress_error: r.final_stress_error,
        events: r.total_events(),
    });
    Ok(Some(sim.traces))
}
