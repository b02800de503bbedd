//! `--restart on-failure`: an agent process that dies mid-run is started again for
//! the same id, and carries on from the last sample its predecessor published.
//!
//! How the replacement learns where to resume: one `Control::Resume` from the
//! coordinator, on the agent's own control key, once its liveliness token shows its
//! subscribers are in place. It holds the predecessor's last sample, the latest sample
//! of each neighbour and the predecessor's events, all as the coordinator saw them on
//! the wire: the coordinator already decodes and validates every sample to count it,
//! so it holds the latest of each agent at no extra cost, and the whole resume point
//! arrives in one message that is consistent by construction (in lockstep, it is sent
//! when every other agent's `StepDone` of the instant is in, so no sample of it can
//! still be on its way). zenoh-ext's publisher caches would do the same with a cache,
//! heartbeats and a late-joiner query per agent — extra keys and traffic on every
//! agent of a 1,000-agent swarm for an event that is rare.
//!
//! In lockstep the swarm waits for the replacement (no `Step` goes out meanwhile); in
//! real time the others carry on with the samples they hold.

use anyhow::Result;
use tokio::time::Instant;
use wire::{Control, Mode};

use super::failure::RunFailure;
use super::state::{Heard, PlanRun};

impl PlanRun<'_> {
    /// Starts a replacement for agent `id`, whose process died (`how`), wherever it
    /// ran (a local child, or by a restart order to its host daemon): its trace so
    /// far is kept as `trace/agent-<id>.before-restart-<n>.csv` (here, or by the host).
    pub async fn restart(&mut self, id: usize, how: &str) -> Result<(), RunFailure> {
        let n = self.restarts.count[id - 1] + 1;
        let old_pid = self.pid(id);
        crate::process::children::keep_trace(self.fleet.dir(), id, n);
        // The replacement's session asks for the slice: let it bind the id.
        self.bindings.release(id);
        let pid = self
            .fleet
            .respawn(id, n)
            .await
            .map_err(|e| RunFailure::Failed {
                id,
                pid: old_pid,
                message: format!("{how}, and could not be restarted: {e:#}"),
            })?;
        self.restarted(id, n, pid, how);
        tracing::warn!("agent {id} (pid {old_pid}) {how}; restarted as pid {pid}");
        Ok(())
    }

    /// Books replacement `id` (incarnation `n`, `pid`), started because `how`:
    /// counted, named in run.json at once, pending its `Resume`.
    pub fn restarted(&mut self, id: usize, n: u32, pid: u32, how: &str) {
        self.restarts.count[id - 1] = n;
        // run.json names the new process at once (written whole, then renamed).
        let info = &mut self.run_json.info;
        if let Some(p) = info.agent_pids.get_mut(id - 1) {
            *p = pid;
        }
        if let Some(k) = info.agent_incarnations.get_mut(id - 1) {
            *k = n;
        }
        self.run_json.write_or_warn();
        // From when its predecessor was found dead (or hung, or its host lost).
        self.restarts.pending[id - 1].get_or_insert_with(Instant::now);
        self.ready[id - 1] = false;
        tracing::debug!("agent {id} incarnation {n} (pid {pid}): {how}");
    }

    /// Sends replacement `id` its targets (leaders) and `Resume` at `from_instant`.
    pub async fn resume(
        &mut self,
        id: usize,
        mode: Mode,
        start_unix_ns: u64,
        period_ns: u64,
        from_instant: u64,
    ) -> Result<()> {
        let i = id - 1;
        // Everyone learns the replacement's session (it is subscribed: its token is
        // up), before its first sample can reach them. An agent still being replaced
        // (say, on a host not back yet) is named by its dead process's session until
        // its own resume announces the new one.
        let sources = self.bindings.all_or_released().map_err(|missing| {
            anyhow::anyhow!("agent {missing} has no session bound while resuming agent {id}")
        })?;
        self.run_json.info.agent_sources = sources.iter().map(wire::listener::source_hex).collect();
        self.run_json.write_or_warn();
        self.control
            .broadcast(&Control::Members { sources })
            .await?;
        if self.swarm.roles[i] == design::config::Role::Leader {
            for msg in super::setup::target_messages(self, i)? {
                self.control.send_to(id, &msg).await?;
            }
        }
        let neighbours = self.swarm.neighbours[i]
            .iter()
            .filter_map(|nb| self.inbox.last[nb.index].clone())
            .collect();
        // Events strictly before the first instant of the replacement.
        let events: Vec<u64> = self.inbox.wire.events[i]
            .iter()
            .copied()
            .filter(|&k| k < from_instant)
            .collect();
        let resume = Control::Resume {
            mode,
            steps: self.plan.steps as u64,
            start_unix_ns,
            period_ns,
            from_instant,
            own: self.inbox.last[i].clone(),
            neighbours,
            events,
        };
        self.control.send_to(id, &resume).await?;
        if let Some(since) = self.restarts.pending[i].take() {
            self.restarts.rejoin[i].push(since.elapsed());
        }
        self.inbox.heard.touch(id, Instant::now());
        Ok(())
    }

    /// Lockstep: waits until every pending replacement is up (its token seen), then
    /// resumes them all at `from_instant` (all at the end: a resumed agent's
    /// `StepDone` of `from_instant` belongs to the next instant's count). Other
    /// statuses meanwhile are target acknowledgements (ignored) or errors.
    pub async fn resume_pending_lockstep(
        &mut self,
        from_instant: u64,
        period_ns: u64,
    ) -> Result<()> {
        let wait = self.opts.ready_timeout;
        let deadline = Instant::now() + wait;
        while let Some(i) =
            (0..self.swarm.n).find(|&i| self.restarts.pending[i].is_some() && !self.ready[i])
        {
            let id = i + 1;
            match self.next(deadline).await? {
                Some(Heard::Ready) | Some(Heard::Restarted(_)) => {}
                Some(Heard::Status(_, wire::Status::TargetAck { .. })) => {}
                Some(Heard::Status(from, s)) => {
                    return Err(RunFailure::Protocol {
                        id: from,
                        pid: self.pid(from),
                        what: format!("sent {s:?} while agent {id} was restarting"),
                    }
                    .into())
                }
                None => {
                    return Err(RunFailure::Deadline {
                        what: format!("the liveliness token of restarted agent {id}"),
                        ms: wait.as_millis() as u64,
                    }
                    .into())
                }
            }
        }
        let up: Vec<usize> = (1..=self.swarm.n)
            .filter(|&id| self.restarts.is_pending(id))
            .collect();
        for id in up {
            self.resume(id, Mode::Lockstep, net::unix_ns(), period_ns, from_instant)
                .await?;
        }
        Ok(())
    }
}
