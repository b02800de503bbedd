//! The messages between the coordinator and its host daemons (`coordinator host`),
//! the other half of the wire: a spawn order, a restart order (replacements for some
//! agents, at given incarnations), a kill order (a hung agent there), stop and file
//! fetches as queries on the host's `ctl` key, their replies, and the exits the host
//! publishes on its `events` key, each naming the incarnation that exited. Same codec
//! and checks as every other message ([`crate::codec::encode`]).

use serde::{Deserialize, Serialize};

use crate::codec::{decode, WireError};

/// Start these agents of a run on the host (as its own children).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SpawnOrder {
    pub run_id: String,
    /// 1-based agent ids, ascending.
    pub ids: Vec<u32>,
    pub trace_every: u64,
    pub hang_timeout_ms: u64,
    pub connect_timeout_ms: u64,
    /// How long an agent on an external plant waits for its measurements
    /// (`run --plants-timeout-ms`).
    pub plant_timeout_ms: u64,
}

/// Start replacements for `order.ids` (`--restart on-failure`), agent `order.ids[i]`
/// as incarnation `incarnations[i]` (≥ 1): a process of the agent still running is
/// killed and reaped first, its trace kept as `trace/agent-<id>.before-restart-<n>.csv`.
/// A host that no longer holds the run (it was restarted, or it ended the run when
/// the coordinator's token went away during an outage) takes it up again.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RestartOrder {
    pub order: SpawnOrder,
    pub incarnations: Vec<u32>,
}

/// Coordinator → host, the payload of a query on the host's `ctl` key.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostRequest {
    Spawn(SpawnOrder),
    /// Kill and reap every agent of the run still running (a reply once done).
    Stop {
        run_id: String,
    },
    /// One file the run's agents wrote on the host, relative to the run's directory
    /// there (see [`check_file_name`]); the reply is the file's bytes, not a message.
    Fetch {
        run_id: String,
        file: String,
    },
    Restart(RestartOrder),
    /// SIGKILL agent `id` of the run if its running process is incarnation
    /// `incarnation` (a hung agent; an order that arrives late never kills its
    /// replacement). Its exit is reported on `events` as any other.
    Kill {
        run_id: String,
        id: u32,
        incarnation: u32,
    },
}

/// Host → coordinator: the reply to `Spawn` or `Stop`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostReply {
    /// Pids of the agents, in the order of the order's ids.
    Spawned {
        pids: Vec<u32>,
    },
    Stopped,
    Refused {
        message: String,
    },
    /// The answer to `Kill`: whether that incarnation was running (and is killed).
    Killed {
        running: bool,
    },
}

/// Host → coordinator, published on the host's `events` key.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostEvent {
    /// An agent process of the run exited; `wait_status` is the raw status of
    /// `waitpid` (so the coordinator describes it as it does a local child's).
    Exited {
        run_id: String,
        id: u32,
        /// Which process of the agent: 0 the first, n its n-th replacement.
        incarnation: u32,
        wait_status: i32,
    },
}

fn ids_ok(ids: &[u32]) -> Result<(), WireError> {
    if ids.is_empty() || ids.contains(&0) || ids.windows(2).any(|w| w[0] >= w[1]) {
        return Err(WireError::Invalid(
            "a spawn order's ids must be ascending 1-based ids".into(),
        ));
    }
    Ok(())
}

fn order_ok(o: &SpawnOrder) -> Result<(), WireError> {
    run_id_ok(&o.run_id)?;
    ids_ok(&o.ids)?;
    if o.trace_every == 0 {
        return Err(WireError::Invalid("trace_every must be positive".into()));
    }
    Ok(())
}

fn run_id_ok(run_id: &str) -> Result<(), WireError> {
    crate::keys::RunKeys::new(run_id)
        .map(|_| ())
        .map_err(WireError::Invalid)
}

pub fn decode_host_request(bytes: &[u8]) -> Result<HostRequest, WireError> {
    let r: HostRequest = decode(bytes)?;
    match &r {
        HostRequest::Spawn(o) => order_ok(o)?,
        HostRequest::Restart(r) => {
            order_ok(&r.order)?;
            if r.incarnations.len() != r.order.ids.len() {
                return Err(WireError::Length {
                    field: "incarnations",
                    found: r.incarnations.len(),
                    expected: r.order.ids.len(),
                });
            }
            if r.incarnations.contains(&0) {
                return Err(WireError::Invalid(
                    "a restart order's incarnations start at 1".into(),
                ));
            }
        }
        HostRequest::Kill { run_id, id, .. } => {
            run_id_ok(run_id)?;
            if *id == 0 {
                return Err(WireError::Invalid("agent id 0".into()));
            }
        }
        HostRequest::Stop { run_id } => run_id_ok(run_id)?,
        HostRequest::Fetch { run_id, file } => {
            run_id_ok(run_id)?;
            check_file_name(file)?;
        }
    }
    Ok(r)
}

pub fn decode_host_reply(bytes: &[u8]) -> Result<HostReply, WireError> {
    decode(bytes)
}

pub fn decode_host_event(bytes: &[u8]) -> Result<HostEvent, WireError> {
    let e: HostEvent = decode(bytes)?;
    let HostEvent::Exited { run_id, id, .. } = &e;
    run_id_ok(run_id)?;
    if *id == 0 {
        return Err(WireError::Invalid("agent id 0".into()));
    }
    Ok(e)
}

