//! What ends an agent from outside the protocol: SIGINT, SIGTERM, and (with
//! `--exit-with-parent`) its parent process going away — the kernel's
//! `PR_SET_PDEATHSIG`, asked for here, and a watch on the parent besides: belt and
//! braces beside the watch on the coordinator's liveliness token.

use std::future::Future;
use std::time::Duration;

use tokio::signal::unix::{signal, SignalKind};

use crate::mailbox::Shutdown;
use crate::AgentError;

const PARENT_POLL: Duration = Duration::from_millis(200);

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

/// A future that resolves when the agent must stop. Must be called inside the runtime.
pub fn shutdown_signal(
    exit_with_parent: bool,
) -> Result<impl Future<Output = Shutdown> + Send + 'static, AgentError> {
    let sig = |kind, name| {
        signal(kind).map_err(|e| AgentError::Protocol(format!("installing a {name} handler: {e}")))
    };
    let mut int = sig(SignalKind::interrupt(), "SIGINT")?;
    let mut term = sig(SignalKind::terminate(), "SIGTERM")?;
    let parent = std::os::unix::process::parent_id();
    Ok(async move {
        let parent_gone = async move {
            if !exit_with_parent {
                return std::future::pending().await;
            }
            loop {
                tokio::time::sleep(PARENT_POLL).await;
                if std::os::unix::process::parent_id() != parent {
                    return Shutdown::ParentGone;
                }
            }
        };
        tokio::select! {
            _ = int.recv() => Shutdown::Signal { name: "SIGINT", signo: libc::SIGINT },
            _ = term.recv() => Shutdown::Signal { name: "SIGTERM", signo: libc::SIGTERM },
            s = parent_gone => s,
        }
    })
}
