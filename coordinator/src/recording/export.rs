//! `coordinator export RUN_DIR --mcap FILE`: a finished `run`'s recording from its
//! traces (`record::export`), the scenario found as `replay` finds it.
//!
//! Why this exists: a run without `--record` still leaves everything needed to open
//! it in Foxglove; this finds the scenario file, the plan, the rule and the run id
//! the run used, so that the command stays one call.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use design::config::Swarm;
use record::export::{ExportOptions, Exported};

use super::frames::MAX_FRAMES;

/// Exports `run_dir` (a scenario's result directory) to `out`; the file's path and
/// what it holds. `config`: the scenario file, default run.json's beside `run_dir`.
pub fn export_dir(
    run_dir: &Path,
    config: Option<&Path>,
    out: &Path,
) -> Result<(PathBuf, Exported)> {
    let report = crate::output::read_report(run_dir)?;
    let config = crate::output::config_of_run(run_dir, config)?;
    let mut swarm =
        Swarm::load(&config).with_context(|| format!("loading {}", config.display()))?;
    if swarm.trigger_rule.name() != report.rule {
        swarm
            .set_rule(&report.rule)
            .with_context(|| format!("the rule {:?} of report.json", report.rule))?;
    }
    let plan = crate::web::layout::plan_named(&swarm, &report.scenario)
        .with_context(|| format!("{} has no plan {:?}", config.display(), report.scenario))?;
    if report.agents.len() != swarm.n {
        bail!(
            "report.json has {} agents, {} has {}",
            report.agents.len(),
            config.display(),
            swarm.n
        );
    }
    let run_id = run_id_of(run_dir, &report.scenario).unwrap_or_else(|| "export".to_owned());
    super::files::check_writable(out, std::slice::from_ref(&plan))?;
    let mut meta = super::files::meta(&swarm, &plan, &report.mode, &run_id, &config);
    meta.metadata
        .insert("exported_from".to_owned(), run_dir.display().to_string());
    meta.metadata.insert(
        "publish_time".to_owned(),
        "re-encoded from the traces: publish time = log time = k·dt".to_owned(),
    );
    let opts = ExportOptions {
        start_ns: 0,
        run_id,
        frame_every: (report.steps as u64 + 1).div_ceil(MAX_FRAMES).max(1) as usize,
    };
    let exported = record::export::export_run(run_dir, &swarm, &plan, out, meta, &opts)
        .with_context(|| format!("exporting {} to {}", run_dir.display(), out.display()))?;
    Ok((out.to_path_buf(), exported))
}

/// The run id of plan `scenario` from the run.json beside `run_dir`: the base id
/// alone for a single plan, else `<base>-<k>` (as `run` names them).
fn run_id_of(run_dir: &Path, scenario: &str) -> Option<String> {
    let v = crate::output::run_json_beside(run_dir).ok()?;
    let base = v["base_run_id"].as_str()?;
    let plans = v["plans"].as_array()?;
    let idx = plans.iter().position(|p| p.as_str() == Some(scenario))?;
    Some(if plans.len() == 1 {
        base.to_owned()
    } else {
        format!("{base}-{}", idx + 1)
    })
}
