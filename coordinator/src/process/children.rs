//! The agent processes of one plan, as direct children of the coordinator (or of a
//! host daemon, `coordinator host`, for the agents placed on it), and the guarantee
//! that none outlives it: [`Children`] kills (SIGKILL) and reaps every child
//! still running when it is dropped — on success, on error, on Ctrl-C (the run future
//! is dropped) and on panic (unwinding drops it).
//!
//! A poller task notices a child's exit within [`POLL`] and reports it with its exit
//! status and incarnation (0 the first process of the agent, n its n-th
//! replacement), so the run can stop with a message naming the agent, and a report
//! about a process already replaced is recognised as such.
//!
//! Should this process die without unwinding (SIGKILL), its agents die with it:
//! each is started with `--exit-with-parent --parent-pid <this pid>`, and asks the
//! kernel first thing for `PR_SET_PDEATHSIG` = SIGKILL (a stopped agent too, which
//! could not notice its parent's death by itself), stopping at once if its parent is
//! already another. With no code to run between fork and exec, std starts each agent
//! with `posix_spawn` (no copy of this process's page tables).

use std::fs;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use anyhow::{Context, Result};

/// How often the children are polled for an exit.
const POLL: Duration = Duration::from_millis(20);

/// How to start one agent process.
#[derive(Debug, Clone)]
pub struct SpawnSpec {
    /// The program: the coordinator itself (then `agent` is the first argument) or a
    /// standalone `agent` binary.
    pub program: PathBuf,
    /// Whether `program` needs the `agent` subcommand.
    pub subcommand: bool,
    pub run_id: String,
    pub endpoint: String,
    /// The scenario directory: traces go to `DIR/trace`, logs to `DIR/logs`.
    pub dir: PathBuf,
    pub trace_every: u64,
    pub hang_timeout_ms: u64,
    /// How long an agent keeps trying to reach the router and get its slice.
    pub connect_timeout_ms: u64,
    /// The router's auth file, passed on to the agents (`--auth-file`).
    pub auth_file: Option<PathBuf>,
    /// TLS files, checked, passed on to the agents (`--tls-ca`, `--tls-cert`,
    /// `--tls-key`): they check the router with the CA and present the certificate.
    pub tls: Option<net::Tls>,
    /// How long an agent waits for its external plant's measurement.
    pub plant_timeout_ms: u64,
}

/// The program that runs agents: a standalone `agent` binary (`--agent-bin`), or this
/// executable with its `agent` subcommand (then the flag is true).
pub fn agent_program(agent_bin: Option<&std::path::Path>) -> Result<(PathBuf, bool)> {
    match agent_bin {
        Some(p) => Ok((p.to_path_buf(), false)),
        None => Ok((
            std::env::current_exe().context("locating this executable")?,
            true,
        )),
    }
}

/// An `--auth-file`, checked before any socket or process, as the absolute path the
/// agents get.
pub fn checked_auth_file(path: Option<&std::path::Path>) -> Result<Option<PathBuf>> {
    let Some(path) = path else {
        return Ok(None);
    };
    net::read_credentials(path)?;
    let abs = fs::canonicalize(path).with_context(|| format!("locating {}", path.display()))?;
    Ok(Some(abs))
}

struct Slot {
    id: usize,
    pid: u32,
    incarnation: u32,
    child: Child,
    /// Set once the child has been reaped.
    exit: Option<ExitStatus>,
    reported: bool,
}

/// Every agent process of a plan.
pub struct Children {
    slots: Arc<Mutex<Vec<Slot>>>,
    poller: Option<tokio::task::JoinHandle<()>>,
    /// How they were started (for a restart).
    spec: SpawnSpec,
}

fn lock(slots: &Mutex<Vec<Slot>>) -> MutexGuard<'_, Vec<Slot>> {
    // A panic while holding the lock must not stop the reaping.
    slots.lock().unwrap_or_else(|e| e.into_inner())
}

