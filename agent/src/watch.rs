//! What ends an agent from outside the protocol: SIGINT, SIGTERM, and (with
//! `--exit-with-parent`) its parent process going away — belt and braces beside the
//! watch on the coordinator's liveliness token.

use std::future::Future;
use std::time::Duration;

use tokio::signal::unix::{signal, SignalKind};

use crate::mailbox::Shutdown;
use crate::AgentError;

const PARENT_POLL: Duration = Duration::from_millis(200);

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
