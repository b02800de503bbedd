//! The operating system's side of a chaos run: signals to agent processes (and
//! SIGINT/SIGTERM held back while namespaces are being made), whether
//! a pid is still there (alive or an unreaped zombie), resident memory of this
//! process and of the agents, and the process table (who is whose child, in which
//! process group) for the leftovers check.

use std::io;

/// Sends `sig` to `pid`.
pub fn signal(pid: u32, sig: i32) -> io::Result<()> {
    if pid == 0 || pid > i32::MAX as u32 {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "no such pid"));
    }
    // SAFETY: kill(2) on a pid the engine reported as one of its agents; no memory
    // is involved.
    if unsafe { libc::kill(pid as i32, sig) } == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Blocks (or unblocks) SIGINT and SIGTERM on the calling thread, and so on every
/// thread it starts meanwhile: a signal then waits, pending, until unblocked.
pub fn block_stop_signals(block: bool) {
    // SAFETY: a signal set built with sigemptyset/sigaddset, passed to
    // pthread_sigmask for this thread only.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGINT);
        libc::sigaddset(&mut set, libc::SIGTERM);
        let how = if block {
            libc::SIG_BLOCK
        } else {
            libc::SIG_UNBLOCK
        };
        libc::pthread_sigmask(how, &set, std::ptr::null_mut());
    }
}

/// Makes this process the reaper of its orphaned descendants (PR_SET_CHILD_SUBREAPER):
/// the agents of a host daemon a fault killed are reparented here, not to an init
/// that may never reap them, and [`reap`] collects them.
pub fn become_subreaper() {
    // SAFETY: prctl with an integer argument; no memory involved.
    if unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1) } != 0 {
        tracing::warn!(
            "PR_SET_CHILD_SUBREAPER: {}",
            std::io::Error::last_os_error()
        );
    }
}

/// Reaps `pid` if it is an exited child of this process (an orphan reparented here),
/// without waiting.
pub fn reap(pid: u32) {
    if pid == 0 || pid > i32::MAX as u32 {
        return;
    }
    let mut status = 0;
    // SAFETY: waitpid on one pid with WNOHANG; it writes only into `status`.
    unsafe { libc::waitpid(pid as i32, &mut status, libc::WNOHANG) };
}

/// Whether `pid` still exists, as a live process or a zombie nobody reaped.
pub fn exists(pid: u32) -> bool {
    std::path::Path::new(&format!("/proc/{pid}")).exists()
}

/// `VmRSS` of a /proc/…/status text, KiB.
fn vm_rss(status: &str) -> Option<u64> {
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// This process's resident memory (`VmRSS` of /proc/self/status), KiB.
pub fn rss_kib() -> Option<u64> {
    vm_rss(&std::fs::read_to_string("/proc/self/status").ok()?)
}

/// Process `pid`'s resident memory, KiB (`None`: gone, or a zombie, which has none).
pub fn rss_kib_of(pid: u32) -> Option<u64> {
    if pid == 0 {
        return None;
    }
    vm_rss(&std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?)
}

/// One row of the process table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Proc {
    pub pid: u32,
    pub ppid: u32,
    pub pgid: u32,
}

/// `pid (comm) state ppid pgrp …` of /proc/PID/stat (comm may hold spaces and
/// parentheses: the fields are counted after the last `)`).
fn parse_stat(pid: u32, stat: &str) -> Option<Proc> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut f = rest.split_whitespace().skip(1);
    Some(Proc {
        pid,
        ppid: f.next()?.parse().ok()?,
        pgid: f.next()?.parse().ok()?,
    })
}

/// Every process this one can see.
pub fn processes() -> Vec<Proc> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| {
        let pid: u32 = e.ok()?.file_name().to_str()?.parse().ok()?;
        parse_stat(
            pid,
            &std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?,
        )
    })
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_process_table_and_memory_of_this_process() {
        let p = parse_stat(7, "7 (a) b (c)) S 1 7 7 0 -1").unwrap();
        assert_eq!((p.ppid, p.pgid), (1, 7));
        assert!(parse_stat(7, "7 no parenthesis").is_none());
        let me = std::process::id();
        let row = processes().into_iter().find(|p| p.pid == me).unwrap();
        assert_eq!(row.ppid, std::os::unix::process::parent_id());
        assert!(rss_kib_of(me).is_some_and(|k| k > 0));
        assert_eq!(vm_rss("Name: x\nVmRSS:\t  1234 kB\n"), Some(1234));
        assert!(rss_kib_of(0).is_none());
    }
}
