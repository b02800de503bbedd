//! What the benchmarks share: medians, reading the JSON files a run leaves, and
//! generating a large formation.

use std::path::Path;
use std::process::Command;

use report::Report;
use serde_json::Value;

pub fn median(xs: &mut [f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

pub fn json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

pub fn report(path: &Path) -> Result<Report, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// `coordinator generate --agents n --seed 7 --force [extra] -o path` through `cmd`
/// (the benchmark's coordinator command): what it printed, stdout then stderr.
#[allow(dead_code)]
pub fn generate(mut cmd: Command, n: usize, extra: &[&str], path: &Path) -> Result<String, String> {
    let out = cmd
        .args([
            "generate",
            "--agents",
            &n.to_string(),
            "--seed",
            "7",
            "--force",
        ])
        .args(extra)
        .arg("-o")
        .arg(path)
        .output()
        .map_err(|e| format!("generate: {e}"))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(format!("generate: {}", stderr.trim()));
    }
    Ok(format!("{}{stderr}", String::from_utf8_lossy(&out.stdout)))
}
