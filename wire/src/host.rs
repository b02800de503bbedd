//! The messages between the coordinator and its host daemons (`coordinator host`),
//! the other half of the wire: a spawn order, stop and file fetches as queries on the
//! host's `ctl` key, their replies, and the exits the host publishes on its `events`
//! key. Same codec and checks as every other message ([`crate::codec::encode`]).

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
}

/// Host → coordinator, published on the host's `events` key.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum HostEvent {
    /// An agent process of the run exited; `wait_status` is the raw status of
    /// `waitpid` (so the coordinator describes it as it does a local child's).
    Exited {
        run_id: String,
        id: u32,
        wait_status: i32,
    },
}

fn run_id_ok(run_id: &str) -> Result<(), WireError> {
    crate::keys::RunKeys::new(run_id)
        .map(|_| ())
        .map_err(WireError::Invalid)
}

pub fn decode_host_request(bytes: &[u8]) -> Result<HostRequest, WireError> {
    let r: HostRequest = decode(bytes)?;
    match &r {
        HostRequest::Spawn(o) => {
            run_id_ok(&o.run_id)?;
            if o.ids.is_empty() || o.ids.contains(&0) || o.ids.windows(2).any(|w| w[0] >= w[1]) {
                return Err(WireError::Invalid(
                    "a spawn order's ids must be ascending 1-based ids".into(),
                ));
            }
            if o.trace_every == 0 {
                return Err(WireError::Invalid("trace_every must be positive".into()));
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

/// The files a coordinator may fetch: `trace/agent-<id>.csv` and
/// `logs/agent-<id>.log`, nothing else (no path can leave the run's directory).
pub fn check_file_name(file: &str) -> Result<usize, WireError> {
    let id = file
        .strip_prefix("trace/agent-")
        .and_then(|r| r.strip_suffix(".csv"))
        .or_else(|| {
            file.strip_prefix("logs/agent-")
                .and_then(|r| r.strip_suffix(".log"))
        })
        .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        .and_then(|d| d.parse::<usize>().ok())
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
            wait_status: 9,
        };
        assert_eq!(decode_host_event(&encode(&ev)).unwrap(), ev);
    }

    #[test]
    fn only_traces_and_logs_can_be_fetched() {
        assert_eq!(check_file_name("trace/agent-12.csv"), Ok(12));
        assert_eq!(check_file_name("logs/agent-3.log"), Ok(3));
        for bad in [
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
