//! The plain-socket floor of the real-time traffic: N processes, each ticking at an
//! absolute deadline (phase spread over the period) and, every `every`-th tick,
//! sending a 16-byte sample (id, CLOCK_MONOTONIC ns) over loopback UDP to the same
//! ring neighbours as the Zenoh talkers and to one observer (this benchmark, as the
//! coordinator counts every sample of a run). Between ticks each process waits in
//! `ppoll` on its socket, so a sample is read when it arrives: one wake per message,
//! as a subscriber callback would be. A port of `../shared/tools/udptick.c`.
//!
//! Why this exists: the swarm's CPU and latency mean little beside bare Zenoh
//! clients alone (the "3–4×"); this is the cost of the same messages with no
//! middleware at all, measured in the same run, and every figure is printed as a
//! ratio to it.
//!
//! No fixed port: every child binds `127.0.0.1:0`, prints `port P`, and reads the
//! whole swarm's ports and the common start instant from its stdin.

use std::io::{BufRead, Write};
use std::net::UdpSocket;
use std::os::fd::AsRawFd;
use std::process::{Command, Stdio};
use std::time::Duration;

use super::zenoh::{ring, Kids};

/// CLOCK_MONOTONIC in ns (the same clock in every process of the machine).
fn mono_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: plain libc call on a stack timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

