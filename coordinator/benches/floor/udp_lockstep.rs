//! The plain-socket floor of the lockstep exchange: the bare Zenoh clients'
//! (`zenoh::lockstep`) messages with no middleware. The benchmark sends each step
//! number to N processes over loopback UDP, one datagram each (as the router writes
//! the coordinator's `Step` to every client); each node, woken by it, sends a 96-byte
//! sample straight to its ring neighbours every `every`-th step, then answers the
//! step; the benchmark waits for all N answers before the next step. A node reads
//! every datagram as it arrives (one wake per message), its neighbours' samples
//! included.
//!
//! Why this exists: the lockstep targets (instants per second) are a property of the
//! barrier's messages; beside this floor and the bare Zenoh clients, a figure says
//! how much of an instant the wire costs, how much Zenoh adds, and how much the
//! swarm adds to that.
//!
//! No fixed port: every node binds `127.0.0.1:0`, prints `port P`, and reads the
//! benchmark's port and every node's from its stdin. Every wait has a deadline: a
//! node gives up after 30 s without a datagram, the benchmark after 10 s without an
//! answer.

use std::time::{Duration, Instant};

use super::udp::{bound_socket, spawn_nodes, tell_ports};
use super::zenoh::ring;

/// The step number that ends the run.
const END: u64 = u64::MAX;
/// About an agent's sample (state, compensation, header), as the Zenoh floor sends.
const SAMPLE_BYTES: usize = 96;

/// `--udp-echo ID N DEGREE EVERY`: one node. Prints `port P`, reads `BENCH_PORT
/// PORT_1 … PORT_N` on stdin, answers steps until the last, then prints its CPU
/// seconds from the first step on.
pub fn node_child(args: &[String]) {
    let num = |i: usize| -> u64 { args[i].parse().expect("a number") };
    let (id, n, degree, every) = (num(0), num(1) as usize, num(2) as usize, num(3).max(1));
    let socket = bound_socket();
    socket
        .set_read_timeout(Some(Duration::from_secs(30)))
        .expect("a read timeout");
    println!("port {}", socket.local_addr().expect("an address").port());
    let _ = std::io::Write::flush(&mut std::io::stdout());
    let mut line = String::new();
    std::io::stdin().read_line(&mut line).expect("the ports");
    let words: Vec<u16> = line
        .split_whitespace()
        .map(|w| w.parse().expect("a port"))
        .collect();
    let bench: std::net::SocketAddr = ([127, 0, 0, 1], words[0]).into();
    let to: Vec<std::net::SocketAddr> = ring(id as usize, n, degree)
        .into_iter()
        .map(|j| ([127, 0, 0, 1], words[j]).into())
        .collect();
    let sample = [0u8; SAMPLE_BYTES];
    let mut buf = [0u8; 128];
    let mut cpu0 = None;
    loop {
        let Ok(len) = socket.recv(&mut buf) else {
            // 30 s of silence: the benchmark is gone. Print nothing (it counts us out).
            return;
        };
        if len != 8 {
            std::hint::black_box(len);
            continue;
        }
        let k = u64::from_le_bytes(buf[..8].try_into().expect("8 bytes"));
        if k == END {
            break;
        }
        cpu0.get_or_insert_with(super::own_cpu);
        if (k + id).is_multiple_of(every) {
            for a in &to {
                let _ = socket.send_to(&sample, a);
            }
        }
        let _ = socket.send_to(&buf[..8], bench);
    }
    let cpu = super::own_cpu() - cpu0.unwrap_or_else(super::own_cpu);
    println!("{cpu}");
}

/// `n` UDP nodes over `instants` steps, each sending a sample every `every`-th step to
/// `degree` others: (instants per second, CPU µs per node-instant).
pub fn lockstep(n: usize, degree: usize, instants: u64, every: u64) -> Result<(f64, f64), String> {
    let bench = bound_socket();
    bench
        .set_read_timeout(Some(Duration::from_secs(10)))
        .map_err(|e| e.to_string())?;
    let bench_port = bench.local_addr().map_err(|e| e.to_string())?.port();
    let (mut kids, ports) = spawn_nodes(n, |id| {
        let mut a = vec!["--udp-echo".to_owned()];
        a.extend([id, n, degree, every as usize].map(|v| v.to_string()));
        a
    })?;
    // A node's socket is bound before it prints its port, so no step is lost: one
    // sent before it reads its stdin waits in its buffer.
    tell_ports(&mut kids, &[bench_port.into()], &ports)?;
    let to: Vec<std::net::SocketAddr> = ports.iter().map(|&p| ([127, 0, 0, 1], p).into()).collect();
    let send_all = |k: u64| -> Result<(), String> {
        for a in &to {
            bench
                .send_to(&k.to_le_bytes(), a)
                .map_err(|e| format!("sending step {k}: {e}"))?;
        }
        Ok(())
    };
    let mut buf = [0u8; 16];
    let t = Instant::now();
    for k in 0..instants {
        send_all(k)?;
        let mut got = 0;
        while got < n {
            match bench.recv(&mut buf) {
                Ok(8) if buf[..8] == k.to_le_bytes() => got += 1,
                Ok(_) => {}
                Err(e) => return Err(format!("instant {k}: {got} of {n} answers, then {e}")),
            }
        }
    }
    let rate = instants as f64 / t.elapsed().as_secs_f64();
    send_all(END)?;
    let cpu: Vec<f64> = kids
        .outputs()?
        .iter()
        .filter_map(|o| o.trim().parse::<f64>().ok())
        .collect();
    if cpu.len() < n {
        return Err(format!("{} of {n} UDP nodes reported", cpu.len()));
    }
    let per = cpu.iter().sum::<f64>() / (n as u64 * instants) as f64 * 1e6;
    Ok((rate, per))
}
