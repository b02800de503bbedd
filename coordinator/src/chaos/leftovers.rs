//! What a chaos run must not leave behind, looked for after it: processes (beyond
//! the agent pids of `orphans`: anything in an agent's process group — the agents
//! are group leaders, so a helper an agent started is found even once reparented —
//! and any child of this process started during the run) and files (a `*.tmp` of
//! the write-then-rename outputs, `run.json.tmp`, `trace.csv.tmp`, … under the output
//! directory, and the router's unix socket and zenoh's `.lock` beside it when it
//! listened on `unixsock-stream/PATH`).
//!
//! Why this exists: a run that kills and restarts agents for minutes is where such
//! things pile up, and neither the engine's reaping nor a finished report shows
//! them. A chaos run makes no network namespace (it drives no host daemons), so
//! there is none to look for.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::os::{self, Proc};

/// The processes that are no agent pid of the run but belong to one (its process
/// group), or are children of this process not there before the run (`before`).
pub fn stray_processes(agents: &BTreeSet<u32>, before: &BTreeSet<u32>) -> Vec<Proc> {
    let me = std::process::id();
    os::processes()
        .into_iter()
        .filter(|p| p.pid != me && !agents.contains(&p.pid))
        .filter(|p| agents.contains(&p.pgid) || (p.ppid == me && !before.contains(&p.pid)))
        .collect()
}

/// The children of this process now (taken before the run).
pub fn children() -> BTreeSet<u32> {
    let me = std::process::id();
    os::processes()
        .into_iter()
        .filter(|p| p.ppid == me)
        .map(|p| p.pid)
        .collect()
}

/// The unix socket a router listening on `endpoint` makes, and zenoh's lock file.
pub fn socket_files(endpoint: &str) -> Vec<PathBuf> {
    let Some(path) = endpoint.strip_prefix("unixsock-stream/") else {
        return Vec::new();
    };
    // Zenoh endpoints may carry `?config` or `#metadata` after the address.
    let path = path.split(['?', '#']).next().unwrap_or(path);
    vec![PathBuf::from(path), PathBuf::from(format!("{path}.lock"))]
}

/// Every `*.tmp` file under `dir`, and every path of `expected_gone` that exists.
pub fn files(dir: &Path, expected_gone: &[PathBuf]) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = expected_gone
        .iter()
        .filter(|p| p.symlink_metadata().is_ok())
        .cloned()
        .collect();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push(p),
                Ok(_) if p.extension().is_some_and(|x| x == "tmp") => out.push(p),
                _ => {}
            }
        }
    }
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_files_and_sockets_are_found() {
        let dir = tempfile::tempdir().expect("tempdir");
        let sub = dir.path().join("nominal");
        std::fs::create_dir_all(&sub).unwrap();
        std::fs::write(sub.join("trace.csv"), "k\n").unwrap();
        assert!(files(dir.path(), &[]).is_empty());
        std::fs::write(sub.join("trace.csv.tmp"), "k\n").unwrap();
        let sock = dir.path().join("r.sock");
        let gone = socket_files(&format!("unixsock-stream/{}", sock.display()));
        assert_eq!(gone.len(), 2);
        assert_eq!(gone[1], dir.path().join("r.sock.lock"));
        std::fs::write(&gone[1], "").unwrap();
        assert_eq!(
            files(dir.path(), &gone),
            vec![sub.join("trace.csv.tmp"), gone[1].clone()]
        );
        assert!(socket_files("tcp/127.0.0.1:0").is_empty());
    }

    #[test]
    fn a_child_left_behind_is_found() {
        let before = children();
        let mut child = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .expect("sleep");
        let stray = stray_processes(&BTreeSet::new(), &before);
        assert!(stray.iter().any(|p| p.pid == child.id()), "{stray:?}");
        // Counted as an agent itself, it is `orphans`' business, not a stray.
        // (Other tests of this binary may have children of their own meanwhile.)
        let pid = child.id();
        let agents = BTreeSet::from([pid]);
        let mine = |s: Vec<Proc>| s.iter().any(|p| p.pid == pid);
        assert!(!mine(stray_processes(&agents, &before)));
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(!mine(stray_processes(&BTreeSet::new(), &before)));
    }
}
