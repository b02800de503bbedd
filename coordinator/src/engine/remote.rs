//! The agents a plan places on another machine: one [`RemoteHost`] per host daemon
//! (`coordinator host`) that the plan uses. The coordinator never starts a process
//! there itself: it sends the host a spawn order (a query on the host's `ctl` key),
//! hears the agents' exits on the host's `events` key and the host's own liveliness
//! (gone, and back), orders replacements (`Restart`, at the incarnation the engine
//! counts) and kills of hung agents (`Kill`, of one incarnation), fetches the agents'
//! traces and logs after the run (every incarnation's), and sends `Stop`.
//!
//! An exit report names its incarnation and counts only for the agent's current
//! one: a late report of a process already replaced never restarts its successor.
//!
//! No orphan either way: a host kills a run's agents when the coordinator's liveliness
//! token of that run goes away (the coordinator exited, crashed or moved on), and the
//! agents exit by themselves when their host daemon dies (`--exit-with-parent`).

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::ExitStatus;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use anyhow::{anyhow, bail, Context, Result};
use tokio::sync::mpsc;
use wire::keys::HostKeys;
use wire::{self, HostEvent, HostReply, HostRequest, RestartOrder, SpawnOrder};
use zenoh::pubsub::Subscriber;
use zenoh::sample::SampleKind;

use super::inbox::Raw;

/// How long a host may take to answer a request.
const ANSWER: Duration = Duration::from_secs(30);
/// How long a host may take to answer a restart order mid-run (the run waits).
const RESTART_ANSWER: Duration = Duration::from_secs(10);

type Exits = Arc<Mutex<BTreeMap<usize, ExitStatus>>>;
/// Each agent's current incarnation there (0: the first process).
type Incarnations = Arc<Mutex<BTreeMap<usize, u32>>>;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// One host daemon's agents in one plan.
pub struct RemoteHost {
    keys: HostKeys,
    run_id: String,
    /// The agents it runs (1-based, ascending) and their pids there.
    pub ids: Vec<usize>,
    pub pids: Vec<u32>,
    exits: Exits,
    incarnations: Incarnations,
    /// The spawn order (what a restart order repeats).
    order: SpawnOrder,
    session: zenoh::Session,
    _events: Subscriber<()>,
    _alive: Subscriber<()>,
}

/// Sends `request` to the host and returns the payload of its one reply; a refusal
/// (an error reply) or silence is an error naming the host.
async fn ask(session: &zenoh::Session, keys: &HostKeys, request: &HostRequest) -> Result<Vec<u8>> {
    ask_within(session, keys, request, ANSWER).await
}

async fn ask_within(
    session: &zenoh::Session,
    keys: &HostKeys,
    request: &HostRequest,
    wait: Duration,
) -> Result<Vec<u8>> {
    let replies = session
        .get(keys.ctl())
        .payload(wire::encode(request))
        .timeout(wait)
        .await
        .map_err(|e| anyhow!("asking host {}: {e}", keys.name()))?;
    match replies.recv_async().await {
        Ok(reply) => match reply.result() {
            Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
            Err(err) => bail!(
                "host {} refused: {}",
                keys.name(),
                String::from_utf8_lossy(&err.payload().to_bytes())
            ),
        },
        Err(_) => bail!(
            "host {} did not answer within {} s (is `coordinator host --name {}` running \
             and connected?)",
            keys.name(),
            wait.as_secs(),
            keys.name()
        ),
    }
}

