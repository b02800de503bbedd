//! `--faults kill=2/min,stop=1/min,hang=1/min,loss=1/min,link=1/min,host=1/min`: which
//! faults a chaos run injects and how often, parsed with errors naming the bad entry
//! (`link` and `host` need host daemons: `--hosts-netns`, checked by `drive.rs`).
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
    /// A host's veth link taken down, then up: alternately shorter than the hang
    /// timeout (survived by TCP, nothing restarted) and longer (the host's agents
    /// found silent, killed there and restarted once it is reachable).
    Link,
    /// A host daemon SIGKILLed (its agents die with it), started again after a
    /// delay: every agent of it restarted there once its token is back.
    Host,
}

impl FaultKind {
    pub const ALL: [FaultKind; 6] = [
        FaultKind::Kill,
        FaultKind::Stop,
        FaultKind::Hang,
        FaultKind::Loss,
        FaultKind::Link,
        FaultKind::Host,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Kill => "kill",
            FaultKind::Stop => "stop",
            FaultKind::Hang => "hang",
            FaultKind::Loss => "loss",
            FaultKind::Link => "link",
            FaultKind::Host => "host",
        }
    }

    /// Whether the engine may restart agents for it (a kill, a detected hang, a
    /// host lost, a link down for longer than the hang timeout).
    pub fn restarts(self) -> bool {
        matches!(
            self,
            FaultKind::Kill | FaultKind::Hang | FaultKind::Host | FaultKind::Link
        )
    }

    /// Whether it strikes one agent's process (a signal), not the channel model
    /// nor a host.
    pub fn strikes_a_process(self) -> bool {
        matches!(self, FaultKind::Kill | FaultKind::Stop | FaultKind::Hang)
    }

    /// Whether it strikes a host (its daemon or its link): needs `--hosts-netns`.
    pub fn strikes_a_host(self) -> bool {
        matches!(self, FaultKind::Link | FaultKind::Host)
    }
}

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
    #[error(
        "--faults entry {entry:?}: {kind} faults strike host daemons: give --hosts-netns K \
         (K ≥ 2 host daemons in network namespaces)"
    )]
    NeedsHosts { entry: String, kind: String },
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

/// `rates` checked against the hosts a run has: `link` and `host` need
/// `--hosts-netns` (at least two host daemons: one left up while another is down).
pub fn check_hosts(rates: &[FaultRate], hosts: Option<usize>) -> Result<(), SpecError> {
    match rates.iter().find(|r| r.kind.strikes_a_host()) {
        Some(r) if hosts.is_none_or(|k| k < 2) => Err(SpecError::NeedsHosts {
            entry: format!("{}={}/min", r.kind.name(), r.per_minute),
            kind: r.kind.name().to_owned(),
        }),
        _ => Ok(()),
    }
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
            e.contains("\"kil=1/min\"") && e.contains("kill, stop, hang, loss, link, host"),
            "{e}"
        );
        let e = parse_faults("kill=fast").unwrap_err().to_string();
        assert!(e.contains("\"kill=fast\""), "{e}");
        let e = parse_faults("kill=-1/min").unwrap_err().to_string();
        assert!(e.contains("\"-1/min\""), "{e}");
        assert!(parse_faults(" , ").is_err());
        assert!(parse_faults("kill,kill").is_err());
    }

    #[test]
    fn link_and_host_are_parsed_and_need_hosts() {
        let f = parse_faults("link=2/min,host,kill=1/min").unwrap();
        assert_eq!(f[0].kind, FaultKind::Link);
        assert_eq!(f[0].per_minute, 2.0);
        assert_eq!(f[1].kind, FaultKind::Host);
        assert_eq!(f[1].per_minute, 1.0);
        assert!(f[0].kind.strikes_a_host() && f[1].kind.restarts());
        assert!(!f[0].kind.strikes_a_process() && f[2].kind.strikes_a_process());
        assert!(check_hosts(&f, Some(2)).is_ok());
        for hosts in [None, Some(1)] {
            let e = check_hosts(&f, hosts).unwrap_err().to_string();
            assert!(
                e.contains("--hosts-netns") && e.contains("\"link=2/min\""),
                "{e}"
            );
        }
        let agents_only = parse_faults("kill,stop").unwrap();
        assert!(check_hosts(&agents_only, None).is_ok());
        let e = parse_faults("host=x").unwrap_err().to_string();
        assert!(e.contains("\"host=x\""), "{e}");
    }
}
