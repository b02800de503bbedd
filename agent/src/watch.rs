//! What ends an agent from outside the protocol: SIGINT, SIGTERM, and (with
//! `--exit-with-parent`) its parent process going away — the kernel's
//! `PR_SET_PDEATHSIG`, asked for here, beside the watch on the coordinator's
//! liveliness token.
//!
//! No timer polls the parent besides: the kernel's signal covers every way the
//! parent can go once the request has taken effect (checked at the start), and a
//! poll every 200 ms cost each agent about 15 wake-ups a second (the sleep, the
//! timer wheel's intermediate slot, the driver's unpark), a fifth of a lockstep
//! agent's CPU at 1000 agents (BENCHMARKS.md).

use std::future::Future;

use tokio::signal::unix::{signal, SignalKind};

use crate::mailbox::Shutdown;
use crate::AgentError;

/// Asks the kernel to kill this process (SIGKILL) when its parent dies — a stopped
/// agent too, which could not notice by itself — and checks that the parent is still
/// `expected` (else it died before the request took effect, and nobody would kill
/// this one). Called first thing on the main thread, which lives as long as the
/// process: the parent is then free to start agents with `posix_spawn` (no `fork`
/// of its whole address space, no code between fork and exec).
pub fn die_with_parent(expected: Option<u32>) -> Result<(), AgentError> {
    // SAFETY: prctl with PR_SET_PDEATHSIG takes a signal number and nothing else.
    if unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) } != 0 {
        let e = std::io::Error::last_os_error();
        return Err(AgentError::Protocol(format!(
            "asking to die with the parent (PR_SET_PDEATHSIG): {e}"
        )));
    }
    match expected {
        Some(pid) if std::os::unix::process::parent_id() != pid => Err(AgentError::ParentGone),
        _ => Ok(()),
    }
}

/// A future that resolves when the agent must stop (SIGINT or SIGTERM). Must be
/// called inside the runtime.
pub fn shutdown_signal() -> Result<impl Future<Output = Shutdown> + Send + 'static, AgentError> {
    let sig = |kind, name| {
        signal(kind).map_err(|e| AgentError::Protocol(format!("installing a {name} handler: {e}")))
    };
    let mut int = sig(SignalKind::interrupt(), "SIGINT")?;
    let mut term = sig(SignalKind::terminate(), "SIGTERM")?;
    Ok(async move {
        tokio::select! {
            _ = int.recv() => Shutdown::Signal { name: "SIGINT", signo: libc::SIGINT },
            _ = term.recv() => Shutdown::Signal { name: "SIGTERM", signo: libc::SIGTERM },
        }
    })
}
