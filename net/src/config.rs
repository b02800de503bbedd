//! Zenoh configurations of the two ends, following docs/notes on zenoh 1.10:
//! agents are `client`s connected to the coordinator, the coordinator is a `router`
//! listening on loopback; multicast scouting and gossip are off everywhere (unreliable
//! in containers, and not needed: every endpoint is given). User/password credentials
//! (`--auth-file`), access control (`--acl-file`) and TLS (`--tls-*`, whose keys are
//! written by `tls.rs`) are set here on both ends.

use crate::settings::{json_string, serde_json_string_list, set};
use crate::tls::{is_tls, Tls};
use crate::NetError;

/// Thread layout for agent processes (set as `ZENOH_RUNTIME` when spawning them):
/// about 4 threads instead of 8 per session, and a lower round trip.
pub const AGENT_ZENOH_RUNTIME: &str = "(rx:(handover:app),acc:(handover:app),net:(handover:app),\
tx:(handover:app),app:(worker_threads:1,max_blocking_threads:1))";

/// Link lease: 30 s, three times zenoh's default. A killed peer is noticed at once
/// (its socket closes); a stopped one by the run's own deadlines
/// (`--hang-timeout-ms`), not by the lease. Why longer than the default: while a
/// thousand agents declare their subscribers, the router's routing work (every new
/// subscriber is checked against every session, and again against every other
/// subscriber of its key) keeps some links unread for over 10 s on two cores; at
/// 10 s those leases expired and the runs failed at start-up (measured 2026-12-17,
/// four runs of four). A shorter lease (4 s was tried) failed the same way.
pub const LEASE_MS: u64 = 30_000;

fn common(config: &mut zenoh::Config) -> Result<(), NetError> {
    set(config, "scouting/multicast/enabled", "false")?;
    set(config, "scouting/gossip/enabled", "false")?;
    set(config, "transport/link/tx/lease", &LEASE_MS.to_string())?;
    // The same headroom for the router's answer to a declaration's interest: at 10 s
    // (the default) hundreds of agents logged "Didn't receive DeclareFinal" while a
    // thousand started, which zenoh documents as possibly incomplete discovery.
    set(config, "routing/interests/timeout", &LEASE_MS.to_string())?;
    Ok(())
}

/// A user name and password for zenoh's user/password authentication.
#[derive(Clone, PartialEq, Eq)]
pub struct Credentials {
    pub user: String,
    pub password: String,
}

impl std::fmt::Debug for Credentials {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Credentials {{ user: {:?}, password: *** }}", self.user)
    }
}

/// The credentials in an auth file: zenoh's user/password dictionary format, one
/// `user:password` per line; the first entry is the one a client uses (the router
/// accepts every entry).
pub fn read_credentials(path: &std::path::Path) -> Result<Credentials, NetError> {
    let bad = |message: String| NetError::Auth {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .ok_or_else(|| bad("no `user:password` line".into()))?;
    let (user, password) = line
        .split_once(':')
        .ok_or_else(|| bad("the first line is not `user:password`".into()))?;
    let (user, password) = (user.trim(), password.trim());
    if user.is_empty() || password.is_empty() {
        return Err(bad("empty user or password".into()));
    }
    Ok(Credentials {
        user: user.to_owned(),
        password: password.to_owned(),
    })
}

/// Configuration of an agent: a client of the router at `endpoint`
/// (e.g. `tcp/127.0.0.1:40123`). It keeps retrying for `connect_timeout_ms` so that
/// it may start before the router is fully up.
pub fn client_config(endpoint: &str, connect_timeout_ms: u64) -> Result<zenoh::Config, NetError> {
    client_config_with(endpoint, connect_timeout_ms, None)
}

/// [`client_config`], authenticating with `credentials` when given (a router with
/// an auth file refuses a client without them).
pub fn client_config_with(
    endpoint: &str,
    connect_timeout_ms: u64,
    credentials: Option<&Credentials>,
) -> Result<zenoh::Config, NetError> {
    client_config_tls(endpoint, connect_timeout_ms, credentials, None)
}

/// [`client_config_with`] over TLS when `tls` is given: `endpoint` must then be a
/// `tls/HOST:PORT` one (zenoh would ignore the files on any other); the router's
/// certificate is checked against the CA and must name the endpoint's host, and this
/// client presents its own certificate if it has one (mutual TLS).
pub fn client_config_tls(
    endpoint: &str,
    connect_timeout_ms: u64,
    credentials: Option<&Credentials>,
    tls: Option<&Tls>,
) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    if let Some(tls) = tls {
        if !is_tls(endpoint) {
            return Err(NetError::TlsSetup(format!(
                "TLS files are given but {endpoint} is not a tls/HOST:PORT endpoint"
            )));
        }
        tls.apply_client(&mut c)?;
    }
    if let Some(cr) = credentials {
        set(&mut c, "transport/auth/usrpwd/user", &json_string(&cr.user))?;
        set(
            &mut c,
            "transport/auth/usrpwd/password",
            &json_string(&cr.password),
        )?;
    }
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
    /// A zenoh user/password dictionary (`user:password` per line): when given, the
    /// router accepts only clients that authenticate with one of its entries.
    pub auth_file: Option<std::path::PathBuf>,
    /// Other routers to connect to (a host daemon's link to the coordinator's router
    /// or to a `zenohd`); a router keeps retrying them in the background, so it may
    /// start before they are up.
    pub connect: Vec<String>,
    /// The credentials this router logs in with on the routers of `connect`.
    pub credentials: Option<Credentials>,
    /// Zenoh access control (the JSON5 of the `access_control` object: rules,
    /// subjects, policies), e.g. read-only users beside the swarm's (`--acl-file`).
    pub access_control: Option<String>,
    /// TLS: `listen` and every `connect` endpoint are then `tls/…`; the router
    /// presents the certificate, and with a CA it requires its clients' certificates
    /// (mutual TLS) and presents its own to the routers it joins.
    pub tls: Option<Tls>,
}