fn timespec(ns: u64) -> libc::timespec {
    libc::timespec {
        tv_sec: (ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (ns % 1_000_000_000) as libc::c_long,
    }
}

/// Waits on `fd` for input until `left_ns` have passed: true when readable.
fn ppoll(fd: i32, left_ns: u64) -> bool {
    let mut p = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let w = timespec(left_ns);
    // SAFETY: one pollfd on the stack, a timeout on the stack, no signal mask.
    unsafe { libc::ppoll(&mut p, 1, &w, std::ptr::null()) > 0 }
}

/// `--udp ID N DEGREE PERIOD_NS TICKS EVERY`: one node. Prints `port P`, reads
/// `START_NS OBSERVER_PORT PORT_1 … PORT_N` on stdin, ticks, then prints
/// `cpu_s overruns p50_us p99_us sent received`.
pub fn node_child(args: &[String]) {
    let num = |i: usize| -> u64 { args[i].parse().expect("a number") };
    let (id, n, degree) = (num(0) as usize, num(1) as usize, num(2) as usize);
    let (period_ns, ticks, every) = (num(3), num(4), num(5).max(1));
    let socket = bound_socket();
    socket.set_nonblocking(true).expect("non-blocking");
    let port = socket.local_addr().expect("an address").port();
    println!("port {port}");
    let _ = std::io::stdout().flush();
    let mut line = String::new();
    std::io::stdin()
        .lock()
        .read_line(&mut line)
        .expect("the ports");
    let words: Vec<u64> = line
        .split_whitespace()
        .map(|w| w.parse().expect("a number"))
        .collect();
    let (start, observer) = (words[0], words[1] as u16);
    let port_of = |j: usize| words[1 + j] as u16;
    let mut to: Vec<std::net::SocketAddr> = ring(id, n, degree)
        .into_iter()
        .map(|j| ([127, 0, 0, 1], port_of(j)).into())
        .collect();
    to.push(([127, 0, 0, 1], observer).into());
    let fd = socket.as_raw_fd();
    let mut lat: Vec<u64> = Vec::with_capacity((ticks as usize / every as usize + 1) * degree);
    let (mut sent, mut received, mut overruns) = (0u64, 0u64, 0u64);
    let phase = (id as u64 - 1) * period_ns / n as u64;
    let ts = timespec(start);
    // SAFETY: an absolute sleep on a stack timespec.
    unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
    let cpu0 = super::own_cpu();
    let mut buf = [0u8; 64];
    let mut read_all = |lat: &mut Vec<u64>, received: &mut u64| {
        while let Ok(len) = socket.recv(&mut buf) {
            if len >= 16 {
                let stamp = u64::from_le_bytes(buf[8..16].try_into().expect("8 bytes"));
                lat.push(mono_ns().saturating_sub(stamp));
                *received += 1;
            }
        }
    };
    for k in 0..ticks {
        let deadline = start + phase + k * period_ns;
        loop {
            let now = mono_ns();
            if now >= deadline {
                break;
            }
            if ppoll(fd, deadline - now) {
                read_all(&mut lat, &mut received);
            }
        }
        if mono_ns() - deadline > period_ns {
            overruns += 1;
        }
        if (k + id as u64).is_multiple_of(every) {
            let mut msg = [0u8; 16];
            msg[..8].copy_from_slice(&(id as u64).to_le_bytes());
            msg[8..].copy_from_slice(&mono_ns().to_le_bytes());
            for a in &to {
                let _ = socket.send_to(&msg, a);
            }
            sent += 1;
        }
    }
    let cpu = super::own_cpu() - cpu0;
    // The samples the others sent at their last ticks (latency of the run's ones only).
    let drain_end = mono_ns() + 300_000_000;
    let mut late = Vec::new();
    while mono_ns() < drain_end {
        if ppoll(fd, 50_000_000) {
            read_all(&mut late, &mut received);
        }
    }
    lat.sort_unstable();
    let q = |p: f64| {
        lat.get(((lat.len() as f64 - 1.0) * p).round() as usize)
            .map_or(f64::NAN, |&ns| ns as f64 / 1e3)
    };
    println!("{cpu} {overruns} {} {} {sent} {received}", q(0.5), q(0.99));
    let _ = std::io::stdout().flush();
}

/// What the UDP floor measured.
#[derive(Debug, Clone, Copy)]
pub struct Udp {
    /// Share of ticks more than one period late.
    pub overruns: f64,
    /// Medians over the nodes of their latency p50 and p99.
    pub p50_us: f64,
    pub p99_us: f64,
    /// CPU per node and tick, µs.
    pub cpu_us: f64,
    /// Samples sent by all nodes, and received by them (neighbours) and by the
    /// observer: loss shows as received < sent × degree.
    pub sent: u64,
    pub received: u64,
    pub observed: u64,
}

/// `n` UDP nodes at `period` for `ticks`, each sending every `every`-th tick to its
/// `degree` ring neighbours and to the observer.
pub fn realtime(
    n: usize,
    degree: usize,
    period: Duration,
    ticks: u64,
    every: u64,
) -> Result<Udp, String> {
    let observer = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    observer
        .set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(|e| e.to_string())?;
    let observer_port = observer.local_addr().map_err(|e| e.to_string())?.port();
    let (mut kids, ports) = spawn_nodes(n, |id| {
        let mut a = vec!["--udp".to_owned()];
        a.extend([id, n, degree].map(|v| v.to_string()));
        a.extend([period.as_nanos() as u64, ticks, every].map(|v| v.to_string()));
        a
    })?;
    let start = mono_ns() + 500_000_000;
    tell_ports(&mut kids, &[start, observer_port.into()], &ports)?;
    let counter = std::thread::spawn(move || {
        let run_ns = 500_000_000 + ticks * period.as_nanos() as u64 + 600_000_000;
        let end = mono_ns() + run_ns;
        let mut buf = [0u8; 64];
        let mut count = 0u64;
        while mono_ns() < end {
            if observer.recv(&mut buf).is_ok() {
                count += 1;
            }
        }
        count
    });
    let outputs = kids.outputs()?;
    let observed = counter.join().map_err(|_| "the observer panicked")?;
    let (mut cpu, mut overruns, mut sent, mut received) = (0.0, 0u64, 0u64, 0u64);
    let (mut p50, mut p99) = (Vec::new(), Vec::new());
    for o in &outputs {
        let f: Vec<f64> = o
            .split_whitespace()
            .filter_map(|v| v.parse().ok())
            .collect();
        if f.len() == 6 {
            cpu += f[0];
            overruns += f[1] as u64;
            p50.push(f[2]);
            p99.push(f[3]);
            sent += f[4] as u64;
            received += f[5] as u64;
        }
    }
    if p50.len() < n {
        return Err(format!("{} of {n} UDP nodes reported", p50.len()));
    }
    let ticks_all = (n as u64 * ticks) as f64;
    Ok(Udp {
        overruns: overruns as f64 / ticks_all,
        p50_us: crate::support::median(&mut p50),
        p99_us: crate::support::median(&mut p99),
        cpu_us: cpu / ticks_all * 1e6,
        sent,
        received,
        observed,
    })
}

/// Starts `n` nodes of this executable with `args(id)` (1-based), each of which
/// binds a loopback UDP socket and prints `port P` first: the nodes and their ports.
pub(super) fn spawn_nodes(
    n: usize,
    args: impl Fn(usize) -> Vec<String>,
) -> Result<(Kids, Vec<u16>), String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut kids = Kids(Vec::with_capacity(n));
    let mut ports = Vec::with_capacity(n);
    for id in 1..=n {
        let mut child = Command::new(&exe)
            .args(args(id))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("starting a UDP node: {e}"))?;
        let out = child.stdout.take().ok_or("no stdout")?;
        let mut out = std::io::BufReader::new(out);
        let mut line = String::new();
        out.read_line(&mut line).map_err(|e| e.to_string())?;
        let port: u16 = line
            .strip_prefix("port ")
            .and_then(|p| p.trim().parse().ok())
            .ok_or_else(|| format!("UDP node {id} said {line:?}, not its port"))?;
        ports.push(port);
        // Given back for `Kids::outputs`, which reads the rest of the output.
        child.stdout = Some(out.into_inner());
        kids.0.push(child);
    }
    Ok((kids, ports))
}

/// Writes one line to every node's stdin: the words `first`, then every node's port.
pub(super) fn tell_ports(kids: &mut Kids, first: &[u64], ports: &[u16]) -> Result<(), String> {
    let mut words: Vec<String> = first.iter().map(u64::to_string).collect();
    words.extend(ports.iter().map(u16::to_string));
    let line = words.join(" ") + "\n";
    for k in &mut kids.0 {
        let mut stdin = k.stdin.take().ok_or("no stdin")?;
        stdin
            .write_all(line.as_bytes())
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A loopback UDP socket on a port of its own with a 1 MiB receive buffer (a burst of
/// a step's samples must not overflow it).
pub(super) fn bound_socket() -> UdpSocket {
    let socket = UdpSocket::bind("127.0.0.1:0").expect("a loopback socket");
    let big: libc::c_int = 1 << 20;
    // SAFETY: setsockopt on our own socket with an int option.
    unsafe {
        libc::setsockopt(
            socket.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&big as *const libc::c_int).cast(),
            std::mem::size_of::<libc::c_int>() as libc::socklen_t,
        )
    };
    socket
}
