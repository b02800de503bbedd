//! A hung agent in real time: silent for longer than the hang timeout. Without
//! `--restart`, or once its restart budget is spent, the run fails naming it; with
//! restarts left, the coordinator kills it (SIGKILL: a stopped or wedged process
//! cannot be asked to exit) and the restart machinery (`restart.rs`) starts a
//! replacement when the child reaper reports the exit, as for any death.
//!
//! An agent on a host daemon is killed there by an order (`Kill`, of its current
//! incarnation), sent without waiting: a host whose every agent is silent is cut
//! off (its link down, or the daemon stopped), the order waits for the link, and if
//! the host's token goes first the host's own recovery (`hostloss.rs`) takes over.
//!
//! When more than half the agents watched are silent at once, the coordinator or the
//! machine is what fell behind: the run fails as without restarts, saying so,
//! rather than killing the swarm one agent after the other. A cut-off host's agents
//! are not counted in that half: their silence is the host's. (A silence while the
//! overload watch, `pace.rs`, sees the swarm behind never gets here: `realtime.rs`
//! stops the run as the overload, with the watch's figures; this is the case the
//! watch could not judge yet.)
//!
//! Why apart from `realtime.rs`: the choice between failing and restarting is the
//! restart policy's, and `coordinator chaos` relies on it (a long SIGSTOP must be
//! detected and survived).

use std::time::Duration;

use tokio::time::Instant;

use super::failure::RunFailure;
use super::observe::{emit, RunEvent};
use super::state::PlanRun;

impl PlanRun<'_> {
    /// Agent `id` has been silent for `silent` (longer than the hang timeout):
    /// killed for a restart when one is allowed, else the run's failure.
    pub fn on_silent(&mut self, id: usize, silent: Duration) -> Result<(), RunFailure> {
        let pid = self.pid(id);
        let what = format!(
            "no sample or heartbeat for {} ms",
            silent.max(self.opts.hang).as_millis()
        );
        let restartable = self.running && self.restarts.allowed(id) && pid != 0;
        if !restartable {
            return Err(RunFailure::Hung { id, pid, what });
        }
        // Half the swarm silent at once is the machine or the router falling behind,
        // not hung agents: killing them all would only make it worse.
        let now = Instant::now();
        let silent_now = |j: usize| self.inbox.heard.silence(j, now) > self.opts.hang;
        let watched: Vec<usize> = (1..=self.swarm.n)
            .filter(|&j| !self.finished[j - 1] && !self.restarts.is_pending(j))
            .collect();
        let cut_off = |host: &str| {
            host != design::config::LOCAL_HOST
                && watched
                    .iter()
                    .filter(|&&j| self.fleet.host_of(j) == host)
                    .all(|&j| silent_now(j))
        };
        let host = self.fleet.host_of(id).to_owned();
        if cut_off(&host) {
            let ids: Vec<usize> = watched
                .iter()
                .copied()
                .filter(|&j| self.fleet.host_of(j) == host && self.restarts.allowed(j))
                .collect();
            tracing::warn!(
                "every agent of host {host} is silent ({what}): it is cut off; killing \
                 agents {} there to restart them",
                super::failure::id_list(&ids, 20)
            );
            for j in ids {
                let silent = self.inbox.heard.silence(j, now);
                self.kill_hung(j, silent);
            }
            return Ok(());
        }
        let watched: Vec<usize> = watched
            .iter()
            .copied()
            .filter(|&j| !cut_off(self.fleet.host_of(j)))
            .collect();
        let all_silent = watched.iter().filter(|&&j| silent_now(j)).count();
        if watched.len() > 1 && 2 * all_silent > watched.len() {
            return Err(RunFailure::Hung {
                id,
                pid,
                what: format!(
                    "{what}, and so were {all_silent} of {} agents at once: the machine or the \
                     router is overloaded, not one agent; nobody was restarted{}",
                    watched.len(),
                    self.inbox
                        .pace
                        .as_ref()
                        .and_then(|p| p.last_window_line())
                        .map(|l| format!(" ({l})"))
                        .unwrap_or_default()
                ),
            });
        }
        tracing::warn!("agent {id} (pid {pid}) hung: {what}; killed to be restarted");
        self.kill_hung(id, silent);
        Ok(())
    }

    /// Kills hung agent `id` (wherever it runs) for a restart.
    fn kill_hung(&mut self, id: usize, silent: Duration) {
        let pid = self.pid(id);
        self.fleet.kill(id);
        // Not silent any more while it is replaced: its exit and the replacement's
        // token follow (or the restart fails, naming it).
        self.restarts.pending[id - 1] = Some(Instant::now());
        self.ready[id - 1] = false;
        emit(&self.opts.observer, || RunEvent::Hung { id, pid, silent });
    }
}
