//! `--tolerance` (shared by `simulate` and `run`) and the design's warnings, printed
//! before a run starts so that a run that cannot form says so up front.

use design::config::Swarm;

/// Parses `--tolerance`: a number in (0, 1].
pub fn parse(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if x.is_finite() && x > 0.0 && x <= 1.0 {
        Ok(x)
    } else {
        Err(format!(
            "{s} is not in (0, 1] (a fraction of the formation's diameter)"
        ))
    }
}

/// Prints the design's warnings (for one scenario's duration) to stderr.
pub fn print_warnings(swarm: &Swarm) {
    for w in swarm.warnings(swarm.duration) {
        eprintln!("warning: {w}");
    }
}