impl Children {
    /// Spawns the agents `ids` (1-based). Each exit is passed to `on_exit` (id,
    /// incarnation, status; within [`POLL`]) until it returns false. On a failure the
    /// ones already started are killed.
    pub fn spawn(
        spec: &SpawnSpec,
        ids: &[usize],
        on_exit: impl Fn(usize, u32, ExitStatus) -> bool + Send + 'static,
    ) -> Result<Children> {
        Children::spawn_at(spec, ids, &vec![0; ids.len()], on_exit)
    }

    /// [`Children::spawn`] with agent `ids[i]` started as incarnation
    /// `incarnations[i]` (a host daemon taking up a run again after it lost it: its
    /// logs are then `logs/agent-<id>.restart-<n>.log`).
    pub fn spawn_at(
        spec: &SpawnSpec,
        ids: &[usize],
        incarnations: &[u32],
        on_exit: impl Fn(usize, u32, ExitStatus) -> bool + Send + 'static,
    ) -> Result<Children> {
        let logs = spec.dir.join("logs");
        fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
        let mut children = Children {
            slots: Arc::new(Mutex::new(Vec::with_capacity(ids.len()))),
            poller: None,
            spec: spec.clone(),
        };
        for (&id, &incarnation) in ids.iter().zip(incarnations) {
            let log = match incarnation {
                0 => format!("agent-{id}.log"),
                n => format!("agent-{id}.restart-{n}.log"),
            };
            let child = spawn_one(spec, id, &logs.join(log))
                .with_context(|| format!("starting agent {id} ({})", spec.program.display()))?;
            let pid = child.id();
            lock(&children.slots).push(Slot {
                id,
                pid,
                incarnation,
                child,
                exit: None,
                reported: false,
            });
        }
        let slots = Arc::clone(&children.slots);
        children.poller = Some(tokio::spawn(async move {
            loop {
                tokio::time::sleep(POLL).await;
                for (id, incarnation, status) in poll(&slots) {
                    if !on_exit(id, incarnation, status) {
                        return;
                    }
                }
            }
        }));
        Ok(children)
    }

    /// Starts a new process for agent `id`, whose previous one has exited (it is
    /// reaped, killed first if it still runs); its log goes to
    /// `logs/agent-<id>.restart-<n>.log`. Returns the new pid.
    pub fn respawn(&self, id: usize, n: u32) -> Result<u32> {
        let log = self
            .spec
            .dir
            .join("logs")
            .join(format!("agent-{id}.restart-{n}.log"));
        let mut slots = lock(&self.slots);
        let slot = slots
            .iter_mut()
            .find(|s| s.id == id)
            .with_context(|| format!("agent {id} was never started"))?;
        if slot.exit.is_none() {
            let _ = slot.child.kill();
            slot.exit = slot.child.wait().ok();
        }
        let child = spawn_one(&self.spec, id, &log)
            .with_context(|| format!("restarting agent {id} ({})", self.spec.program.display()))?;
        slot.pid = child.id();
        slot.incarnation = n;
        slot.child = child;
        slot.exit = None;
        slot.reported = false;
        Ok(slot.pid)
    }

    /// Whether agent `id` is one of these children.
    pub fn has(&self, id: usize) -> bool {
        lock(&self.slots).iter().any(|s| s.id == id)
    }

    /// SIGKILLs agent `id` if its process is incarnation `incarnation` and still
    /// running (unreaped, so the pid is still its own); whether it was. Its exit is
    /// reported by the poller as any other.
    pub fn kill_incarnation(&self, id: usize, incarnation: u32) -> bool {
        let mut slots = lock(&self.slots);
        let Some(slot) = slots.iter_mut().find(|s| s.id == id) else {
            return false;
        };
        if slot.incarnation != incarnation || slot.exit.is_some() {
            return false;
        }
        if let Ok(Some(status)) = slot.child.try_wait() {
            slot.exit = Some(status);
            return false;
        }
        slot.child.kill().is_ok()
    }

    /// Pid of agent `id` (1-based); 0 if unknown.
    pub fn pid(&self, id: usize) -> u32 {
        lock(&self.slots)
            .iter()
            .find(|s| s.id == id)
            .map_or(0, |s| s.pid)
    }

