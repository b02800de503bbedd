//! Every agent process of a plan, wherever it runs: the coordinator's own children
//! ([`Children`]) and the agents placed on host daemons ([`RemoteHost`]), behind one
//! type, so the run logic asks "agent 7's pid, its exit status, did all exit" without
//! knowing where agent 7 is.

use std::path::Path;
use std::process::ExitStatus;
use std::time::Duration;

use anyhow::{bail, Result};
use design::config::LOCAL_HOST;
use tokio::sync::mpsc;
use wire::SpawnOrder;

use super::inbox::Raw;
use super::remote::RemoteHost;
use crate::process::children::{Children, SpawnSpec};

/// Where each agent runs (`--hosts`): host names, and each agent's host (an index
/// into `hosts`, index = id − 1). The name `local` is the coordinator itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostPlan {
    pub hosts: Vec<String>,
    pub of_agent: Vec<usize>,
}

impl HostPlan {
    /// The hosts other than `local`.
    pub fn remote_hosts(&self) -> Vec<String> {
        self.hosts
            .iter()
            .filter(|h| *h != LOCAL_HOST)
            .cloned()
            .collect()
    }

    /// The host name of every agent (index = id − 1).
    pub fn names(&self) -> Vec<String> {
        self.of_agent
            .iter()
            .map(|&h| self.hosts[h].clone())
            .collect()
    }
}

/// The agent processes of one plan.
pub struct Fleet {
    local: Option<Children>,
    remote: Vec<RemoteHost>,
    /// Per agent (index = id − 1): `None` local, `Some(k)` on `remote[k]`.
    at: Vec<Option<usize>>,
    dir: std::path::PathBuf,
}

impl Fleet {
    /// Starts agents 1..=n: all as children of this process without `hosts`, else
    /// each where `hosts` places it. On a failure the ones already started are
    /// stopped (local ones killed; a host kills its own when this plan's coordinator
    /// token goes).
    pub async fn spawn(
        session: &zenoh::Session,
        spec: &SpawnSpec,
        n: usize,
        hosts: Option<&HostPlan>,
        tx: mpsc::UnboundedSender<Raw>,
    ) -> Result<Fleet> {
        let names: Vec<String> = match hosts {
            Some(h) => h.names(),
            None => vec![LOCAL_HOST.to_owned(); n],
        };
        let local_ids: Vec<usize> = (1..=n).filter(|&id| names[id - 1] == LOCAL_HOST).collect();
        let local = if local_ids.is_empty() {
            None
        } else {
            let t = tx.clone();
            Some(Children::spawn(spec, &local_ids, move |id, _, status| {
                t.send(Raw::Exited { id, status }).is_ok()
            })?)
        };
        let mut fleet = Fleet {
            local,
            remote: Vec::new(),
            at: vec![None; n],
            dir: spec.dir.clone(),
        };
        for host in hosts.map(HostPlan::remote_hosts).unwrap_or_default() {
            let ids: Vec<u32> = (1..=n)
                .filter(|&id| names[id - 1] == host)
                .map(|id| id as u32)
                .collect();
            if ids.is_empty() {
                continue;
            }
            let order = SpawnOrder {
                run_id: spec.run_id.clone(),
                ids,
                trace_every: spec.trace_every,
                hang_timeout_ms: spec.hang_timeout_ms,
                connect_timeout_ms: spec.connect_timeout_ms,
                plant_timeout_ms: spec.plant_timeout_ms,
            };
            let r = RemoteHost::spawn(session, &host, order, tx.clone()).await?;
            for &id in &r.ids {
                fleet.at[id - 1] = Some(fleet.remote.len());
            }
            fleet.remote.push(r);
        }
        Ok(fleet)
    }

    /// The host agent `id` runs on (`local` for this machine).
    pub fn host_of(&self, id: usize) -> &str {
        match self.at.get(id.wrapping_sub(1)).copied().flatten() {
            Some(k) => self.remote[k].name(),
            None => LOCAL_HOST,
        }
    }

    /// The agents a host runs.
    pub fn agents_on(&self, host: &str) -> Vec<usize> {
        (1..=self.at.len())
            .filter(|&id| self.host_of(id) == host)
            .collect()
    }

    /// Pid of agent `id` on its host; 0 if unknown.
    pub fn pid(&self, id: usize) -> u32 {
        match self.at.get(id.wrapping_sub(1)).copied().flatten() {
            Some(k) => {
                let r = &self.remote[k];
                r.ids.iter().position(|&i| i == id).map_or(0, |p| r.pids[p])
            }
            None => self.local.as_ref().map_or(0, |c| c.pid(id)),
        }
    }

    /// Pids of agents 1..=n.
    pub fn pids(&self) -> Vec<u32> {
        (1..=self.at.len()).map(|id| self.pid(id)).collect()
    }

