//! The scenario's `[placement]` section: which host daemon runs which agents when
//! `coordinator run --hosts NAME1,NAME2` spreads a swarm over several machines.
//!
//! ```toml
//! [placement.agents]        # optional: without it, agents go round-robin over --hosts
//! alpha = [1, 2, 3, 4, 5]
//! beta = [6, 7, 8, 9, 10]
//! ```
//!
//! Every agent must be placed exactly once, on a host named by a valid key chunk.
//! The name `local` is the coordinator itself (those agents are its own children).
//! Without `--hosts`, the section is not used and every agent runs locally.

use std::collections::BTreeMap;

use serde::Deserialize;

use wire::vocab::check_host_name;

use super::ConfigError;

/// The host name that means "the coordinator's own machine".
pub const LOCAL_HOST: &str = "local";

/// The section as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlacement {
    /// Host name → 1-based agent ids.
    #[serde(default)]
    pub agents: BTreeMap<String, Vec<i64>>,
}

/// The validated section: an explicit assignment of every agent, if given.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Placement {
    /// Host name → 1-based agent ids (ascending); empty: round-robin.
    pub agents: BTreeMap<String, Vec<usize>>,
}

impl Placement {
    pub fn resolve(raw: Option<&RawPlacement>, n: usize) -> Result<Placement, ConfigError> {
        let Some(raw) = raw else {
            return Ok(Placement::default());
        };
        let mut owner: Vec<Option<&str>> = vec![None; n];
        let mut agents = BTreeMap::new();
        for (host, ids) in &raw.agents {
            let field = format!("placement.agents.{host}");
            check_host_name(host).map_err(|m| ConfigError::invalid(&field, m))?;
            if ids.is_empty() {
                return Err(ConfigError::invalid(&field, "places no agent"));
            }
            let mut resolved = Vec::with_capacity(ids.len());
            for (k, &id) in ids.iter().enumerate() {
                let at = format!("{field}[{k}]");
                let i = usize::try_from(id)
                    .ok()
                    .filter(|&i| (1..=n).contains(&i))
                    .ok_or_else(|| {
                        ConfigError::invalid(&at, format!("agent {id} does not exist (1..={n})"))
                    })?;
                if let Some(other) = owner[i - 1] {
                    return Err(ConfigError::invalid(
                        &at,
                        format!("agent {i} is already placed on {other}"),
                    ));
                }
                owner[i - 1] = Some(host);
                resolved.push(i);
            }
            resolved.sort_unstable();
            agents.insert(host.clone(), resolved);
        }
        if !agents.is_empty() {
            let missing: Vec<String> = (1..=n)
                .filter(|&i| owner[i - 1].is_none())
                .map(|i| i.to_string())
                .collect();
            if !missing.is_empty() {
                return Err(ConfigError::invalid(
                    "placement.agents",
                    format!("agents {} are not placed", missing.join(", ")),
                ));
            }
        }
        Ok(Placement { agents })
    }

    /// The host (an index into `hosts`) of every agent (index = id − 1): the file's
    /// explicit assignment, whose hosts must be exactly `hosts`, or round-robin.
    pub fn assign(&self, hosts: &[String], n: usize) -> Result<Vec<usize>, ConfigError> {
        if hosts.is_empty() {
            return Err(ConfigError::invalid("--hosts", "names no host"));
        }
        for (k, h) in hosts.iter().enumerate() {
            check_host_name(h).map_err(|m| ConfigError::invalid("--hosts", m))?;
            if hosts[..k].contains(h) {
                return Err(ConfigError::invalid(
                    "--hosts",
                    format!("host {h} is named twice"),
                ));
            }
        }
        if self.agents.is_empty() {
            return Ok((0..n).map(|i| i % hosts.len()).collect());
        }
        let named: Vec<&String> = self.agents.keys().collect();
        let mut given: Vec<&String> = hosts.iter().collect();
        given.sort();
        if named != given {
            let list = |v: &[&String]| v.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
            return Err(ConfigError::invalid(
                "placement.agents",
                format!(
                    "places agents on {} but --hosts names {}",
                    list(&named),
                    list(&given)
                ),
            ));
        }
        let mut of = vec![0; n];
        for (host, ids) in &self.agents {
            let h = hosts.iter().position(|x| x == host).unwrap_or(0);
            for &i in ids {
                of[i - 1] = h;
            }
        }
        Ok(of)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(pairs: &[(&str, &[i64])]) -> RawPlacement {
        RawPlacement {
            agents: pairs
                .iter()
                .map(|(h, ids)| (h.to_string(), ids.to_vec()))
                .collect(),
        }
    }

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn round_robin_without_a_section() {
        let p = Placement::resolve(None, 5).unwrap();
        assert_eq!(p.assign(&names(&["a", "b"]), 5).unwrap(), [0, 1, 0, 1, 0]);
    }

    #[test]
    fn explicit_assignment_follows_the_hosts_order() {
        let p = Placement::resolve(Some(&raw(&[("a", &[3, 1]), ("b", &[2])])), 3).unwrap();
        assert_eq!(p.agents["a"], [1, 3]);
        assert_eq!(p.assign(&names(&["b", "a"]), 3).unwrap(), [1, 0, 1]);
        let e = p.assign(&names(&["a", "c"]), 3).unwrap_err().to_string();
        assert!(
            e.contains("placement.agents") && e.contains("--hosts names a, c"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_field() {
        let e = |r: RawPlacement| Placement::resolve(Some(&r), 3).unwrap_err().to_string();
        assert!(e(raw(&[("a", &[1, 4])])).contains("placement.agents.a[1]: agent 4"));
        assert!(e(raw(&[("a", &[1, 2]), ("b", &[2, 3])])).contains("already placed on a"));
        assert!(e(raw(&[("a", &[1])])).contains("agents 2, 3 are not placed"));
        assert!(e(raw(&[("a/b", &[1, 2, 3])])).contains("placement.agents.a/b"));
        assert!(e(raw(&[("a", &[])])).contains("places no agent"));
        let p = Placement::default();
        assert!(p.assign(&names(&["a", "a"]), 2).is_err());
        assert!(p.assign(&[], 2).is_err());
        assert!(p.assign(&names(&["@x"]), 2).is_err());
    }
}
