//! A recording's file and what it says of itself: one file per plan (its name),
//! the check that each can be written before anything runs, the metadata record,
//! `--record`'s help, and the virtual clock (ns of instant k).
//!
//! Why a leaf of its own: the live recording, the in-process one, the export and the
//! engine all need these, and none of them should import another for them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use design::config::{Plan, Swarm};
use record::RecordMeta;

/// `--record`'s help (run and simulate).
pub const RECORD_HELP: &str = "Record the run as an MCAP file (Foxglove, PlotJuggler): one \
channel per agent with its samples as they crossed the wire (the initial broadcast, then one \
per event), the positions, targets, edges and events decoded, each agent's states and \
adaptive parameters at the trace's rate, a summary and the run's metadata. With several plans \
(--scenario all, a chain) one file per plan, its name before the extension: run.mcap → \
run.nominal.mcap. Log time: k·dt from 0 in lockstep and simulate, the wall clock in real time; \
publish time: when the sample was sent. A path that cannot be written fails before anything \
runs";

/// What the metadata says of the initial broadcast.
pub const INITIAL_NOTE: &str = "each sample channel holds the agent's initial broadcast \
(instant 0, initial = true) and then one message per event: events_counted + 1";

/// The file of plan `name` when `plans` plans are recorded to `base`: `base` itself
/// for one plan, else the plan's name inserted before the extension
/// (`run.mcap` → `run.nominal.mcap`; a chain's `a+b` keeps its `+`).
pub fn plan_path(base: &Path, name: &str, plans: usize) -> PathBuf {
    if plans <= 1 {
        return base.to_path_buf();
    }
    let safe: String = name
        .chars()
        .map(|c| if c == '/' || c == '\\' { '_' } else { c })
        .collect();
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let file = match base.extension() {
        Some(ext) => format!("{stem}.{safe}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{safe}"),
    };
    base.with_file_name(file)
}

/// Checks that every plan's file can be created, before anything runs (and before
/// any agent process exists): the error names the path. A file that did not exist
/// is removed again.
pub fn check_writable(base: &Path, plans: &[Plan]) -> Result<()> {
    if base.as_os_str().is_empty() {
        bail!("--record: an empty path");
    }
    for p in plans {
        let path = plan_path(base, &p.name, plans.len());
        if path.is_dir() {
            bail!("cannot write the recording {}: a directory", path.display());
        }
        let existed = path.exists();
        std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("cannot write the recording {}", path.display()))?;
        if !existed {
            let _ = std::fs::remove_file(&path);
        }
    }
    Ok(())
}

/// The recording's metadata record and scene settings for one plan: scenario (the
/// plan), mode, rule, run id, the scenario file, dt, the instants, the agents.
pub fn meta(swarm: &Swarm, plan: &Plan, mode: &str, run_id: &str, config: &Path) -> RecordMeta {
    let leaders: Vec<u32> = swarm.leaders().map(|i| i as u32 + 1).collect();
    let metadata = BTreeMap::from([
        ("scenario".to_owned(), plan.name.clone()),
        ("mode".to_owned(), mode.to_owned()),
        ("rule".to_owned(), swarm.trigger_rule.name().to_owned()),
        ("run_id".to_owned(), run_id.to_owned()),
        ("config".to_owned(), config.display().to_string()),
        ("swarm".to_owned(), swarm.name.clone()),
        ("agents".to_owned(), swarm.n.to_string()),
        ("dt".to_owned(), format!("{:?}", swarm.dt)),
        ("steps".to_owned(), plan.steps.to_string()),
        (
            "leaders".to_owned(),
            leaders
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(","),
        ),
        ("wire_version".to_owned(), wire::VERSION.to_string()),
        ("initial_broadcast".to_owned(), INITIAL_NOTE.to_owned()),
        (
            "log_time".to_owned(),
            match mode {
                "realtime" => "Unix wall clock, ns".to_owned(),
                _ => "virtual: k·dt from 0, ns".to_owned(),
            },
        ),
    ]);
    let mut meta = RecordMeta::new(metadata);
    meta.leaders = leaders;
    // The frame of `--foxglove`'s live scene (`foxglove::channels::FRAME_ID`), so that
    // one Foxglove layout shows both.
    meta.frame_id = "formation".to_owned();
    meta.radius = radius(swarm, plan);
    meta
}

/// A sphere's radius: 2.5 % of the first target formation's extent.
fn radius(swarm: &Swarm, plan: &Plan) -> f64 {
    let Some(s) = plan
        .segments
        .first()
        .and_then(|s| swarm.scenarios.get(s.scenario))
    else {
        return 0.1;
    };
    let pts: Vec<record::Point> = s
        .targets
        .iter()
        .map(|t| record::export::position(swarm, t.as_slice()))
        .collect();
    let mut extent: f64 = 0.0;
    for c in 0..3 {
        let lo = pts.iter().map(|p| p[c]).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|p| p[c]).fold(f64::NEG_INFINITY, f64::max);
        if hi > lo {
            extent = extent.max(hi - lo);
        }
    }
    if extent.is_finite() && extent > 0.0 {
        0.025 * extent
    } else {
        0.1
    }
}

/// ns of instant `k` at `dt` seconds per instant, times `scale` (1/speedup).
pub fn instant_ns(k: u64, dt: f64, scale: f64) -> u64 {
    (k as f64 * dt * scale * 1e9).round() as u64
}

#[cfg(test)]
mod tests {
    use super::plan_path;
    use std::path::{Path, PathBuf};

    #[test]
    fn one_file_per_plan() {
        let base = Path::new("out/run.mcap");
        assert_eq!(plan_path(base, "nominal", 1), PathBuf::from("out/run.mcap"));
        assert_eq!(
            plan_path(base, "nominal", 2),
            PathBuf::from("out/run.nominal.mcap")
        );
        assert_eq!(
            plan_path(Path::new("rec"), "a+b", 3),
            PathBuf::from("rec.a+b")
        );
    }
}