    /// (id, pid) of every agent, in spawn order.
    pub fn pids(&self) -> Vec<(usize, u32)> {
        lock(&self.slots).iter().map(|s| (s.id, s.pid)).collect()
    }

    /// Agent `id`'s exit status if it has exited (reaping it now if needed).
    pub fn exit_status(&self, id: usize) -> Option<ExitStatus> {
        let mut slots = lock(&self.slots);
        let slot = slots.iter_mut().find(|s| s.id == id)?;
        if slot.exit.is_none() {
            if let Ok(Some(status)) = slot.child.try_wait() {
                slot.exit = Some(status);
            }
        }
        slot.exit
    }

    /// Waits up to `wait` for every child to exit by itself; true if they all did.
    pub async fn wait_all(&self, wait: Duration) -> bool {
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            let _ = poll(&self.slots);
            if lock(&self.slots).iter().all(|s| s.exit.is_some()) {
                return true;
            }
            if tokio::time::Instant::now() >= deadline {
                return false;
            }
            tokio::time::sleep(POLL).await;
        }
    }

    /// Agents that exited with a failure status, with it.
    pub fn failures(&self) -> Vec<(usize, u32, ExitStatus)> {
        lock(&self.slots)
            .iter()
            .filter_map(|s| s.exit.filter(|e| !e.success()).map(|e| (s.id, s.pid, e)))
            .collect()
    }

    /// SIGKILLs and reaps every child still running.
    pub fn kill_all(&self) {
        let mut slots = lock(&self.slots);
        for s in slots.iter_mut().filter(|s| s.exit.is_none()) {
            let _ = s.child.kill();
        }
        for s in slots.iter_mut().filter(|s| s.exit.is_none()) {
            match s.child.wait() {
                Ok(status) => s.exit = Some(status),
                Err(e) => tracing::error!("reaping agent {} (pid {}): {e}", s.id, s.pid),
            }
        }
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        if let Some(p) = self.poller.take() {
            p.abort();
        }
        self.kill_all();
    }
}

/// Whether some child of this process has exited, without reaping it (waitid with
/// `WNOWAIT`): one system call per poll instead of one `try_wait` per child, which at
/// a thousand agents every 20 ms was 50,000 calls a second.
fn some_child_exited() -> bool {
    // SAFETY: waitid only writes into the zeroed siginfo we pass; with WNOWAIT it
    // leaves the child waitable for `try_wait` below.
    let mut info: libc::siginfo_t = unsafe { std::mem::zeroed() };
    let r = unsafe {
        libc::waitid(
            libc::P_ALL,
            0,
            &mut info,
            libc::WEXITED | libc::WNOHANG | libc::WNOWAIT,
        )
    };
    // 0 with no pid: children, none exited; -1: none at all (ECHILD) or an error,
    // in which case scanning is the safe answer only if there are children.
    match r {
        0 => (unsafe { info.si_pid() }) != 0,
        _ => std::io::Error::last_os_error().raw_os_error() != Some(libc::ECHILD),
    }
}

/// Reaps the children that exited; returns those not reported yet (id,
/// incarnation, status).
fn poll(slots: &Mutex<Vec<Slot>>) -> Vec<(usize, u32, ExitStatus)> {
    let mut out = Vec::new();
    let scan = some_child_exited();
    for s in lock(slots).iter_mut() {
        if scan && s.exit.is_none() {
            if let Ok(Some(status)) = s.child.try_wait() {
                s.exit = Some(status);
            }
        }
        if let (Some(status), false) = (s.exit, s.reported) {
            s.reported = true;
            out.push((s.id, s.incarnation, status));
        }
    }
    out
}

