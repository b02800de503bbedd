//! SIGINT and SIGTERM as a command waits for them: one listener kept for the whole
//! command, so that a signal between two waits is not lost.

/// SIGINT and SIGTERM, listened to from creation on. tokio loses a signal that
/// arrives while no listener exists, so a command that waits for Ctrl-C more than once
/// (the run, then the live view's linger) keeps one `Signals` throughout: a signal
/// between two waits is kept for the next `recv`.
pub struct Signals {
    int: Option<tokio::signal::unix::Signal>,
    term: Option<tokio::signal::unix::Signal>,
}

impl Signals {
    /// Starts listening (must be called inside the runtime).
    pub fn new() -> Self {
        use tokio::signal::unix::{signal, SignalKind};
        Self {
            int: signal(SignalKind::interrupt()).ok(),
            term: signal(SignalKind::terminate()).ok(),
        }
    }

    /// Resolves at the next SIGINT or SIGTERM (never if the handlers could not be set up).
    pub async fn recv(&mut self) -> &'static str {
        let (Some(int), Some(term)) = (self.int.as_mut(), self.term.as_mut()) else {
            return std::future::pending().await;
        };
        tokio::select! {
            _ = int.recv() => "SIGINT",
            _ = term.recv() => "SIGTERM",
        }
    }
}

impl Default for Signals {
    fn default() -> Self {
        Self::new()
    }
}

/// Resolves at the first SIGINT or SIGTERM from now on (never if the handlers cannot
/// be set up); for a command that waits for a signal once.
pub async fn shutdown_signal() -> &'static str {
    Signals::new().recv().await
}

#[cfg(test)]
mod tests {
    use super::Signals;
    use std::time::Duration;

    /// A SIGINT sent while nobody awaits (the gap between the run and the linger) is
    /// kept for the next wait, not lost.
    #[tokio::test]
    async fn a_signal_between_two_waits_is_kept() {
        let mut signals = Signals::new();
        // SAFETY: raising a signal this process has a handler for.
        assert_eq!(unsafe { libc::raise(libc::SIGINT) }, 0);
        tokio::time::sleep(Duration::from_millis(50)).await;
        let got = tokio::time::timeout(Duration::from_secs(5), signals.recv()).await;
        assert_eq!(got, Ok("SIGINT"));
    }
}
