//! Every Zenoh key expression of the project, built in this one place.
//!
//! Layout, for a run id `<run>` and a 1-based agent id `<id>`:
//! - `affine/<run>/agent/<id>/sample`   an agent's samples, published only at its events;
//! - `affine/<run>/agent/<id>/status`   an agent's status messages to the coordinator;
//! - `affine/<run>/ctl`                 the coordinator's broadcast control (start, step, stop);
//! - `affine/<run>/ctl/agent/<id>`      control addressed to one agent (its target);
//! - `affine/<run>/alive/agent/<id>`    an agent's liveliness token (its "ready");
//! - `affine/<run>/alive/coordinator`   the coordinator's liveliness token;
//! - `affine/<run>/slice/<id>`          an agent's part of the scenario (a query the
//!   coordinator answers);
//! - `affine/<run>/plant/<id>/measurement` an external plant's measurement of agent
//!   `<id>`'s vehicle (`docs/plant.md`);
//! - `affine/<run>/plant/<id>/input`    agent `<id>`'s input uᵢ to its external plant;
//! - `affine/@hosts/<name>/alive`      a host daemon's liveliness token;
//! - `affine/@hosts/<name>/ctl`        the host's queryable (spawn, stop, fetch);
//! - `affine/@hosts/<name>/events`     what the host reports (its agents' exits).
//!
//! `@hosts` is a verbatim chunk: no wildcard matches it, so no run's `affine/*/…`
//! subscription (a monitor's, a stranger's) sees the hosts' traffic.
//!
//! Plain strings: this module does not depend on zenoh.

/// Root of every key of the project.
pub const ROOT: &str = "affine";

/// Keys of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunKeys {
    run: String,
}

impl RunKeys {
    /// `run` must be a single key chunk: non-empty, without `/`, `*`, `$`, `?`, `#`.
    pub fn new(run: &str) -> Result<RunKeys, String> {
        if run.is_empty()
            || run
                .chars()
                .any(|c| matches!(c, '/' | '*' | '$' | '?' | '#') || c.is_whitespace())
        {
            return Err(format!(
                "run id {run:?} must be non-empty and contain no '/', '*', '$', '?', '#' or spaces"
            ));
        }
        Ok(RunKeys {
            run: run.to_owned(),
        })
    }

    pub fn run(&self) -> &str {
        &self.run
    }

    pub fn sample(&self, id: usize) -> String {
        format!("{ROOT}/{}/agent/{id}/sample", self.run)
    }

    pub fn status(&self, id: usize) -> String {
        format!("{ROOT}/{}/agent/{id}/status", self.run)
    }

    /// Everything the agents publish: samples and status.
    pub fn all_agents(&self) -> String {
        format!("{ROOT}/{}/agent/**", self.run)
    }

    /// All sample keys.
    pub fn all_samples(&self) -> String {
        format!("{ROOT}/{}/agent/*/sample", self.run)
    }

    pub fn control(&self) -> String {
        format!("{ROOT}/{}/ctl", self.run)
    }

    pub fn control_for(&self, id: usize) -> String {
        format!("{ROOT}/{}/ctl/agent/{id}", self.run)
    }

    /// Agent `id`'s liveliness token, declared by its session `session` (32 hex
    /// digits, `listener::source_hex`): one key per incarnation, so a replacement's
    /// token is never a twin of its predecessor's (a router shows a key alive while
    /// any token on it lives, and would hide the replacement's until the old one's
    /// session is gone).
    pub fn alive_agent(&self, id: usize, session: &str) -> String {
        format!("{ROOT}/{}/alive/agent/{id}/{session}", self.run)
    }

    pub fn alive_agents(&self) -> String {
        format!("{ROOT}/{}/alive/agent/*/*", self.run)
    }

    /// Where agent `id` asks for its slice of the scenario.
    pub fn slice(&self, id: usize) -> String {
        format!("{ROOT}/{}/slice/{id}", self.run)
    }

    /// Every slice key (the coordinator's queryable).
    pub fn all_slices(&self) -> String {
        format!("{ROOT}/{}/slice/*", self.run)
    }

    /// Where agent `id`'s external plant publishes its measurements.
    pub fn plant_measurement(&self, id: usize) -> String {
        format!("{ROOT}/{}/plant/{id}/measurement", self.run)
    }

    /// Where agent `id` publishes its input to its external plant.
    pub fn plant_input(&self, id: usize) -> String {
        format!("{ROOT}/{}/plant/{id}/input", self.run)
    }

    pub fn alive_coordinator(&self) -> String {
        format!("{ROOT}/{}/alive/coordinator", self.run)
    }

    /// Every liveliness token of the run: the coordinator's and the agents'.
    pub fn all_alive(&self) -> String {
        format!("{ROOT}/{}/alive/**", self.run)
    }
}

/// Keys of one host daemon (`coordinator host --name <name>`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostKeys {
    name: String,
}

