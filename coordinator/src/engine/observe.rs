//! What the engine tells an observer while a plan runs: the agents' pids when the
//! instants start, every restart with the old and the new pid, every hang it acted
//! on, every replacement resumed, every host daemon lost and back.
//!
//! Why this exists: `coordinator chaos` injects faults into a running swarm and must
//! know the live pids and when (and by what) each fault was noticed; the tests and
//! benches may want the same. An optional callback in [`super::RunOptions`] gives
//! them that without the engine knowing who listens. The callback runs on the run's
//! own task: it must return at once (send into a channel, never wait).

use std::sync::Arc;
use std::time::Duration;

/// One thing the engine noticed or did, as it happens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunEvent {
    /// The plan's instants are about to start: every agent's pid (index id − 1).
    Running { pids: Vec<u32> },
    /// Agent `id`'s process (`old_pid`) was found gone mid-run (`how`: its exit
    /// status, as the child reaper saw it) and a replacement started as `pid`.
    Restarted {
        id: usize,
        old_pid: u32,
        pid: u32,
        how: String,
    },
    /// Agent `id` (`pid`) was silent for longer than the hang timeout; under
    /// `--restart` it was killed (SIGKILL) so that it is restarted.
    Hung {
        id: usize,
        pid: u32,
        silent: Duration,
    },
    /// Replacement `id` (`pid`) was sent its `Resume` and carries on from
    /// `from_instant`.
    Resumed {
        id: usize,
        pid: u32,
        from_instant: u64,
    },
    /// Host daemon `host`'s liveliness token went away mid-run; under `--restart`
    /// its agents `ids` are dead until it is back.
    HostLost { host: String, ids: Vec<usize> },
    /// Host `host`'s token is back and its agents `ids` were ordered restarted there
    /// (each also told as `Restarted`).
    HostBack { host: String, ids: Vec<usize> },
}

/// The callback of [`super::RunOptions::observer`].
#[derive(Clone)]
pub struct Observer(Arc<dyn Fn(RunEvent) + Send + Sync>);

impl Observer {
    pub fn new(f: impl Fn(RunEvent) + Send + Sync + 'static) -> Observer {
        Observer(Arc::new(f))
    }
}

impl std::fmt::Debug for Observer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Observer(..)")
    }
}

/// Hands `event()` to `observer`, if there is one (the event is built only then).
pub fn emit(observer: &Option<Observer>, event: impl FnOnce() -> RunEvent) {
    if let Some(o) = observer {
        (o.0)(event());
    }
}
