//! A host daemon lost mid-run under `--restart on-failure`: its liveliness token
//! went away (the daemon died, or its link was down for longer than the zenoh lease,
//! in which case the daemon, seeing the coordinator's token go, has killed the run's
//! agents itself). Its unfinished agents are dead to the run from then on: their
//! sessions are released, nothing of their old processes is acted on, and each is
//! pending a restart. When the token is back (the same name) within the deadline
//! (`--host-back-ms`), one restart order starts every one of them there at its
//! next incarnation, and they rejoin as any restarted agent does (`restart.rs`:
//! `Resume` from the coordinator's view of the wire). Not back in time, or with a
//! restart budget spent, the run fails naming the host and its agents.
//!
//! Counts stay exact as for a local death: an agent's session is released when its
//! host is lost, so its old process's samples still in flight count (they are on
//! the wire, and in the `Resume`'s events) until the replacement's session binds
//! the id, and are foreign from then on; nothing of the old process is counted after
//! the replacement resumes.
//!
//! Why apart from `restart.rs`: one agent's death is restarted at once; a host's
//! is a wait with a deadline and a batch.

use tokio::time::Instant;

use super::failure::RunFailure;
use super::observe::{emit, RunEvent};
use super::state::{Heard, HostDown, PlanRun};

impl PlanRun<'_> {
    /// Whether agent `id`'s host is down (lost, not back yet).
    pub fn on_down_host(&self, id: usize) -> bool {
        !self.hosts_down.is_empty() && self.hosts_down.contains_key(self.fleet.host_of(id))
    }

    /// Host `host` was lost with its unfinished agents `ids`: each is dead until the
    /// host is back. Fails at once if one of them has no restart left.
    pub fn host_lost(&mut self, host: &str, ids: Vec<usize>) -> Result<(), RunFailure> {
        if let Some(&spent) = ids.iter().find(|&&id| !self.restarts.allowed(id)) {
            return Err(RunFailure::HostNotRecovered {
                host: host.to_owned(),
                ids,
                why: format!(
                    "agent {spent} has spent its restart budget ({} restarts)",
                    self.restarts.max
                ),
            });
        }
        let now = Instant::now();
        for &id in &ids {
            self.bindings.release(id);
            self.ready[id - 1] = false;
            self.restarts.pending[id - 1].get_or_insert(now);
            // Lockstep counts the dead agent's instant as done (`Restarted`).
            self.queued.push_back(Heard::Restarted(id));
        }
        tracing::warn!(
            "host {host} lost: agents {} are dead until it is back (within {} ms)",
            super::failure::id_list(&ids, 20),
            self.opts.host_back.as_millis()
        );
        emit(&self.opts.observer, || RunEvent::HostLost {
            host: host.to_owned(),
            ids: ids.clone(),
        });
        self.hosts_down
            .insert(host.to_owned(), HostDown { since: now, ids });
        Ok(())
    }

    /// Host `host`'s token is back: if it was lost, every agent it had is restarted
    /// there with one order (their tokens then come up, and they are resumed).
    pub async fn host_back(&mut self, host: &str) -> Result<(), RunFailure> {
        let Some(down) = self.hosts_down.remove(host) else {
            return Ok(());
        };
        let ids = down.ids;
        let incarnations: Vec<u32> = ids
            .iter()
            .map(|&id| self.restarts.count[id - 1] + 1)
            .collect();
        let old: Vec<u32> = ids.iter().map(|&id| self.pid(id)).collect();
        let pids = self
            .fleet
            .respawn_on(host, &ids, &incarnations)
            .await
            .map_err(|e| RunFailure::HostNotRecovered {
                host: host.to_owned(),
                ids: ids.clone(),
                why: format!("it came back, but restarting them there failed: {e:#}"),
            })?;
        let how = format!("lost with host {host}");
        emit(&self.opts.observer, || RunEvent::HostBack {
            host: host.to_owned(),
            ids: ids.clone(),
        });
        for (k, &id) in ids.iter().enumerate() {
            self.restarted(id, incarnations[k], pids[k], &how);
            emit(&self.opts.observer, || RunEvent::Restarted {
                id,
                old_pid: old[k],
                pid: pids[k],
                how: how.clone(),
            });
        }
        tracing::warn!(
            "host {host} is back after {} ms: agents {} restarted there",
            down.since.elapsed().as_millis(),
            super::failure::id_list(&ids, 20)
        );
        Ok(())
    }

    /// When the first lost host's wait ends.
    pub fn host_deadline(&self) -> Option<Instant> {
        self.hosts_down
            .values()
            .map(|d| d.since + self.opts.host_back)
            .min()
    }

    /// Fails the run for a lost host not back within the deadline.
    pub fn check_hosts_down(&self) -> Result<(), RunFailure> {
        let now = Instant::now();
        match self
            .hosts_down
            .iter()
            .find(|(_, d)| now >= d.since + self.opts.host_back)
        {
            Some((host, d)) => Err(RunFailure::HostNotRecovered {
                host: host.clone(),
                ids: d.ids.clone(),
                why: format!(
                    "it did not come back within {} ms (--host-back-ms), so they could \
                     not be restarted",
                    self.opts.host_back.as_millis()
                ),
            }),
            None => Ok(()),
        }
    }
}
