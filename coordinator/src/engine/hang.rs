//! A hung agent in real time: silent for longer than the hang timeout. Without
//! `--restart`, or once its restart budget is spent, the run fails naming it; with
//! restarts left, the coordinator kills it (SIGKILL: a stopped or wedged process
//! cannot be asked to exit) and the restart machinery (`restart.rs`) starts a
//! replacement when the child reaper reports the exit, as for any death.
//!
//! When more than half the agents watched are silent at once, the coordinator or the
//! machine is what fell behind: the run fails as without restarts, saying so,
//! rather than killing the swarm one agent after the other. (A silence while the
//! overload watch, `pace.rs`, sees the swarm behind never gets here: `realtime.rs`
//! stops the run as the overload, with the watch's figures; this is the case the
//! watch could not judge yet.)
//!
//! Why apart from `realtime.rs`: the choice between failing and restarting is the
//! restart policy's, and `coordinator chaos` relies on it (a long SIGSTOP must be
//! detected and survived).

use std::time::Duration;

use design::config::LOCAL_HOST;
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
        let restartable = self.running
            && self.restarts.allowed(id)
            && self.fleet.host_of(id) == LOCAL_HOST
            && pid != 0;
        if !restartable {
            return Err(RunFailure::Hung { id, pid, what });
        }
        // Half the swarm silent at once is the machine or the router falling behind,
        // not hung agents: killing them all would only make it worse.
        let now = Instant::now();
        let watched: Vec<usize> = (1..=self.swarm.n)
            .filter(|&j| !self.finished[j - 1] && !self.restarts.is_pending(j))
            .collect();
        let all_silent = watched
            .iter()
            .filter(|&&j| self.inbox.heard.silence(j, now) > self.opts.hang)
            .count();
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
        if self.fleet.exit_status(id).is_none() {
            // SAFETY: kill(2) on the pid of our own child, not yet reaped (its exit
            // status is unknown), so the pid is still its own.
            let rc = unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            if rc != 0 {
                tracing::warn!(
                    "killing hung agent {id} (pid {pid}): {}",
                    std::io::Error::last_os_error()
                );
            }
        }
        tracing::warn!("agent {id} (pid {pid}) hung: {what}; killed to be restarted");
        // Not silent any more while it is replaced: its exit and the replacement's
        // token follow (or the restart fails, naming it).
        self.restarts.pending[id - 1] = Some(Instant::now());
        self.ready[id - 1] = false;
        emit(&self.opts.observer, || RunEvent::Hung { id, pid, silent });
        Ok(())
    }
}
