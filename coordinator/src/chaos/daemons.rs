//! The host daemons of `chaos --hosts-netns K`: one `coordinator host` per host
//! namespace (`ip netns exec`), joined to the coordinator's router, named `h1`…`hK`,
//! each writing under `<out>/hosts/<name>/` and logging to `<out>/hosts/<name>.log`.
//! A `host` fault SIGKILLs one (its agents die with it: they are started with
//! PR_SET_PDEATHSIG) and starts it again, same name and directory.
//!
//! No daemon outlives the run: each is its own process group leader, started with
//! PR_SET_PDEATHSIG (a coordinator killed outright takes them along), and when
//! [`Daemons`] drops each gets SIGTERM (it kills and reaps its agents), then SIGKILL
//! after a grace, and is reaped.

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

/// How long a daemon has to stop its agents after SIGTERM.
const GRACE: Duration = Duration::from_secs(3);

/// One daemon's way to be started (again).
struct Daemon {
    name: String,
    ns: String,
    child: Option<Child>,
}

/// Every host daemon of the run.
pub struct Daemons {
    exe: PathBuf,
    endpoint: String,
    dir: PathBuf,
    daemons: Vec<Daemon>,
}

/// Host k's name (1-based).
pub fn name(k: usize) -> String {
    format!("h{k}")
}

impl Daemons {
    /// Starts a daemon in each of `namespaces` (host k in `namespaces[k - 1]`),
    /// joined to `endpoint`, under `dir` (`<dir>/<name>/`, `<dir>/<name>.log`).
    pub fn start(namespaces: &[String], endpoint: &str, dir: &Path) -> Result<Daemons> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut d = Daemons {
            exe: std::env::current_exe().context("locating this executable")?,
            endpoint: endpoint.to_owned(),
            dir: dir.to_path_buf(),
            daemons: namespaces
                .iter()
                .enumerate()
                .map(|(i, ns)| Daemon {
                    name: name(i + 1),
                    ns: ns.clone(),
                    child: None,
                })
                .collect(),
        };
        for k in 1..=d.daemons.len() {
            d.start_one(k)?;
        }
        Ok(d)
    }

    /// Host k's daemon pid (0: not running).
    pub fn pid(&self, k: usize) -> u32 {
        self.daemons
            .get(k.wrapping_sub(1))
            .and_then(|d| d.child.as_ref())
            .map_or(0, Child::id)
    }

    /// Starts host k's daemon (again, after a kill); its pid.
    pub fn start_one(&mut self, k: usize) -> Result<u32> {
        let (exe, endpoint, dir) = (&self.exe, &self.endpoint, &self.dir);
        let d = self
            .daemons
            .get_mut(k.wrapping_sub(1))
            .with_context(|| format!("no host {k}"))?;
        let log_path = dir.join(format!("{}.log", d.name));
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .with_context(|| format!("opening {}", log_path.display()))?;
        let work = dir.join(&d.name);
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &d.ns])
            .arg(exe)
            .args([
                "host",
                "--name",
                d.name.as_str(),
                "--connect",
                endpoint.as_str(),
            ])
            .arg("--dir")
            .arg(&work)
            .stdin(Stdio::null())
            .stdout(log.try_clone().context("the daemon's log")?)
            .stderr(log)
            .process_group(0);
        // `ip netns exec` execs the daemon in place, which keeps the death signal.
        crate::process::children::die_with_parent(&mut cmd);
        let child = cmd
            .spawn()
            .with_context(|| format!("starting host daemon {} in {}", d.name, d.ns))?;
        let pid = child.id();
        d.child = Some(child);
        Ok(pid)
    }

    /// SIGKILLs host k's daemon and reaps it; its pid.
    pub fn kill(&mut self, k: usize) -> Result<u32> {
        let d = self
            .daemons
            .get_mut(k.wrapping_sub(1))
            .with_context(|| format!("no host {k}"))?;
        let mut child = d
            .child
            .take()
            .with_context(|| format!("host daemon {} is not running", d.name))?;
        let pid = child.id();
        child
            .kill()
            .with_context(|| format!("killing host daemon {} (pid {pid})", d.name))?;
        child
            .wait()
            .with_context(|| format!("reaping host daemon {} (pid {pid})", d.name))?;
        Ok(pid)
    }
}

impl Drop for Daemons {
    fn drop(&mut self) {
        let running: Vec<&mut Child> = self
            .daemons
            .iter_mut()
            .filter_map(|d| d.child.as_mut())
            .collect();
        for c in &running {
            // SAFETY: kill(2) on our own unreaped child.
            unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
        }
        let deadline = Instant::now() + GRACE;
        for c in running {
            loop {
                match c.try_wait() {
                    Ok(Some(_)) => break,
                    Ok(None) if Instant::now() < deadline => {
                        std::thread::sleep(Duration::from_millis(10))
                    }
                    _ => {
                        let _ = c.kill();
                        let _ = c.wait();
                        break;
                    }
                }
            }
        }
    }
}

/// The run's hosts as the injector acts on them: the daemons, and the LAN whose
/// veths a `link` fault takes down.
pub struct HostCtl<'a> {
    pub lan: &'a super::lan::Lan,
    pub daemons: Daemons,
}

fn io(e: anyhow::Error) -> std::io::Error {
    std::io::Error::other(format!("{e:#}"))
}

impl super::inject::HostActions for HostCtl<'_> {
    fn kill_daemon(&mut self, k: usize) -> std::io::Result<u32> {
        self.daemons.kill(k).map_err(io)
    }

    fn start_daemon(&mut self, k: usize) -> std::io::Result<u32> {
        self.daemons.start_one(k).map_err(io)
    }

    fn set_link(&mut self, k: usize, up: bool) -> std::io::Result<()> {
        self.lan.set_link(k, up).map_err(io)
    }
}