    /// Agent `id`'s exit status if it has exited.
    pub fn exit_status(&self, id: usize) -> Option<ExitStatus> {
        match self.at.get(id.wrapping_sub(1)).copied().flatten() {
            Some(k) => self.remote[k].exit_status(id),
            None => self.local.as_ref()?.exit_status(id),
        }
    }

    /// Waits up to `wait` for every agent to exit by itself; true if they all did.
    pub async fn wait_all(&self, wait: Duration) -> bool {
        let deadline = tokio::time::Instant::now() + wait;
        if let Some(local) = &self.local {
            if !local.wait_all(wait).await {
                return false;
            }
        }
        loop {
            if self.remote.iter().all(RemoteHost::all_exited) {
                return true;
            }
            if tokio::time::Instant::now() >= deadline {
                return false;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Agents that exited with a failure status: (id, pid, status).
    pub fn failures(&self) -> Vec<(usize, u32, ExitStatus)> {
        let mut out = self
            .local
            .as_ref()
            .map(Children::failures)
            .unwrap_or_default();
        for r in &self.remote {
            out.extend(
                r.failures()
                    .into_iter()
                    .map(|(id, s)| (id, self.pid(id), s)),
            );
        }
        out.sort_by_key(|f| f.0);
        out
    }

    /// The last line a local agent wrote to its log (its error, when it exited with
    /// one it could not report over Zenoh), at most 300 characters; `None` for an
    /// agent on a host daemon or an empty log.
    pub fn last_log_line(&self, id: usize) -> Option<String> {
        use std::io::{Read, Seek, SeekFrom};
        if self.host_of(id) != LOCAL_HOST {
            return None;
        }
        let mut f =
            std::fs::File::open(self.dir.join("logs").join(format!("agent-{id}.log"))).ok()?;
        let len = f.metadata().ok()?.len();
        f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
        let mut tail = Vec::new();
        f.read_to_end(&mut tail).ok()?;
        let text = String::from_utf8_lossy(&tail);
        let line = text.lines().rev().map(str::trim).find(|l| !l.is_empty())?;
        Some(line.chars().take(300).collect())
    }

    /// The scenario directory of the plan (this machine's).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Starts agent `id`'s incarnation `n`, wherever it runs: a local child (see
    /// [`Children::respawn`]), or by a restart order to its host daemon. Returns
    /// the new pid.
    pub async fn respawn(&mut self, id: usize, n: u32) -> Result<u32> {
        match self.at.get(id.wrapping_sub(1)).copied().flatten() {
            Some(k) => Ok(self.remote[k].restart(&[id], &[n]).await?[0]),
            None => match &self.local {
                Some(local) => local.respawn(id, n),
                None => bail!("agent {id} was never started"),
            },
        }
    }

    /// Starts replacements of agents `ids` (all on `host`), agent `ids[i]` as
    /// incarnation `incarnations[i]`, with one order to the host; their pids.
    pub async fn respawn_on(
        &mut self,
        host: &str,
        ids: &[usize],
        incarnations: &[u32],
    ) -> Result<Vec<u32>> {
        let Some(r) = self.remote.iter_mut().find(|r| r.name() == host) else {
            bail!("no agent of this plan runs on host {host}");
        };
        r.restart(ids, incarnations).await
    }

    /// SIGKILLs agent `id` (a hung agent), wherever it runs: a local child at once
    /// (unless it is already reaped), a remote one by an order to its host sent on
    /// its own task. Its exit is reported as any other.
    pub fn kill(&self, id: usize) {
        match self.at.get(id.wrapping_sub(1)).copied().flatten() {
            Some(k) => self.remote[k].kill(id),
            None => {
                let pid = self.pid(id);
                if pid == 0 || self.exit_status(id).is_some() {
                    return;
                }
                // SAFETY: kill(2) on the pid of our own child, not yet reaped (its
                // exit status is unknown), so the pid is still its own.
                if unsafe { libc::kill(pid as i32, libc::SIGKILL) } != 0 {
                    tracing::warn!(
                        "killing agent {id} (pid {pid}): {}",
                        std::io::Error::last_os_error()
                    );
                }
            }
        }
    }

    /// After the run: every remote agent's trace and log copied here, then each
    /// host told to stop what is left of the run.
    pub async fn finish(&self, session: &zenoh::Session) -> Result<()> {
        let mut first_error = None;
        for r in &self.remote {
            if let Err(e) = r.fetch_files(session, &self.dir).await {
                first_error.get_or_insert(e);
            }
            if let Err(e) = r.stop(session).await {
                tracing::warn!("{e:#}");
            }
        }
        first_error.map_or(Ok(()), Err)
    }
}
