//! `chaos --hosts-netns K`: several "machines" on this one, made for the run and
//! removed after it — a coordinator namespace holding a bridge, and K host
//! namespaces, each joined to the bridge by a veth pair (as `tests/hosts.rs` builds
//! its LAN). The coordinator moves itself into its namespace (setns(2) on the only
//! thread, before any socket or runtime thread exists: every thread it starts
//! afterwards is born there); a `link` fault takes one host's veth down and up.
//!
//! Names are unique per run (`ach<pid>-c`, `ach<pid>-<k>`); every address lives inside
//! these namespaces only (10.78.0.0/24). The namespaces are removed when the [`Lan`]
//! drops — on success, failure, a signal (the engine's run ends, then the guard
//! drops) and a panic (unwinding) — and [`leftover_namespaces`] finds any left.

use std::fs::File;
use std::os::fd::AsRawFd;
use std::process::Command;

use anyhow::{bail, Context, Result};

/// The coordinator's address on the run's LAN.
pub const COORDINATOR_IP: &str = "10.78.0.1";
/// Where `ip netns` keeps its named namespaces.
const NETNS_DIR: &str = "/run/netns";

fn ip(args: &[&str]) -> Result<()> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .with_context(|| format!("running ip {} (iproute2 is needed)", args.join(" ")))?;
    if !out.status.success() {
        bail!(
            "ip {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(())
}

/// The namespaces of one chaos run; removed on drop.
pub struct Lan {
    tag: String,
    /// Host namespaces made so far (1..=made).
    made: usize,
    coordinator_made: bool,
}

impl Lan {
    /// Makes the coordinator's namespace and `hosts` host namespaces (root needed:
    /// CAP_NET_ADMIN and CAP_SYS_ADMIN); on a failure what was made is removed.
    pub fn create(hosts: usize) -> Result<Lan> {
        if !(2..=200).contains(&hosts) {
            bail!("--hosts-netns {hosts}: give 2 to 200 host namespaces");
        }
        let mut lan = Lan {
            tag: tag(),
            made: 0,
            coordinator_made: false,
        };
        lan.build(hosts)
            .context("--hosts-netns: making the run's network namespaces (needs root)")?;
        Ok(lan)
    }

    fn build(&mut self, hosts: usize) -> Result<()> {
        let c = self.coordinator_ns();
        ip(&["netns", "add", &c])?;
        self.coordinator_made = true;
        ip(&["-n", &c, "link", "set", "lo", "up"])?;
        ip(&["-n", &c, "link", "add", "br0", "type", "bridge"])?;
        let addr = format!("{COORDINATOR_IP}/24");
        ip(&["-n", &c, "addr", "add", &addr, "dev", "br0"])?;
        ip(&["-n", &c, "link", "set", "br0", "up"])?;
        for k in 1..=hosts {
            let ns = self.host_ns(k);
            ip(&["netns", "add", &ns])?;
            self.made = k;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
            // Both ends made in the host's namespace; the outer one moves to the bridge.
            let (inner, outer) = (format!("eth{k}"), self.outer(k));
            ip(&[
                "-n", &ns, "link", "add", &inner, "type", "veth", "peer", "name", &outer,
            ])?;
            ip(&["-n", &ns, "link", "set", &outer, "netns", &c])?;
            ip(&["-n", &c, "link", "set", &outer, "master", "br0", "up"])?;
            let addr = format!("{}/24", host_ip(k));
            ip(&["-n", &ns, "addr", "add", &addr, "dev", &inner])?;
            ip(&["-n", &ns, "link", "set", &inner, "up"])?;
        }
        Ok(())
    }

    /// The run's tag, the prefix of every namespace name it makes.
    pub fn tag(&self) -> &str {
        &self.tag
    }

    pub fn coordinator_ns(&self) -> String {
        format!("{}-c", self.tag)
    }

    /// Host k's namespace (1-based).
    pub fn host_ns(&self, k: usize) -> String {
        format!("{}-{k}", self.tag)
    }

    /// Host k's veth end on the bridge (in the coordinator's namespace).
    fn outer(&self, k: usize) -> String {
        format!("up{k}")
    }

    /// Moves this process into the coordinator's namespace. Only the calling thread
    /// moves, so it must be the only one (checked): every thread started later
    /// (the runtime's, zenoh's) is born in it.
    pub fn enter_coordinator(&self) -> Result<()> {
        let threads = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("Threads:"))
                    .and_then(|n| n.trim().parse::<u32>().ok())
            });
        if threads != Some(1) {
            bail!(
                "--hosts-netns: entering the coordinator's namespace needs a single thread, \
                 found {threads:?}"
            );
        }
        let path = format!("{NETNS_DIR}/{}", self.coordinator_ns());
        let f = File::open(&path).with_context(|| format!("opening {path}"))?;
        // SAFETY: setns(2) on a namespace file descriptor we hold open.
        if unsafe { libc::setns(f.as_raw_fd(), libc::CLONE_NEWNET) } != 0 {
            bail!("setns into {path}: {}", std::io::Error::last_os_error());
        }
        Ok(())
    }

    /// Takes host k's link to the bridge down (`up = false`) or up.
    pub fn set_link(&self, k: usize, up: bool) -> Result<()> {
        let state = if up { "up" } else { "down" };
        ip(&[
            "-n",
            &self.coordinator_ns(),
            "link",
            "set",
            &self.outer(k),
            state,
        ])
    }
}

impl Drop for Lan {
    fn drop(&mut self) {
        // Deleting a namespace deletes its veth ends; one still held by a process
        // (this one, in the coordinator's) lives on unnamed until it exits.
        for k in 1..=self.made {
            if let Err(e) = ip(&["netns", "del", &self.host_ns(k)]) {
                eprintln!("coordinator: {e:#}");
            }
        }
        if self.coordinator_made {
            if let Err(e) = ip(&["netns", "del", &self.coordinator_ns()]) {
                eprintln!("coordinator: {e:#}");
            }
        }
    }
}

/// Host k's address.
pub fn host_ip(k: usize) -> String {
    format!("10.78.0.{}", k + 1)
}

/// This run's tag: from the pid, unique among the runs of this machine.
fn tag() -> String {
    format!("ach{}", std::process::id())
}

/// The named namespaces of this run (tag `tag`) that still exist.
pub fn leftover_namespaces(tag: &str) -> Vec<String> {
    let Ok(dir) = std::fs::read_dir(NETNS_DIR) else {
        return Vec::new();
    };
    let prefix = format!("{tag}-");
    let mut out: Vec<String> = dir
        .flatten()
        .filter_map(|e| e.file_name().to_str().map(str::to_owned))
        .filter(|n| n.starts_with(&prefix))
        .collect();
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_addresses() {
        let t = tag();
        assert!(t.starts_with("ach") && t.len() <= 15, "{t}");
        assert_eq!(host_ip(1), "10.78.0.2");
        assert!(leftover_namespaces("no-such-tag-ever").is_empty());
        assert!(Lan::create(1).is_err());
    }
}