impl Default for RouterOptions {
    fn default() -> Self {
        RouterOptions {
            listen: "tcp/127.0.0.1:0".to_owned(),
            max_sessions: 1000,
            auth_file: None,
            connect: Vec::new(),
            credentials: None,
            access_control: None,
            tls: None,
        }
    }
}

/// Configuration of the coordinator: a router listening on `options.listen`.
pub fn router_config(options: &RouterOptions) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    set(&mut c, "mode", "\"router\"")?;
    common(&mut c)?;
    router_tls(&mut c, options)?;
    set(
        &mut c,
        "listen/endpoints",
        &serde_json_string_list(&[&options.listen]),
    )?;
    let connect: Vec<&str> = options.connect.iter().map(String::as_str).collect();
    set(
        &mut c,
        "connect/endpoints",
        &serde_json_string_list(&connect),
    )?;
    if !connect.is_empty() {
        set(
            &mut c,
            "connect/retry",
            "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}",
        )?;
    }
    if let Some(cr) = &options.credentials {
        set(&mut c, "transport/auth/usrpwd/user", &json_string(&cr.user))?;
        set(
            &mut c,
            "transport/auth/usrpwd/password",
            &json_string(&cr.password),
        )?;
    }
    if let Some(acl) = &options.access_control {
        set(&mut c, "access_control", acl)?;
    }
    if let Some(path) = &options.auth_file {
        set(
            &mut c,
            "transport/auth/usrpwd/dictionary_file",
            &json_string(&path.to_string_lossy()),
        )?;
    }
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

/// The TLS keys of a router, and its endpoints checked against them: with TLS files
/// every endpoint is `tls/` (zenoh would ignore the files on a `tcp/` one); listening
/// on `tls/` needs them.
fn router_tls(c: &mut zenoh::Config, options: &RouterOptions) -> Result<(), NetError> {
    match &options.tls {
        Some(tls) => {
            let plain = std::iter::once(&options.listen)
                .chain(&options.connect)
                .find(|e| !is_tls(e));
            if let Some(e) = plain {
                return Err(NetError::TlsSetup(format!(
                    "TLS files are given but {e} is not a tls/HOST:PORT endpoint"
                )));
            }
            tls.apply_router(c)
        }
        None if is_tls(&options.listen) => Err(NetError::TlsSetup(format!(
            "listening on {} needs a TLS certificate and its key",
            options.listen
        ))),
        None => Ok(()),
    }
}

/// The `access_control` object in an ACL file (JSON5), read and checked by building
/// a router configuration with it, so that a bad file fails before any socket.
pub fn read_access_control(path: &std::path::Path) -> Result<String, NetError> {
    let text = std::fs::read_to_string(path).map_err(|e| NetError::Acl {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    router_config(&RouterOptions {
        access_control: Some(text.clone()),
        ..RouterOptions::default()
    })
    .map_err(|e| NetError::Acl {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(text)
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
        let r = router_config(&RouterOptions {
            connect: vec!["tcp/10.0.0.1:7447".into()],
            ..RouterOptions::default()
        })
        .unwrap();
        assert!(r
            .get_json("connect/endpoints")
            .unwrap()
            .contains("10.0.0.1"));
    }

    #[test]
    fn bad_endpoint_is_an_error_not_a_panic() {
        assert!(client_config("not an endpoint", 10).is_err());
    }

    #[test]
    fn auth_settings_are_accepted() {
        let dir = std::env::temp_dir().join(format!("net-auth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("auth");
        std::fs::write(&path, "\n agent : s3cret\nother:x\n").unwrap();
        let cr = read_credentials(&path).unwrap();
        assert_eq!(
            (cr.user.as_str(), cr.password.as_str()),
            ("agent", "s3cret")
        );
        assert!(!format!("{cr:?}").contains("s3cret"));
        let c = client_config_with("tcp/127.0.0.1:7447", 10, Some(&cr)).unwrap();
        assert_eq!(
            c.get_json("transport/auth/usrpwd/user").unwrap(),
            "\"agent\""
        );
        let r = router_config(&RouterOptions {
            auth_file: Some(path.clone()),
            ..RouterOptions::default()
        })
        .unwrap();
        assert!(r
            .get_json("transport/auth/usrpwd/dictionary_file")
            .unwrap()
            .contains("auth"));
        std::fs::write(&path, "nocolon\n").unwrap();
        assert!(read_credentials(&path).is_err());
        std::fs::write(&path, ":x\n").unwrap();
        assert!(read_credentials(&path).is_err());
        assert!(read_credentials(&dir.join("missing")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn json_escaping() {
        assert_eq!(json_string("a\"b"), "\"a\\\"b\"");
    }
}
