//! What a host daemon does for the runs placed on it: the answers to the
//! coordinator's orders on its `ctl` key (spawn a run's agents as its own children,
//! start replacements for some of them, kill a hung one, hand out one of their
//! files, stop the run), the exits it reports on its `events` key (with the
//! incarnation that exited), and the watch on each run's coordinator token that ends
//! the run's agents when the coordinator goes away.
//!
//! Order matters after an outage: a coordinator's token that went away is acted on
//! (the run's agents killed) before any order that arrived after it, so a restart
//! order sent once the link is back never finds its replacements killed by the
//! stale news (`next` polls its inputs in that order).

use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::ExitStatus;
use std::time::Duration;

use anyhow::{anyhow, Result};
use tokio::sync::mpsc;
use wire::keys::{HostKeys, RunKeys};
use wire::{self, HostEvent, HostReply, HostRequest, RestartOrder, SpawnOrder};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::query::{Query, Queryable};
use zenoh::sample::SampleKind;

use super::options::HostOptions;
use crate::process::children::{describe, keep_trace, Children, SpawnSpec};

/// One run's agents on this host.
struct Hosted {
    ids: Vec<usize>,
    dir: PathBuf,
    children: Children,
    _watch: Subscriber<()>,
}

/// Every run placed on this host, and the channels that drive them.
pub struct Runs<'a> {
    session: &'a zenoh::Session,
    opts: &'a HostOptions,
    ctl: String,
    /// Where this host's agents connect (its own router).
    endpoint: String,
    queryable: Queryable<FifoChannelHandler<Query>>,
    events: Publisher<'static>,
    exits_tx: mpsc::UnboundedSender<Exit>,
    exits_rx: mpsc::UnboundedReceiver<Exit>,
    gone_tx: mpsc::UnboundedSender<String>,
    gone_rx: mpsc::UnboundedReceiver<String>,
    runs: BTreeMap<String, Hosted>,
}

/// An agent process's exit: run, id, incarnation, status.
type Exit = (String, usize, u32, ExitStatus);

enum Input {
    Query(Query),
    Exit(Exit),
    CoordinatorGone(String),
}