impl HostKeys {
    /// `name` must pass [`crate::vocab::check_host_name`].
    pub fn new(name: &str) -> Result<HostKeys, String> {
        crate::vocab::check_host_name(name)?;
        Ok(HostKeys {
            name: name.to_owned(),
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn alive(&self) -> String {
        format!("{ROOT}/@hosts/{}/alive", self.name)
    }

    pub fn ctl(&self) -> String {
        format!("{ROOT}/@hosts/{}/ctl", self.name)
    }

    pub fn events(&self) -> String {
        format!("{ROOT}/@hosts/{}/events", self.name)
    }
}

/// Every host daemon's liveliness token.
pub fn all_hosts_alive() -> String {
    format!("{ROOT}/@hosts/*/alive")
}

/// The host name of a host's liveliness token.
pub fn parse_host_alive(key: &str) -> Option<&str> {
    key.strip_prefix(ROOT)?
        .strip_prefix("/@hosts/")?
        .strip_suffix("/alive")
        .filter(|n| crate::vocab::check_host_name(n).is_ok())
}

/// The sample keys of every run (for an observer that does not know the run id).
pub fn any_run_samples() -> String {
    format!("{ROOT}/*/agent/*/sample")
}

/// The liveliness tokens of every run.
pub fn any_run_alive() -> String {
    format!("{ROOT}/*/alive/**")
}

/// The run id of any key of the project (`affine/<run>/...`).
pub fn parse_run(key: &str) -> Option<&str> {
    let mut parts = key.split('/');
    (parts.next()? == ROOT).then(|| parts.next()).flatten()
}

/// Whether `key` is a coordinator's liveliness token.
pub fn is_alive_coordinator(key: &str) -> bool {
    key.ends_with("/alive/coordinator")
}

/// Parses `affine/<run>/agent/<id>/<kind>` into (id, kind).
pub fn parse_agent_key(key: &str) -> Option<(String, usize, String)> {
    let mut parts = key.split('/');
    if parts.next()? != ROOT {
        return None;
    }
    let run = parts.next()?.to_owned();
    if parts.next()? != "agent" {
        return None;
    }
    let id: usize = parts.next()?.parse().ok()?;
    let kind = parts.next()?.to_owned();
    if parts.next().is_some() || id == 0 {
        return None;
    }
    Some((run, id, kind))
}

/// How the coordinator's refusal of a slice query begins (an unknown agent id): an
/// agent that gets it stops at once instead of asking again.
pub const SLICE_REFUSAL: &str = "no agent at";

/// Parses `affine/<run>/slice/<id>` into the id.
pub fn parse_slice_key(key: &str) -> Option<usize> {
    let rest = key.rsplit_once("/slice/")?.1;
    let id: usize = rest.parse().ok()?;
    (id > 0).then_some(id)
}

/// Parses `affine/<run>/alive/agent/<id>/<session>` into the id and the session
/// that declared it (`None` unless 32 hex digits).
pub fn parse_alive_agent(key: &str) -> Option<(usize, Option<crate::vocab::SourceId>)> {
    let rest = key.rsplit_once("/alive/agent/")?.1;
    let (id, session) = rest.split_once('/')?;
    let id: usize = id.parse().ok()?;
    (id > 0).then(|| (id, crate::listener::parse_source_hex(session)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_keys() {
        let h = HostKeys::new("alpha").unwrap();
        assert_eq!(h.alive(), "affine/@hosts/alpha/alive");
        assert_eq!(parse_host_alive(&h.alive()), Some("alpha"));
        assert_eq!(parse_host_alive("affine/@hosts/a/b/alive"), None);
        assert!(HostKeys::new("a*").is_err());
    }

    #[test]
    fn keys_round_trip() {
        let k = RunKeys::new("r1").unwrap();
        assert_eq!(k.sample(3), "affine/r1/agent/3/sample");
        assert_eq!(
            parse_agent_key(&k.sample(3)),
            Some(("r1".into(), 3, "sample".into()))
        );
        let s = crate::listener::source_hex(&[7; 16]);
        assert_eq!(
            parse_alive_agent(&k.alive_agent(12, &s)),
            Some((12, Some([7; 16])))
        );
        assert_eq!(parse_alive_agent(&k.alive_agent(12, "x")), Some((12, None)));
        assert_eq!(parse_alive_agent("affine/r/alive/agent/12"), None);
        assert_eq!(parse_agent_key("affine/r1/agent/0/sample"), None);
        assert_eq!(parse_agent_key("affine/r1/agent/x/sample"), None);
        assert_eq!(parse_run(&k.alive_coordinator()), Some("r1"));
        assert!(is_alive_coordinator(&k.alive_coordinator()));
        assert_eq!(parse_run("other/r1/ctl"), None);
        assert!(RunKeys::new("a/b").is_err());
        assert!(RunKeys::new("").is_err());
    }
}