/// Waits until every host of `names` has declared its liveliness token.
pub async fn wait_hosts(session: &zenoh::Session, names: &[String], wait: Duration) -> Result<()> {
    let deadline = tokio::time::Instant::now() + wait;
    let mut missing: Vec<&String> = names.iter().collect();
    loop {
        let mut still = Vec::new();
        for name in missing {
            let keys = HostKeys::new(name).map_err(anyhow::Error::msg)?;
            let replies = session
                .liveliness()
                .get(keys.alive())
                .timeout(Duration::from_millis(500))
                .await
                .map_err(|e| anyhow!("looking for host {name}: {e}"))?;
            if replies.recv_async().await.is_err() {
                still.push(name);
            }
        }
        if still.is_empty() {
            return Ok(());
        }
        if tokio::time::Instant::now() >= deadline {
            let list: Vec<&str> = still.iter().map(|s| s.as_str()).collect();
            bail!(
                "hosts {} did not appear within {} ms: start `coordinator host --connect \
                 <this coordinator's endpoint> --name NAME` on each",
                list.join(", "),
                wait.as_millis()
            );
        }
        missing = still;
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

impl RemoteHost {
    /// Watches the host and its agents' exits, then orders it to start `order.ids`.
    pub async fn spawn(
        session: &zenoh::Session,
        name: &str,
        order: SpawnOrder,
        tx: mpsc::UnboundedSender<Raw>,
    ) -> Result<RemoteHost> {
        let keys = HostKeys::new(name).map_err(anyhow::Error::msg)?;
        let exits: Exits = Arc::default();
        let incarnations: Incarnations = Arc::new(Mutex::new(
            order.ids.iter().map(|&id| (id as usize, 0)).collect(),
        ));
        let run_id = order.run_id.clone();
        let (e, t, inc) = (Arc::clone(&exits), tx.clone(), Arc::clone(&incarnations));
        let events = session
            .declare_subscriber(keys.events())
            .callback(
                move |s| match wire::decode_host_event(&s.payload().to_bytes()) {
                    Ok(HostEvent::Exited {
                        run_id: r,
                        id,
                        incarnation,
                        wait_status,
                    }) if r == run_id && lock(&inc).get(&(id as usize)) == Some(&incarnation) => {
                        let status = ExitStatus::from_raw(wait_status);
                        lock(&e).insert(id as usize, status);
                        let _ = t.send(Raw::Exited {
                            id: id as usize,
                            status,
                        });
                    }
                    Ok(_) => {}
                    Err(err) => tracing::warn!("ignored a malformed host event: {err}"),
                },
            )
            .await
            .map_err(|e| anyhow!("watching host {name}'s events: {e}"))?;
        let host = name.to_owned();
        let alive = session
            .liveliness()
            .declare_subscriber(keys.alive())
            .callback(move |s| {
                let host = host.clone();
                let _ = tx.send(match s.kind() {
                    SampleKind::Delete => Raw::HostLost { host },
                    SampleKind::Put => Raw::HostBack { host },
                });
            })
            .await
            .map_err(|e| anyhow!("watching host {name}'s liveliness: {e}"))?;
        let ids: Vec<usize> = order.ids.iter().map(|&i| i as usize).collect();
        let run_id = order.run_id.clone();
        let reply = ask(session, &keys, &HostRequest::Spawn(order.clone())).await?;
        let pids = match wire::decode_host_reply(&reply) {
            Ok(HostReply::Spawned { pids }) if pids.len() == ids.len() => pids,
            Ok(HostReply::Refused { message }) => bail!("host {name} refused: {message}"),
            Ok(other) => bail!("host {name} answered the spawn order with {other:?}"),
            Err(e) => bail!("host {name}'s answer to the spawn order: {e}"),
        };
        Ok(RemoteHost {
            keys,
            run_id,
            ids,
            pids,
            exits,
            incarnations,
            order,
            session: session.clone(),
            _events: events,
            _alive: alive,
        })
    }

    pub fn name(&self) -> &str {
        self.keys.name()
    }

    pub fn exit_status(&self, id: usize) -> Option<ExitStatus> {
        lock(&self.exits).get(&id).copied()
    }

    pub fn all_exited(&self) -> bool {
        lock(&self.exits).len() == self.ids.len()
    }

    /// Agent `id`'s current incarnation here.
    pub fn incarnation(&self, id: usize) -> u32 {
        lock(&self.incarnations).get(&id).copied().unwrap_or(0)
    }

    /// Orders replacements: agent `ids[i]` as incarnation `incarnations[i]` (the
    /// host kills a process of it still running first); their pids. From now on
    /// only the new incarnations' exits count.
    pub async fn restart(&mut self, ids: &[usize], incarnations: &[u32]) -> Result<Vec<u32>> {
        let name = self.name().to_owned();
        let order = SpawnOrder {
            ids: ids.iter().map(|&id| id as u32).collect(),
            ..self.order.clone()
        };
        {
            // Before the order: an exit of the new process may be reported at once.
            let mut inc = lock(&self.incarnations);
            let mut exits = lock(&self.exits);
            for (&id, &n) in ids.iter().zip(incarnations) {
                inc.insert(id, n);
                exits.remove(&id);
            }
        }
        let request = HostRequest::Restart(RestartOrder {
            order,
            incarnations: incarnations.to_vec(),
        });
        let reply = ask_within(&self.session, &self.keys, &request, RESTART_ANSWER).await?;
        let pids = match wire::decode_host_reply(&reply) {
            Ok(HostReply::Spawned { pids }) if pids.len() == ids.len() => pids,
            Ok(HostReply::Refused { message }) => bail!("host {name} refused: {message}"),
            Ok(other) => bail!("host {name} answered the restart order with {other:?}"),
            Err(e) => bail!("host {name}'s answer to the restart order: {e}"),
        };
        for (&id, &pid) in ids.iter().zip(&pids) {
            if let Some(p) = self.ids.iter().position(|&i| i == id) {
                self.pids[p] = pid;
            }
        }
        Ok(pids)
    }

    /// Orders the host to SIGKILL agent `id`'s current incarnation (a hung agent),
    /// without waiting: the order goes out on its own task (the host may be cut off,
    /// and the run must go on), its exit comes back as any other.
    pub fn kill(&self, id: usize) {
        let request = HostRequest::Kill {
            run_id: self.run_id.clone(),
            id: id as u32,
            incarnation: self.incarnation(id),
        };
        let (session, keys) = (self.session.clone(), self.keys.clone());
        tokio::spawn(async move {
            match ask(&session, &keys, &request).await {
                Ok(reply) => match wire::decode_host_reply(&reply) {
                    Ok(HostReply::Killed { running }) => {
                        tracing::info!("host {}: agent {id} killed: {running}", keys.name())
                    }
                    other => tracing::warn!("host {} answered Kill with {other:?}", keys.name()),
                },
                Err(e) => tracing::warn!("killing agent {id}: {e:#}"),
            }
        });
    }

    pub fn failures(&self) -> Vec<(usize, ExitStatus)> {
        lock(&self.exits)
            .iter()
            .filter(|(_, s)| !s.success())
            .map(|(&id, &s)| (id, s))
            .collect()
    }

    /// Copies every agent's trace and log from the host into `dir` (`trace/` and
    /// `logs/`, as a local run leaves them; a restarted agent's earlier pieces
    /// too). A missing log or earlier piece is a warning (a process killed at once
    /// wrote none); a missing trace an error.
    pub async fn fetch_files(&self, session: &zenoh::Session, dir: &Path) -> Result<()> {
        for &id in &self.ids {
            let mut files = vec![
                (format!("trace/agent-{id}.csv"), true),
                (format!("logs/agent-{id}.log"), false),
            ];
            for n in 1..=self.incarnation(id) {
                files.push((format!("trace/agent-{id}.before-restart-{n}.csv"), false));
                files.push((format!("logs/agent-{id}.restart-{n}.log"), false));
            }
            for (file, needed) in files {
                let request = HostRequest::Fetch {
                    run_id: self.run_id.clone(),
                    file: file.clone(),
                };
                match ask(session, &self.keys, &request).await {
                    Ok(bytes) => {
                        let path = dir.join(&file);
                        if let Some(parent) = path.parent() {
                            std::fs::create_dir_all(parent)
                                .with_context(|| format!("creating {}", parent.display()))?;
                        }
                        std::fs::write(&path, bytes)
                            .with_context(|| format!("writing {}", path.display()))?;
                    }
                    Err(e) if needed => {
                        return Err(e.context(format!("fetching agent {id}'s trace")))
                    }
                    Err(e) => tracing::warn!("fetching agent {id}'s log: {e:#}"),
                }
            }
        }
        Ok(())
    }

    /// Orders the host to kill and reap whatever is left of the run.
    pub async fn stop(&self, session: &zenoh::Session) -> Result<()> {
        let request = HostRequest::Stop {
            run_id: self.run_id.clone(),
        };
        let reply = ask(session, &self.keys, &request).await?;
        match wire::decode_host_reply(&reply) {
            Ok(HostReply::Stopped) => Ok(()),
            Ok(other) => bail!("host {} answered Stop with {other:?}", self.name()),
            Err(e) => bail!("host {}'s answer to Stop: {e}", self.name()),
        }
    }
}
