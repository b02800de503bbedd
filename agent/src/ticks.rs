//! The real-time tick clock: deadlines on `CLOCK_MONOTONIC` in ns, and a blocking
//! sleep to an absolute deadline (`clock_nanosleep` with `TIMER_ABSTIME`).
//!
//! Why not the tokio timer: a tick on the runtime's timer costs the agent a worker
//! wake-up with the runtime's own bookkeeping around it, rounded to the timer's
//! millisecond; a thread blocked in `clock_nanosleep` wakes once, at the deadline,
//! as a bare sleeper does. Measured on bare Zenoh clients with the agents' traffic
//! (BENCHMARKS.md, "The tick on a thread of its own"), it saves about a fifth of a
//! client's CPU per tick. The deadlines are absolute, so a late wake-up never shifts
//! the ticks after it.

/// `CLOCK_MONOTONIC` now, in ns.
pub(crate) fn mono_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a plain libc call writing into a timespec on the stack.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    (t.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(t.tv_nsec as u64)
}

/// The monotonic time (ns) of a Unix-epoch time `unix_ns`, read against both clocks now.
pub(crate) fn mono_of_unix(unix_ns: u64) -> u64 {
    let (mono, unix) = (mono_ns(), net::unix_ns());
    if unix_ns >= unix {
        mono.saturating_add(unix_ns - unix)
    } else {
        mono.saturating_sub(unix - unix_ns)
    }
}

/// Blocks this thread until `CLOCK_MONOTONIC` reaches `due_ns`; returns at once if it
/// has. A signal's interruption (`EINTR`) sleeps again to the same deadline.
pub(crate) fn sleep_until(due_ns: u64) {
    let t = libc::timespec {
        tv_sec: (due_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (due_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: a plain libc call reading a timespec on the stack; with
        // TIMER_ABSTIME the remainder argument is unused.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &t,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sleeps_to_the_deadline_and_not_for_a_past_one() {
        let t0 = mono_ns();
        sleep_until(t0 + 20_000_000);
        let woke = mono_ns();
        assert!(
            woke >= t0 + 20_000_000,
            "woke {} ns early",
            t0 + 20_000_000 - woke
        );
        assert!(woke < t0 + 2_000_000_000, "slept {} ns", woke - t0);
        let t1 = mono_ns();
        sleep_until(t1 - 1_000_000);
        assert!(mono_ns() - t1 < 1_000_000_000);
    }

    #[test]
    fn maps_unix_time_onto_the_monotonic_clock() {
        let (mono, unix) = (mono_ns(), net::unix_ns());
        let ahead = mono_of_unix(unix + 5_000_000_000);
        let behind = mono_of_unix(unix - 5_000_000_000);
        // Both read the clocks again, a little later: allow 1 s of slack.
        assert!(ahead.abs_diff(mono + 5_000_000_000) < 1_000_000_000);
        assert!(behind.abs_diff(mono - 5_000_000_000) < 1_000_000_000);
    }
}
