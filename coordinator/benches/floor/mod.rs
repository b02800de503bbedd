//! The floors the scale benchmark prints its figures beside, each started by the
//! benchmark itself as child processes of its own executable (`--sleeper`, `--echo`,
//! `--talker`, `--udp`, `--udp-echo`, dispatched by [`child_role`]):
//!
//! - bare sleepers: N processes that only wake at the same period (clock_nanosleep to
//!   an absolute deadline, no work), the cost of waking N processes;
//! - bare Zenoh clients ([`zenoh`]): N processes with the agents' Zenoh settings and
//!   thread layout doing only the messaging of a run — the lockstep exchange (`Step`
//!   broadcast, one reply each) or real-time publishing at the same period, rate and
//!   degree — with no control law, trace or protocol: the cost of the messages alone
//!   (in lockstep also with no sample at all: the barrier alone);
//! - plain loopback UDP ([`udp`]): N processes exchanging the same real-time traffic
//!   with no middleware, one wake per message: the cost of the messages on this
//!   kernel, the floor every real-time figure is divided by;
//! - the lockstep exchange over plain loopback UDP ([`udp_lockstep`]): the bare Zenoh
//!   clients' steps, answers and samples with no middleware, the floor every lockstep
//!   figure is divided by.

pub mod udp;
pub mod udp_lockstep;
pub mod zenoh;

use std::process::{Command, Stdio};
use std::time::Duration;

/// The benchmark's own runtime (the router side of the Zenoh floors).
fn runtime() -> tokio::runtime::Runtime {
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    net::runtime(cores).expect("a tokio runtime")
}

/// Runs this process as one of the floors' children if its arguments say so.
pub fn child_role(args: &[String]) -> bool {
    match args.get(1).map(String::as_str) {
        Some("--sleeper") => {
            let period: u64 = args
                .get(2)
                .and_then(|s| s.parse().ok())
                .unwrap_or(10_000_000);
            let ticks: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100);
            sleeper(period, ticks);
            true
        }
        Some("--echo") => {
            zenoh::echo_child(&args[2..]);
            true
        }
        Some("--udp") => {
            udp::node_child(&args[2..]);
            true
        }
        Some("--udp-echo") => {
            udp_lockstep::node_child(&args[2..]);
            true
        }
        Some("--talker") => {
            zenoh::talker_child(&args[2..]);
            true
        }
        // The Zenoh floors alone, for experiments with their settings:
        // `--floor-lockstep N DEGREE STEPS EVERY`, `--floor-realtime N DEGREE
        // PERIOD_MS STEPS EVERY`.
        // `--floor-udp-lockstep N DEGREE STEPS EVERY` likewise, over plain UDP.
        Some(which @ ("--floor-lockstep" | "--floor-udp-lockstep")) => {
            let a = |i: usize| args[i].parse::<u64>().expect("a number");
            let (n, degree) = (a(2) as usize, a(3) as usize);
            let floor = match which {
                "--floor-lockstep" => zenoh::lockstep(n, degree, a(4), a(5)),
                _ => udp_lockstep::lockstep(n, degree, a(4), a(5)),
            };
            match floor {
                Ok((rate, cpu)) => {
                    println!("{rate:.1} instants/s, {cpu:.1} µs CPU per node-instant")
                }
                Err(e) => eprintln!("{e}"),
            }
            true
        }
        // `--floor-udp N DEGREE PERIOD_MS STEPS EVERY`.
        Some("--floor-udp") => {
            let a = |i: usize| args[i].parse::<u64>().expect("a number");
            let period = Duration::from_millis(a(4));
            match udp::realtime(a(2) as usize, a(3) as usize, period, a(5), a(6)) {
                Ok(r) => println!(
                    "overruns {:.2} %, latency p50 {:.0} µs, p99 {:.0} µs, {:.1} µs CPU per tick; \
                     {} sent, {} received by neighbours, {} by the observer",
                    100.0 * r.overruns,
                    r.p50_us,
                    r.p99_us,
                    r.cpu_us,
                    r.sent,
                    r.received,
                    r.observed
                ),
                Err(e) => eprintln!("{e}"),
            }
            true
        }
        Some("--floor-realtime") => {
            let a = |i: usize| args[i].parse::<u64>().expect("a number");
            let period = Duration::from_millis(a(4));
            match zenoh::realtime(a(2) as usize, a(3) as usize, period, a(5), a(6)) {
                Ok(r) => println!(
                    "overruns {:.2} %, latency p50 {:.0} µs, p99 {:.0} µs, {:.1} µs CPU per tick",
                    100.0 * r.overruns,
                    r.p50_us,
                    r.p99_us,
                    r.cpu_us
                ),
                Err(e) => eprintln!("{e}"),
            }
            true
        }
        _ => false,
    }
}

