//! `--faults kill=2/min,stop=1/min,hang=1/min,loss=1/min`: which faults a chaos run
//! injects and how often, parsed with errors naming the bad entry.
//!
//! Why this exists: the kinds and their help texts are listed once, here, for the
//! parser, the error messages, `chaos --help` and `chaos.json`.

use serde::Serialize;

/// A fault the chaos run can inject.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultKind {
    /// SIGKILL of an agent: the restart machinery starts a replacement.
    Kill,
    /// SIGSTOP, then SIGCONT well within the hang timeout: survived, no restart.
    Stop,
    /// SIGSTOP for longer than the hang timeout: detected as a hang, the agent is
    /// killed and restarted.
    Hang,
    /// A loss burst on every link: drawn from the seed before the run and put in the
    /// channel model of every agent's slice (and of the reference).
    Loss,
}

impl FaultKind {
    pub const ALL: [FaultKind; 4] = [
        FaultKind::Kill,
        FaultKind::Stop,
        FaultKind::Hang,
        FaultKind::Loss,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Kill => "kill",
            FaultKind::Stop => "stop",
            FaultKind::Hang => "hang",
            FaultKind::Loss => "loss",
        }
    }

    /// Whether the engine must restart the agent (a kill or a detected hang).
    pub fn restarts(self) -> bool {
        matches!(self, FaultKind::Kill | FaultKind::Hang)
    }

    /// Whether it strikes one agent's process (a signal), not the channel model.
    pub fn strikes_a_process(self) -> bool {
        self != FaultKind::Loss
    }
}

/// Kinds of the issue that this command does not inject, and why (said in the error).
const NOT_INJECTED: &[(&str, &str)] = &[
    (
        "link",
        "links between network namespaces (host daemons) are not driven by chaos yet",
    ),
    (
        "host",
        "host daemons are not driven by chaos yet (restarts are local only)",
    ),
];

/// One entry of `--faults`: a kind and its mean rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultRate {
    pub kind: FaultKind,
    pub per_minute: f64,
}

/// A bad `--faults` value, naming the entry.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpecError {
    #[error("--faults is empty: give e.g. kill=2/min,stop=1/min,hang=1/min")]
    Empty,
    #[error("--faults entry {entry:?}: unknown fault {kind:?} (known: {known})")]
    Unknown {
        entry: String,
        kind: String,
        known: String,
    },
    #[error("--faults entry {entry:?}: {kind} faults are not injected: {why}")]
    NotInjected {
        entry: String,
        kind: String,
        why: String,
    },
    #[error(
        "--faults entry {entry:?}: rate {rate:?} is not N/s, N/min or N/h with a number N > 0"
    )]
    Rate { entry: String, rate: String },
    #[error("--faults entry {entry:?}: {kind} is given twice")]
    Twice { entry: String, kind: String },
}

/// The known kinds, for error messages and help.
pub fn known() -> String {
    FaultKind::ALL.map(FaultKind::name).join(", ")
}

/// Parses `kind[=N/unit]` entries separated by commas (a kind alone: 1/min).
pub fn parse_faults(s: &str) -> Result<Vec<FaultRate>, SpecError> {
    let mut out: Vec<FaultRate> = Vec::new();
    for entry in s.split(',').map(str::trim).filter(|e| !e.is_empty()) {
        let (name, rate) = match entry.split_once('=') {
            Some((n, r)) => (n.trim(), Some(r.trim())),
            None => (entry, None),
        };
        let Some(kind) = FaultKind::ALL.into_iter().find(|k| k.name() == name) else {
            if let Some((_, why)) = NOT_INJECTED.iter().find(|(n, _)| *n == name) {
                return Err(SpecError::NotInjected {
                    entry: entry.to_owned(),
                    kind: name.to_owned(),
                    why: (*why).to_owned(),
                });
            }
            return Err(SpecError::Unknown {
                entry: entry.to_owned(),
                kind: name.to_owned(),
                known: known(),
            });
        };
        let per_minute = match rate {
            None => 1.0,
            Some(r) => parse_rate(r).ok_or_else(|| SpecError::Rate {
                entry: entry.to_owned(),
                rate: r.to_owned(),
            })?,
        };
        if out.iter().any(|f| f.kind == kind) {
            return Err(SpecError::Twice {
                entry: entry.to_owned(),
                kind: name.to_owned(),
            });
        }
        out.push(FaultRate { kind, per_minute });
    }
    if out.is_empty() {
        return Err(SpecError::Empty);
    }
    Ok(out)
}

/// `N/s`, `N/min`, `N/h` as a rate per minute.
fn parse_rate(r: &str) -> Option<f64> {
    let (n, unit) = r.split_once('/')?;
    let n: f64 = n.trim().parse().ok()?;
    let per = match unit.trim() {
        "s" | "sec" => 60.0,
        "min" | "m" => 1.0,
        "h" | "hour" => 1.0 / 60.0,
        _ => return None,
    };
    (n.is_finite() && n > 0.0).then_some(n * per)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_rates_and_names_bad_entries() {
        let f = parse_faults("kill=2/min, stop=1/s,hang,loss=3/h").unwrap();
        assert_eq!(f.len(), 4);
        assert_eq!(f[3].kind, FaultKind::Loss);
        assert!((f[3].per_minute - 0.05).abs() < 1e-12);
        assert_eq!(f[1].per_minute, 60.0);
        assert_eq!(f[2].per_minute, 1.0);
        let e = parse_faults("kill=2/min,kil=1/min")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("\"kil=1/min\"") && e.contains("kill, stop, hang, loss"),
            "{e}"
        );
        let e = parse_faults("kill=fast").unwrap_err().to_string();
        assert!(e.contains("\"kill=fast\""), "{e}");
        let e = parse_faults("kill=-1/min").unwrap_err().to_string();
        assert!(e.contains("\"-1/min\""), "{e}");
        let e = parse_faults("link=1/min").unwrap_err().to_string();
        assert!(
            e.contains("not injected") && e.contains("\"link=1/min\""),
            "{e}"
        );
        assert!(parse_faults(" , ").is_err());
        assert!(parse_faults("kill,kill").is_err());
    }
}
