//! What a run leaves on disk, the same for `simulate` and `run`:
//! `DIR/<scenario>/report.json` and `events.csv` (one line per event: agent,
//! instant, time); `trace.csv` is streamed while the run goes (`control::trace`).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use report::Report;

/// The directory of one scenario's results (created).
pub fn scenario_dir(out: &Path, scenario: &str) -> Result<PathBuf> {
    let dir = out.join(scenario);
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

pub fn write_report(dir: &Path, report: &Report) -> Result<PathBuf> {
    let path = dir.join("report.json");
    let text = serde_json::to_string_pretty(report).context("serializing the report")?;
    fs::write(&path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// `events.csv`: `agent,k,t` for every event, agents in id order, instants ascending.
pub fn write_events(dir: &Path, events: &[Vec<u64>], dt: f64) -> Result<PathBuf> {
    use std::fmt::Write;
    let path = dir.join("events.csv");
    let mut s = String::from("agent,k,t\n");
    for (i, ev) in events.iter().enumerate() {
        for &k in ev {
            let _ = writeln!(s, "{},{},{}", i + 1, k, k as f64 * dt);
        }
    }
    fs::write(&path, s).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// The `run.json` beside a scenario's result directory (what `run` leaves in its
/// `--out`), parsed.
pub fn run_json_beside(run_dir: &Path) -> Result<serde_json::Value> {
    let run_json = run_dir
        .parent()
        .map(|p| p.join("run.json"))
        .unwrap_or_else(|| PathBuf::from("run.json"));
    let text = fs::read_to_string(&run_json).with_context(|| {
        format!(
            "reading {} (pass --config FILE for a run without one, e.g. from simulate)",
            run_json.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", run_json.display()))
}

/// A finished run's scenario file: `config`, else run.json's `config` beside
/// `run_dir` (`replay`, `export`).
pub fn config_of_run(run_dir: &Path, config: Option<&Path>) -> Result<PathBuf> {
    if let Some(c) = config {
        return Ok(c.to_path_buf());
    }
    let v = run_json_beside(run_dir)?;
    v["config"]
        .as_str()
        .map(PathBuf::from)
        .with_context(|| format!("the run.json beside {} names no config", run_dir.display()))
}

/// A scenario's `report.json`, read back.
pub fn read_report(dir: &Path) -> Result<Report> {
    let path = dir.join("report.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// `out/<config name>`, where a command writes without `--out`.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
