//! The scale bench against another build of the coordinator (`AFFINE_BASELINE=BIN`):
//! the same generated file run by this build and by BIN, alternately, in one
//! process, so that a change to the runtime is measured against what it replaced on
//! the same machine at the same moment.
//!
//! Per binary, lockstep instants per second and agent CPU per agent-instant, and in
//! real time agent CPU per tick and the agents' sample latency p50/p99 (medians over
//! agents); medians over the repeats, and this build ÷ the baseline.

use std::path::Path;

use crate::support::median;

/// What one binary did on one size.
#[derive(Default)]
pub struct Figures {
    pub instants_per_s: Vec<f64>,
    pub lock_cpu_us: Vec<f64>,
    pub rt_cpu_us: Vec<f64>,
    pub p50_us: Vec<f64>,
    pub p99_us: Vec<f64>,
}

/// The binary to compare with, if any.
pub fn binary() -> Option<std::path::PathBuf> {
    std::env::var_os("AFFINE_BASELINE").map(Into::into)
}

/// Runs `measure(bin, round)` for this build and the baseline, alternating,
/// `repeats` times each, and prints the medians and the ratios.
pub fn compare(
    n: usize,
    this: &Path,
    baseline: &Path,
    repeats: usize,
    mut measure: impl FnMut(&Path, &str, &mut Figures) -> Result<(), String>,
) -> Result<(), String> {
    let (mut new, mut old) = (Figures::default(), Figures::default());
    for round in 0..repeats {
        // Alternate which goes first, so that a drift of the machine hits both.
        // A run that fails (an overloaded machine) is said and left out.
        let mut one = |bin: &Path, tag: String, f: &mut Figures| {
            if let Err(e) = measure(bin, &tag, f) {
                println!("    {tag} ({}): the run failed: {e}", bin.display());
            }
        };
        if round % 2 == 0 {
            one(this, format!("new{round}"), &mut new);
            one(baseline, format!("base{round}"), &mut old);
        } else {
            one(baseline, format!("base{round}"), &mut old);
            one(this, format!("new{round}"), &mut new);
        }
    }
    let row = |name: &str, a: &mut Vec<f64>, b: &mut Vec<f64>, unit: &str| {
        let (a, b) = (median(a), median(b));
        println!(
            "    {name}: this build {a:.1} {unit}, baseline {b:.1} {unit} (this ÷ baseline {:.3})",
            a / b
        );
    };
    println!(
        "  against the baseline {} (n = {n}, {repeats} runs each, alternating; medians):",
        baseline.display()
    );
    row(
        "lockstep pace",
        &mut new.instants_per_s,
        &mut old.instants_per_s,
        "instants/s",
    );
    row(
        "lockstep agent CPU",
        &mut new.lock_cpu_us,
        &mut old.lock_cpu_us,
        "µs per agent-instant",
    );
    row(
        "real-time agent CPU",
        &mut new.rt_cpu_us,
        &mut old.rt_cpu_us,
        "µs per tick",
    );
    row(
        "real-time latency p50",
        &mut new.p50_us,
        &mut old.p50_us,
        "µs",
    );
    row(
        "real-time latency p99",
        &mut new.p99_us,
        &mut old.p99_us,
        "µs",
    );
    Ok(())
}