/// CPU seconds (user + system) of this process so far.
pub fn own_cpu() -> f64 {
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(ru.ru_utime) + s(ru.ru_stime)
}

/// The lockstep floors of a swarm that ran `inst` instants/s at `per` µs of agent CPU
/// per agent-instant over `steps` instants, printed with the swarm's ratio to each:
/// bare Zenoh clients with the swarm's sample rate (`every`) and degree, the same
/// clients' barrier alone (no sample: what a Zenoh star costs per instant however few
/// the events), and the same steps, answers and samples over plain loopback UDP.
pub fn lockstep_beside(
    n: usize,
    degree: usize,
    steps: u64,
    every: u64,
    inst: f64,
    per: f64,
) -> Result<(), String> {
    let (bare_inst, bare_us) = zenoh::lockstep(n, degree, steps, every)?;
    println!(
        "  lockstep floor, {n} bare Zenoh clients answering a broadcast step (a sample every {every}th step to {degree} others): \
         {bare_inst:.1} instants/s (swarm ÷ floor {:.2}), {bare_us:.1} µs CPU per client-instant (swarm ÷ floor {:.1}×)",
        inst / bare_inst,
        per / bare_us
    );
    let (alone_inst, alone_us) = zenoh::lockstep(n, degree, steps, u64::MAX)?;
    println!(
        "  the same clients' barrier alone (no sample): {alone_inst:.1} instants/s, {alone_us:.1} µs CPU per client-instant"
    );
    let (udp_inst, udp_us) = udp_lockstep::lockstep(n, degree, steps, every)?;
    println!(
        "  lockstep plain-socket floor, {n} processes over loopback UDP (the same steps, answers and samples): \
         {udp_inst:.1} instants/s, {udp_us:.1} µs CPU per node-instant; swarm ÷ UDP: pace {:.2}, CPU {:.1}×; \
         bare Zenoh ÷ UDP: pace {:.2}, CPU {:.1}×",
        inst / udp_inst,
        per / udp_us,
        bare_inst / udp_inst,
        bare_us / udp_us
    );
    Ok(())
}

/// CLOCK_MONOTONIC now, in ns.
pub fn mono_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a plain libc call on a stack timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Blocks this thread until CLOCK_MONOTONIC reaches `due_ns` (absolute).
pub fn sleep_until_mono(due_ns: u64) {
    let t = libc::timespec {
        tv_sec: (due_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (due_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a plain libc call on a stack timespec; EINTR just ends the sleep early
    // and the caller's check of the clock sees it.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &t,
            std::ptr::null_mut(),
        )
    };
}

/// This benchmark re-run as one sleeper: wake every `period_ns` for `ticks` ticks,
/// then print the late ticks (more than one period late) and the CPU seconds of the
/// loop alone (process start-up apart, as for the agents).
fn sleeper(period_ns: u64, ticks: u64) {
    let cpu0 = own_cpu();
    let mut due = mono_ns();
    let mut late = 0u64;
    for _ in 0..ticks {
        due += period_ns;
        sleep_until_mono(due);
        if mono_ns().saturating_sub(due) > period_ns {
            late += 1;
        }
    }
    println!("{late} {}", own_cpu() - cpu0);
}

/// N sleepers at `period`, for `ticks` each: (CPU µs per wake, late-tick fraction).
pub fn sleepers(n: usize, period: Duration, ticks: u64) -> Result<(f64, f64), String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut kids = Vec::with_capacity(n);
    for _ in 0..n {
        let child = Command::new(&exe)
            .arg("--sleeper")
            .arg(period.as_nanos().to_string())
            .arg(ticks.to_string())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("starting a sleeper: {e}"))?;
        kids.push(child);
    }
    let mut late = 0u64;
    let mut cpu = 0.0;
    for k in kids {
        let out = k.wait_with_output().map_err(|e| e.to_string())?;
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let mut it = text.split_whitespace();
        late += it.next().and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
        cpu += it.next().and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    }
    let wakes = (n as u64 * ticks) as f64;
    Ok((cpu / wakes * 1e6, late as f64 / wakes))
}