/// The files a coordinator may fetch: `trace/agent-<id>.csv`,
/// `trace/agent-<id>.before-restart-<n>.csv` (a dead incarnation's trace),
/// `logs/agent-<id>.log` and `logs/agent-<id>.restart-<n>.log`, nothing else (no
/// path can leave the run's directory). Returns the agent id.
pub fn check_file_name(file: &str) -> Result<usize, WireError> {
    let digits = |d: &str| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit());
    // `<id>` or `<id><infix><n>`, both decimal.
    let id_of = |rest: &str, infix: &str| -> Option<usize> {
        let id = match rest.split_once(infix) {
            Some((id, n)) if digits(n) && n.parse::<u32>().is_ok_and(|n| n > 0) => id,
            Some(_) => return None,
            None => rest,
        };
        digits(id).then(|| id.parse::<usize>().ok()).flatten()
    };
    let id = file
        .strip_prefix("trace/agent-")
        .and_then(|r| r.strip_suffix(".csv"))
        .and_then(|r| id_of(r, ".before-restart-"))
        .or_else(|| {
            file.strip_prefix("logs/agent-")
                .and_then(|r| r.strip_suffix(".log"))
                .and_then(|r| id_of(r, ".restart-"))
        })
        .filter(|&id| id > 0);
    id.ok_or_else(|| WireError::Invalid(format!("{file:?} is not an agent's trace or log")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::encode;

    #[test]
    fn host_messages_round_trip_and_are_checked() {
        let order = SpawnOrder {
            run_id: "r1".into(),
            ids: vec![1, 3, 5],
            trace_every: 1,
            hang_timeout_ms: 1000,
            connect_timeout_ms: 5000,
            plant_timeout_ms: 10_000,
        };
        let req = HostRequest::Spawn(order.clone());
        assert_eq!(decode_host_request(&encode(&req)).unwrap(), req);
        let bad = HostRequest::Spawn(SpawnOrder {
            ids: vec![3, 1],
            ..order.clone()
        });
        assert!(decode_host_request(&encode(&bad)).is_err());
        let bad = HostRequest::Spawn(SpawnOrder {
            run_id: "a/b".into(),
            ..order
        });
        assert!(decode_host_request(&encode(&bad)).is_err());
        let mut bytes = encode(&HostReply::Stopped);
        assert_eq!(decode_host_reply(&bytes).unwrap(), HostReply::Stopped);
        bytes.push(0);
        assert!(decode_host_reply(&bytes).is_err());
        let ev = HostEvent::Exited {
            run_id: "r1".into(),
            id: 2,
            incarnation: 1,
            wait_status: 9,
        };
        assert_eq!(decode_host_event(&encode(&ev)).unwrap(), ev);
    }

    #[test]
    fn restart_and_kill_orders_are_checked() {
        let order = SpawnOrder {
            run_id: "r1".into(),
            ids: vec![2, 4],
            trace_every: 10,
            hang_timeout_ms: 3000,
            connect_timeout_ms: 5000,
            plant_timeout_ms: 10_000,
        };
        let ok = HostRequest::Restart(RestartOrder {
            order: order.clone(),
            incarnations: vec![1, 3],
        });
        assert_eq!(decode_host_request(&encode(&ok)).unwrap(), ok);
        for incarnations in [vec![1], vec![0, 1]] {
            let bad = HostRequest::Restart(RestartOrder {
                order: order.clone(),
                incarnations,
            });
            assert!(decode_host_request(&encode(&bad)).is_err());
        }
        let kill = HostRequest::Kill {
            run_id: "r1".into(),
            id: 4,
            incarnation: 2,
        };
        assert_eq!(decode_host_request(&encode(&kill)).unwrap(), kill);
        let bad = HostRequest::Kill {
            run_id: "r1".into(),
            id: 0,
            incarnation: 0,
        };
        assert!(decode_host_request(&encode(&bad)).is_err());
        let r = HostReply::Killed { running: true };
        assert_eq!(decode_host_reply(&encode(&r)).unwrap(), r);
    }

    #[test]
    fn only_traces_and_logs_can_be_fetched() {
        assert_eq!(check_file_name("trace/agent-12.csv"), Ok(12));
        assert_eq!(check_file_name("logs/agent-3.log"), Ok(3));
        assert_eq!(check_file_name("trace/agent-3.before-restart-2.csv"), Ok(3));
        assert_eq!(check_file_name("logs/agent-12.restart-1.log"), Ok(12));
        for bad in [
            "trace/agent-3.before-restart-0.csv",
            "trace/agent-3.before-restart-.csv",
            "trace/agent-3.before-restart-1/../x.csv",
            "trace/agent-3.restart-1.csv",
            "logs/agent-3.before-restart-1.log",
            "trace/agent-0.csv",
            "trace/agent-.csv",
            "trace/agent-1.csv/../../x",
            "../trace/agent-1.csv",
            "trace/agent-+1.csv",
            "report.json",
            "/etc/passwd",
        ] {
            assert!(check_file_name(bad).is_err(), "{bad}");
        }
        let req = HostRequest::Fetch {
            run_id: "r".into(),
            file: "../x".into(),
        };
        assert!(decode_host_request(&encode(&req)).is_err());
    }
}