fn spawn_one(spec: &SpawnSpec, id: usize, log_path: &std::path::Path) -> Result<Child> {
    let log =
        fs::File::create(log_path).with_context(|| format!("creating {}", log_path.display()))?;
    let mut cmd = Command::new(&spec.program);
    cmd.arg0("agent");
    if spec.subcommand {
        cmd.arg("agent");
    }
    cmd.arg("--id")
        .arg(id.to_string())
        .arg("--run")
        .arg(&spec.run_id)
        .arg("--connect")
        .arg(&spec.endpoint)
        .arg("--out")
        .arg(&spec.dir)
        .arg("--trace-every")
        .arg(spec.trace_every.to_string())
        .arg("--hang-timeout-ms")
        .arg(spec.hang_timeout_ms.to_string())
        .arg("--connect-timeout-ms")
        .arg(spec.connect_timeout_ms.to_string())
        .arg("--plant-timeout-ms")
        .arg(spec.plant_timeout_ms.to_string())
        .arg("--exit-with-parent")
        .arg("--parent-pid")
        .arg(std::process::id().to_string());
    if let Some(path) = &spec.auth_file {
        cmd.arg("--auth-file").arg(path);
    }
    if let Some(tls) = &spec.tls {
        cmd.args(agent::tls_flags(tls));
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(log))
        // Its own process group: a terminal's Ctrl-C reaches the coordinator only,
        // which then stops its agents in order.
        .process_group(0);
    // No `pre_exec` here (the agent asks for PR_SET_PDEATHSIG itself, checking
    // `--parent-pid`): without one, std starts the child with `posix_spawn`, which
    // shares this process's memory until the exec instead of copying its page tables
    // (a fork per agent, with the router's tables and a thousand sessions in them,
    // was a fifth of a 1000-agent start-up, BENCHMARKS.md).
    if std::env::var_os("ZENOH_RUNTIME").is_none() {
        cmd.env("ZENOH_RUNTIME", net::AGENT_ZENOH_RUNTIME);
    }
    Ok(cmd.spawn()?)
}

/// "exited with status 1", "killed by signal 9 (SIGKILL)".
/// The child `cmd` starts gets SIGKILL when this process dies (`PR_SET_PDEATHSIG`,
/// set between fork and exec: for children that cannot set it themselves, such as
/// the chaos bench's host daemons; agents set it themselves, above).
/// PDEATHSIG fires when the thread that forked exits: children are spawned from the
/// run's own task, which `block_on` drives on the main thread, alive as long as the
/// process is.
pub fn die_with_parent(cmd: &mut Command) {
    let parent = std::process::id() as libc::pid_t;
    // SAFETY: between fork and exec only async-signal-safe calls (prctl, getppid).
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent died before the prctl took effect: nobody would kill us.
            if libc::getppid() != parent {
                return Err(std::io::Error::other("the parent exited during spawn"));
            }
            Ok(())
        });
    }
}

/// Keeps agent `id`'s trace so far as `trace/agent-<id>.before-restart-<n>.csv`
/// under the scenario directory `dir`, before its replacement `n` starts (the
/// pieces `engine/stitch.rs` makes whole again).
pub fn keep_trace(dir: &std::path::Path, id: usize, n: u32) {
    let trace = dir.join("trace").join(format!("agent-{id}.csv"));
    if trace.exists() {
        let kept = dir
            .join("trace")
            .join(format!("agent-{id}.before-restart-{n}.csv"));
        if let Err(e) = std::fs::rename(&trace, &kept) {
            tracing::warn!("keeping {}: {e}", trace.display());
        }
    }
}

pub fn describe(status: ExitStatus) -> String {
    if let Some(sig) = status.signal() {
        let core = if status.core_dumped() {
            ", core dumped"
        } else {
            ""
        };
        format!("killed by signal {sig} ({}{core})", signal_name(sig))
    } else if let Some(code) = status.code() {
        format!("exited with status {code}")
    } else {
        "exited".to_owned()
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGALRM => "SIGALRM",
        libc::SIGTERM => "SIGTERM",
        libc::SIGUSR1 => "SIGUSR1",
        libc::SIGUSR2 => "SIGUSR2",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describes_exit_statuses() {
        assert_eq!(
            describe(ExitStatus::from_raw(9)),
            "killed by signal 9 (SIGKILL)"
        );
        assert_eq!(
            describe(ExitStatus::from_raw(1 << 8)),
            "exited with status 1"
        );
    }
}
