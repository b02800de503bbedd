//! Zenoh configurations of the two ends, following docs/notes on zenoh 1.10:
//! agents are `client`s connected to the coordinator, the coordinator is a `router`
//! listening on loopback; multicast scouting and gossip are off everywhere (unreliable
//! in containers, and not needed: every endpoint is given).

use crate::NetError;

/// Thread layout for agent processes (set as `ZENOH_RUNTIME` when spawning them):
/// about 4 threads instead of 8 per session, and a lower round trip.
pub const AGENT_ZENOH_RUNTIME: &str = "(rx:(handover:app),acc:(handover:app),net:(handover:app),\
tx:(handover:app),app:(worker_threads:1,max_blocking_threads:1))";

/// Link lease: zenoh's default 10 s. A killed peer is noticed at once (its socket
/// closes); a stopped one by the run's own deadlines (`--hang-timeout-ms`), not by
/// the lease. A shorter lease (4 s was tried) closes healthy links while a thousand
/// agent processes start at once on two cores and starve the keep-alives.
pub const LEASE_MS: u64 = 10_000;

fn set(config: &mut zenoh::Config, key: &'static str, value: &str) -> Result<(), NetError> {
    config
        .insert_json5(key, value)
        .map_err(|e| NetError::Config {
            key,
            value: value.to_owned(),
            message: e.to_string(),
        })
}

fn common(config: &mut zenoh::Config) -> Result<(), NetError> {
    set(config, "scouting/multicast/enabled", "false")?;
    set(config, "scouting/gossip/enabled", "false")?;
    set(config, "transport/link/tx/lease", &LEASE_MS.to_string())?;
    Ok(())
}

/// Configuration of an agent: a client of the router at `endpoint`
/// (e.g. `tcp/127.0.0.1:40123`). It keeps retrying for `connect_timeout_ms` so that
/// it may start before the router is fully up.
pub fn client_config(endpoint: &str, connect_timeout_ms: u64) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    set(&mut c, "mode", "\"client\"")?;
    common(&mut c)?;
    let endpoints = serde_json_string_list(&[endpoint]);
    set(&mut c, "connect/endpoints", &endpoints)?;
    set(
        &mut c,
        "connect/timeout_ms",
        &connect_timeout_ms.to_string(),
    )?;
    set(
        &mut c,
        "connect/retry",
        "{period_init_ms: 20, period_max_ms: 200, period_increase_factor: 2}",
    )?;
    set(&mut c, "listen/endpoints", "[]")?;
    Ok(c)
}

/// Options of the coordinator's router session.
#[derive(Debug, Clone)]
pub struct RouterOptions {
    /// Where to listen; port 0 lets the system choose (read back with
    /// [`crate::bound_endpoint`]).
    pub listen: String,
    /// Sessions the router accepts (and may have pending): at least the swarm size.
    pub max_sessions: usize,
}

impl Default for RouterOptions {
    fn default() -> Self {
        RouterOptions {
            listen: "tcp/127.0.0.1:0".to_owned(),
            max_sessions: 1000,
        }
    }
}

/// Configuration of the coordinator: a router listening on `options.listen`.
pub fn router_config(options: &RouterOptions) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    set(&mut c, "mode", "\"router\"")?;
    common(&mut c)?;
    set(
        &mut c,
        "listen/endpoints",
        &serde_json_string_list(&[&options.listen]),
    )?;
    set(&mut c, "connect/endpoints", "[]")?;
    // Room for large swarms: every agent is one session, all connecting at once.
    let sessions = options.max_sessions.max(1000) + 16;
    set(
        &mut c,
        "transport/unicast/max_sessions",
        &sessions.to_string(),
    )?;
    set(
        &mut c,
        "transport/unicast/accept_pending",
        &sessions.to_string(),
    )?;
    Ok(c)
}

/// `["a", "b"]` with JSON escaping of each string.
fn serde_json_string_list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| json_string(s)).collect();
    format!("[{}]", quoted.join(","))
}

fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configs_are_accepted() {
        let c = client_config("tcp/127.0.0.1:7447", 5000).unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"client\"");
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        let r = router_config(&RouterOptions::default()).unwrap();
        assert_eq!(r.get_json("mode").unwrap(), "\"router\"");
    }

    #[test]
    fn bad_endpoint_is_an_error_not_a_panic() {
        assert!(client_config("not an endpoint", 10).is_err());
    }

    #[test]
    fn json_escaping() {
        assert_eq!(json_string("a\"b"), "\"a\\\"b\"");
    }
}