impl<'a> Runs<'a> {
    pub async fn declare(
        session: &'a zenoh::Session,
        keys: &HostKeys,
        endpoint: &str,
        opts: &'a HostOptions,
    ) -> Result<Runs<'a>> {
        let queryable = session
            .declare_queryable(keys.ctl())
            .await
            .map_err(|e| anyhow!("declaring the queryable {}: {e}", keys.ctl()))?;
        let events = net::declare_publisher(session, keys.events()).await?;
        let (exits_tx, exits_rx) = mpsc::unbounded_channel();
        let (gone_tx, gone_rx) = mpsc::unbounded_channel();
        Ok(Runs {
            session,
            opts,
            ctl: keys.ctl(),
            endpoint: endpoint.to_owned(),
            queryable,
            events,
            exits_tx,
            exits_rx,
            gone_tx,
            gone_rx,
            runs: BTreeMap::new(),
        })
    }

    /// Handles the next order, exit or vanished coordinator.
    pub async fn next(&mut self) -> Result<()> {
        let input = tokio::select! {
            biased;
            Some(run) = self.gone_rx.recv() => Input::CoordinatorGone(run),
            Some(exit) = self.exits_rx.recv() => Input::Exit(exit),
            q = self.queryable.recv_async() => {
                Input::Query(q.map_err(|e| anyhow!("the control queryable closed: {e}"))?)
            }
        };
        match input {
            Input::Query(q) => self.answer(q).await,
            Input::Exit((run_id, id, incarnation, status)) => {
                tracing::info!(
                    "run {run_id}: agent {id} (incarnation {incarnation}) {}",
                    describe(status)
                );
                let event = HostEvent::Exited {
                    run_id,
                    id: id as u32,
                    incarnation,
                    wait_status: status.into_raw(),
                };
                if let Err(e) = self.events.put(wire::encode(&event)).await {
                    tracing::warn!("reporting an exit: {e}");
                }
            }
            Input::CoordinatorGone(run) => {
                if let Some(hosted) = self.runs.remove(&run) {
                    eprintln!(
                        "coordinator host {}: run {run}'s coordinator is gone: stopping its \
                         {} agents",
                        self.opts.name,
                        hosted.ids.len()
                    );
                }
            }
        }
        Ok(())
    }

    /// Kills and reaps every agent of every run.
    pub fn stop_all(&mut self) {
        self.runs.clear();
    }

    async fn answer(&mut self, query: Query) {
        let request = query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .ok_or_else(|| "an order without a payload".to_owned())
            .and_then(|b| wire::decode_host_request(&b).map_err(|e| e.to_string()));
        let result: Result<Vec<u8>, String> = match request {
            Ok(HostRequest::Spawn(order)) => match self.spawn(order, None).await {
                Ok(pids) => Ok(wire::encode(&HostReply::Spawned { pids })),
                Err(e) => Err(format!("{e:#}")),
            },
            Ok(HostRequest::Restart(order)) => match self.restart(order).await {
                Ok(pids) => Ok(wire::encode(&HostReply::Spawned { pids })),
                Err(e) => Err(format!("{e:#}")),
            },
            Ok(HostRequest::Kill {
                run_id,
                id,
                incarnation,
            }) => {
                let running = self
                    .runs
                    .get(&run_id)
                    .is_some_and(|h| h.children.kill_incarnation(id as usize, incarnation));
                eprintln!(
                    "coordinator host {}: run {run_id}: kill agent {id} (incarnation \
                     {incarnation}): {}",
                    self.opts.name,
                    if running { "killed" } else { "not running" }
                );
                Ok(wire::encode(&HostReply::Killed { running }))
            }
            Ok(HostRequest::Stop { run_id }) => {
                self.runs.remove(&run_id);
                Ok(wire::encode(&HostReply::Stopped))
            }
            Ok(HostRequest::Fetch { run_id, file }) => self.fetch(&run_id, &file),
            Err(e) => Err(format!("malformed order: {e}")),
        };
        let sent = match result {
            Ok(bytes) => query.reply(self.ctl.clone(), bytes).await,
            Err(message) => {
                tracing::warn!("refused an order: {message}");
                query.reply_err(message).await
            }
        };
        if let Err(e) = sent {
            tracing::warn!("answering an order: {e}");
        }
    }

    /// Starts replacements (see [`RestartOrder`]): in the run this host holds, or in
    /// the run taken up again; their pids in the order of the ids.
    async fn restart(&mut self, r: RestartOrder) -> Result<Vec<u32>> {
        let RestartOrder {
            order,
            incarnations,
        } = r;
        let ids: Vec<usize> = order.ids.iter().map(|&i| i as usize).collect();
        let Some(hosted) = self.runs.get_mut(&order.run_id) else {
            let dir = self.opts.dir.join(&order.run_id);
            for (&id, &n) in ids.iter().zip(&incarnations) {
                keep_trace(&dir, id, n);
            }
            return self.spawn(order, Some(incarnations.as_slice())).await;
        };
        let mut pids = Vec::with_capacity(ids.len());
        for (&id, &n) in ids.iter().zip(&incarnations) {
            if !hosted.children.has(id) {
                anyhow::bail!("agent {id} of run {} is not on this host", order.run_id);
            }
            keep_trace(&hosted.dir, id, n);
            pids.push(hosted.children.respawn(id, n)?);
        }
        eprintln!(
            "coordinator host {}: run {}: restarted agents {}",
            self.opts.name,
            order.run_id,
            crate::engine::id_list(&ids, 20)
        );
        Ok(pids)
    }

    /// Starts a run's agents (as incarnations `incarnations`, when taking a run up
    /// again; else the first, and any old trace of the run is removed); their pids in
    /// the order of `order.ids`.
    async fn spawn(&mut self, order: SpawnOrder, incarnations: Option<&[u32]>) -> Result<Vec<u32>> {
        if self.runs.contains_key(&order.run_id) {
            anyhow::bail!("run {} already has agents on this host", order.run_id);
        }
        let keys = RunKeys::new(&order.run_id).map_err(anyhow::Error::msg)?;
        // Only for a live coordinator: its token ends the run here when it goes.
        let alive = keys.alive_coordinator();
        let present = self
            .session
            .liveliness()
            .get(alive.clone())
            .timeout(Duration::from_secs(2))
            .await
            .map_err(|e| anyhow!("looking for run {}'s coordinator: {e}", order.run_id))?;
        if present.recv_async().await.is_err() {
            anyhow::bail!("run {} has no live coordinator", order.run_id);
        }
        let (gone, run) = (self.gone_tx.clone(), order.run_id.clone());
        let watch = self
            .session
            .liveliness()
            .declare_subscriber(alive.clone())
            .callback(move |s| {
                if s.kind() == SampleKind::Delete {
                    let _ = gone.send(run.clone());
                }
            })
            .await
            .map_err(|e| anyhow!("watching {alive}: {e}"))?;
        let dir = self.opts.dir.join(&order.run_id);
        let trace = dir.join("trace");
        if incarnations.is_none() && trace.exists() {
            std::fs::remove_dir_all(&trace)
                .map_err(|e| anyhow!("removing the old {}: {e}", trace.display()))?;
        }
        let spec = SpawnSpec {
            program: self.opts.program.clone(),
            subcommand: self.opts.subcommand,
            run_id: order.run_id.clone(),
            endpoint: self.endpoint.clone(),
            dir: dir.clone(),
            trace_every: order.trace_every,
            hang_timeout_ms: order.hang_timeout_ms,
            connect_timeout_ms: order.connect_timeout_ms,
            auth_file: self.opts.auth_file.clone(),
            tls: self.opts.tls.clone(),
            plant_timeout_ms: order.plant_timeout_ms,
        };
        let ids: Vec<usize> = order.ids.iter().map(|&i| i as usize).collect();
        let (exits, run) = (self.exits_tx.clone(), order.run_id.clone());
        let first = vec![0; ids.len()];
        let children = Children::spawn_at(
            &spec,
            &ids,
            incarnations.unwrap_or(first.as_slice()),
            move |id, incarnation, status| {
                exits.send((run.clone(), id, incarnation, status)).is_ok()
            },
        )?;
        let pids = children.pids().into_iter().map(|(_, pid)| pid).collect();
        eprintln!(
            "coordinator host {}: run {}: {} agents {}",
            self.opts.name,
            order.run_id,
            if incarnations.is_some() {
                "took the run up again, restarted"
            } else {
                "started"
            },
            crate::engine::id_list(&ids, 20)
        );
        self.runs.insert(
            order.run_id,
            Hosted {
                ids,
                dir,
                children,
                _watch: watch,
            },
        );
        Ok(pids)
    }

    /// One of a run's files (a trace or a log of one of its agents here).
    fn fetch(&self, run_id: &str, file: &str) -> Result<Vec<u8>, String> {
        let hosted = self
            .runs
            .get(run_id)
            .ok_or_else(|| format!("run {run_id} has no agents on this host"))?;
        let id = wire::check_file_name(file).map_err(|e| e.to_string())?;
        if !hosted.ids.contains(&id) {
            return Err(format!("agent {id} of run {run_id} is not on this host"));
        }
        if hosted.children.exit_status(id).is_none() {
            tracing::debug!("handing out {file} of agent {id}, which still runs");
        }
        let path = hosted.dir.join(file);
        std::fs::read(&path).map_err(|e| format!("reading {}: {e}", path.display()))
    }
}
