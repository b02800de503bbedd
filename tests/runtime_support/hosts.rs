//! Several "machines" on one: network namespaces joined by veth pairs on a bridge,
//! made by the test itself and removed when its guard drops (on success, failure or
//! panic), and host daemons (`coordinator host`) running inside them.
//!
//! Layout for hosts h1, h2, …: namespace `<tag>-c` holds the coordinator and a bridge
//! with 10.77.0.1/24; namespace `<tag>-<k>` holds host k at 10.77.0.(k + 1), its veth
//! end attached to the bridge. Every address lives only inside these namespaces.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The coordinator's address on the test LAN.
pub const COORDINATOR_IP: &str = "10.77.0.1";

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("running ip {args:?}: {e} (iproute2 is needed)"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// The namespaces of one test; removed on drop.
pub struct Lan {
    tag: String,
    hosts: usize,
}

impl Lan {
    /// Builds the coordinator's namespace and `hosts` host namespaces. Needs root
    /// (CAP_NET_ADMIN), as CI has; any failure removes what was made and panics.
    pub fn create(hosts: usize) -> Lan {
        let tag = format!("asw{}", std::process::id() % 100_000);
        let lan = Lan { tag, hosts: 0 };
        let mut lan = lan;
        if let Err(e) = lan.build(hosts) {
            drop(lan);
            panic!("building the test's network namespaces: {e}");
        }
        lan
    }

    fn build(&mut self, hosts: usize) -> Result<(), String> {
        let c = self.coordinator_ns();
        ip(&["netns", "add", &c])?;
        ip(&["-n", &c, "link", "set", "lo", "up"])?;
        ip(&["-n", &c, "link", "add", "br0", "type", "bridge"])?;
        ip(&[
            "-n",
            &c,
            "addr",
            "add",
            &format!("{COORDINATOR_IP}/24"),
            "dev",
            "br0",
        ])?;
        ip(&["-n", &c, "link", "set", "br0", "up"])?;
        for k in 1..=hosts {
            let ns = self.host_ns(k);
            ip(&["netns", "add", &ns])?;
            self.hosts = k;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
            // Both ends are made in the host's namespace; one moves to the bridge.
            let (inner, outer) = (format!("eth{k}"), format!("up{k}"));
            ip(&[
                "-n", &ns, "link", "add", &inner, "type", "veth", "peer", "name", &outer,
            ])?;
            ip(&["-n", &ns, "link", "set", &outer, "netns", &c])?;
            ip(&["-n", &c, "link", "set", &outer, "master", "br0", "up"])?;
            ip(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{}/24", self.host_ip(k)),
                "dev",
                &inner,
            ])?;
            ip(&["-n", &ns, "link", "set", &inner, "up"])?;
        }
        Ok(())
    }

    pub fn coordinator_ns(&self) -> String {
        format!("{}-c", self.tag)
    }

    pub fn host_ns(&self, k: usize) -> String {
        format!("{}-{k}", self.tag)
    }

    pub fn host_ip(&self, k: usize) -> String {
        format!("10.77.0.{}", k + 1)
    }

    /// `ip netns exec <ns> <bin> <args…>`: the process keeps the pid `ip` had.
    pub fn command(ns: &str, args: &[&str]) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", ns, super::bin()]).args(args);
        cmd
    }
}

impl Drop for Lan {
    fn drop(&mut self) {
        // Deleting a namespace deletes its veth ends too.
        for k in 1..=self.hosts {
            let _ = ip(&["netns", "del", &self.host_ns(k)]);
        }
        let _ = ip(&["netns", "del", &self.coordinator_ns()]);
    }
}

/// A host daemon (`coordinator host`), killed on drop.
pub struct HostDaemon {
    pub child: Child,
    pub name: String,
    pub log: PathBuf,
}

impl HostDaemon {
    /// Starts `coordinator host --name <name> --connect <endpoint> --dir <dir>/<name>`
    /// inside `ns` (or here when `ns` is None), its output to `<dir>/<name>.log`.
    pub fn start(ns: Option<&str>, name: &str, endpoint: &str, dir: &Path) -> HostDaemon {
        HostDaemon::start_with(ns, name, endpoint, dir, &[])
    }

    /// [`HostDaemon::start`] with `extra` arguments (e.g. `--auth-file`).
    pub fn start_with(
        ns: Option<&str>,
        name: &str,
        endpoint: &str,
        dir: &Path,
        extra: &[&str],
    ) -> HostDaemon {
        std::fs::create_dir_all(dir).expect("creating the hosts' dir");
        let log = dir.join(format!("{name}.log"));
        let file = std::fs::File::create(&log).expect("host log");
        let work = dir.join(name).to_string_lossy().into_owned();
        let mut args = vec![
            "host",
            "--name",
            name,
            "--connect",
            endpoint,
            "--dir",
            &work,
        ];
        args.extend_from_slice(extra);
        let mut cmd = match ns {
            Some(ns) => Lan::command(ns, &args),
            None => {
                let mut c = Command::new(super::bin());
                c.args(&args);
                c
            }
        };
        let child = cmd
            .stdin(Stdio::null())
            .stdout(file.try_clone().expect("log"))
            .stderr(file)
            .spawn()
            .expect("starting a host daemon");
        HostDaemon {
            child,
            name: name.to_owned(),
            log,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn log(&self) -> String {
        super::read(&self.log)
    }
}

impl Drop for HostDaemon {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            // SIGTERM first: the daemon kills and reaps its agents.
            // SAFETY: kill(2) on our own child's pid.
            unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(3);
            while Instant::now() < deadline {
                if let Ok(Some(_)) = self.child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The endpoint a coordinator printed ("… listening on tcp/…"), polled from its
/// stderr file until `limit`.
pub fn printed_endpoint(stderr: &Path, limit: Duration) -> String {
    let deadline = Instant::now() + limit;
    loop {
        let text = super::read(stderr);
        // "coordinator: run <id> listening on tcp/…" (not the warning, which names
        // the address asked for).
        let line = text
            .lines()
            .find(|l| l.starts_with("coordinator: run ") && l.contains(" listening on "));
        if let Some(ep) = line.and_then(|l| l.rsplit(' ').next()) {
            return ep.to_owned();
        }
        assert!(
            Instant::now() < deadline,
            "no endpoint printed within {limit:?}:\n{text}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}
