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

/// `out/<config name>`, where a command writes without `--out`.
pub fn default_out(name: &str) -> PathBuf {
    Path::new("out").join(name)
}
