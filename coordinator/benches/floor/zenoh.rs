//! Bare Zenoh clients: the messaging of a run and nothing else, as the floor of the
//! swarm's figures. Each child is a client of a router this benchmark opens, with the
//! agents' settings (`net::client_config`; samples on a `net::Sender`, answers on
//! `net::declare_publisher`: express, `Block`) and thread layout (`ZENOH_RUNTIME = net::AGENT_ZENOH_RUNTIME`, a tokio
//! runtime with one worker), and does no work besides its messages:
//!
//! - lockstep ([`lockstep`]): the benchmark broadcasts `Step k`, every client answers
//!   `k` from inside the subscriber callback (as an agent answers `StepDone`), at the
//!   swarm's event rate after publishing a sample to its `degree` ring neighbours,
//!   and the next step goes out when all n answers are in;
//! - real time ([`realtime`]): every client ticks at the period from a common start
//!   plus its own phase (ids spread evenly over the period, as agents are), blocked
//!   in `clock_nanosleep` to each tick's absolute deadline as agents are
//!   (`AFFINE_FLOOR_TICK=tokio`: on the runtime's timer, as agents ticked before
//!   2026-12-22), publishes a timestamp every `every`-th tick (the swarm's event
//!   rate) and subscribes to `degree` others, recording each sample's latency.
//!
//! Neighbours form a ring lattice of the swarm's mean degree (not its Delaunay
//! graph: the floor needs the same message counts, not the same geometry).

use std::io::Write;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use zenoh::Wait;

const STEP: &str = "floor/step";
const START: &str = "floor/start";
const ALIVE: &str = "floor/alive/*";

fn runtime() -> tokio::runtime::Runtime {
    net::runtime(1).expect("a tokio runtime")
}

fn word(payload: &[u8]) -> u64 {
    payload
        .get(..8)
        .and_then(|b| b.try_into().ok())
        .map(u64::from_le_bytes)
        .unwrap_or(u64::MAX)
}

/// Extra Zenoh settings for experiments on the floor alone, from the environment:
/// `AFFINE_FLOOR_ZENOH='transport/unicast/qos/enabled=false;…'` (JSON5 values),
/// applied to the router and to every client.
fn tweak(config: &mut zenoh::Config) {
    let Ok(spec) = std::env::var("AFFINE_FLOOR_ZENOH") else {
        return;
    };
    for kv in spec.split(';').filter(|s| !s.trim().is_empty()) {
        let (k, v) = kv.split_once('=').expect("AFFINE_FLOOR_ZENOH: key=value;…");
        config
            .insert_json5(k.trim(), v.trim())
            .unwrap_or_else(|e| panic!("AFFINE_FLOOR_ZENOH: {k}: {e}"));
    }
}

/// A client's session and liveliness token, declared last (as agents do).
async fn client(endpoint: &str) -> zenoh::Session {
    let mut config = net::client_config(endpoint, 60_000).expect("a client config");
    tweak(&mut config);
    net::open(config)
        .await
        .expect("connecting to the benchmark's router")
}

/// Declares client `id`'s liveliness token, last (its subscribers are known first).
async fn ready(session: &zenoh::Session, id: u64) -> zenoh::liveliness::LivelinessToken {
    session
        .liveliness()
        .declare_token(format!("floor/alive/{id}"))
        .await
        .expect("a token")
}

/// `--echo ENDPOINT ID N DEGREE EVERY`: answers every `Step k` with `k` on
/// `floor/done/ID`, first publishing a sample on `floor/ls/ID` (batched, so it rides
/// with the answer, as an agent's sample rides with its `StepDone`) when
/// `(k + ID) % EVERY = 0`, and subscribes to the samples of its ring neighbours; at
/// `k = u64::MAX` it prints its CPU seconds since it was ready.
pub fn echo_child(args: &[String]) {
    let num = |i: usize| -> u64 { args[i].parse().expect("a number") };
    let endpoint = args[0].clone();
    let (id, n, degree, every) = (num(1), num(2) as usize, num(3) as usize, num(4).max(1));
    // Opened on a runtime of its own: zenoh 1.10's open never completes from inside
    // its own application runtime (it waits on work that runtime would run).
    let rt = runtime();
    let session = rt.block_on(client(&endpoint));
    let talk = async move {
        let done = net::declare_publisher(&session, format!("floor/done/{id}"))
            .await
            .expect("a publisher");
        // As the agents send their samples: a declared key, no publisher.
        let sample = net::Sender::declare(&session, format!("floor/ls/{id}"), false)
            .await
            .expect("a key");
        let mut subs = Vec::new();
        for j in ring(id as usize, n, degree) {
            let sub = session
                .declare_subscriber(format!("floor/ls/{j}"))
                .callback(|s| {
                    std::hint::black_box(s.payload().len());
                })
                .await
                .expect("a subscriber");
            subs.push(sub);
        }
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let tx = Mutex::new(Some(tx));
        let _sub = session
            .declare_subscriber(STEP)
            .callback(move |s| {
                let bytes = s.payload().to_bytes();
                let k = word(&bytes);
                if k == u64::MAX {
                    if let Some(tx) = tx.lock().unwrap_or_else(|e| e.into_inner()).take() {
                        let _ = tx.send(());
                    }
                    return;
                }
                if (k + id).is_multiple_of(every) {
                    // About an agent's sample size (state, compensation, header).
                    let _ = sample.put_now(vec![0u8; 96], 0);
                }
                let _ = done.put(bytes.to_vec()).wait();
            })
            .await
            .expect("a subscriber");
        let _token = ready(&session, id).await;
        let cpu0 = super::own_cpu();
        let _ = rx.await;
        println!("{}", super::own_cpu() - cpu0);
        let _ = std::io::stdout().flush();
        drop(subs);
        let _ = session.close().await;
    };
    on_layout(&rt, talk);
}

/// Runs a talker's whole life on the thread layout `AFFINE_FLOOR_LAYOUT` names:
/// `app` on zenoh's own application runtime (one thread runs the ticks, the rx and
/// the tx; the calling thread only waits), `spawn` on the runtime's one worker (as
/// agents ran before their ticks moved to a thread), otherwise in `block_on` on this
/// thread (zenoh's tasks on its `app-0`).
fn on_layout(
    rt: &tokio::runtime::Runtime,
    talk: impl std::future::Future<Output = ()> + Send + 'static,
) {
    if std::env::var("AFFINE_FLOOR_LAYOUT").as_deref() == Ok("app") {
        let (tx, rx) = std::sync::mpsc::channel();
        zenoh_runtime::ZRuntime::Application.spawn(async move {
            talk.await;
            let _ = tx.send(());
        });
        let _ = rx.recv();
    } else if std::env::var("AFFINE_FLOOR_LAYOUT").as_deref() == Ok("spawn") {
        // As agents run: the loop on the runtime's one worker, which owns the timer.
        let _ = rt.block_on(rt.spawn(talk));
    } else {
        rt.block_on(talk);
    }
}

/// The ring lattice's neighbours of `id` (1-based) among `n`: ±1 … ±degree/2, and
/// the antipode when `degree` is odd and `n` even.
pub(super) fn ring(id: usize, n: usize, degree: usize) -> Vec<usize> {
    let at = |off: usize| (id - 1 + off) % n + 1;
    let mut nb: Vec<usize> = (1..=degree / 2)
        .flat_map(|h| [at(h), at(n - h % n)])
        .collect();
    if degree % 2 == 1 && n.is_multiple_of(2) {
        nb.push(at(n / 2));
    }
    nb.sort_unstable();
    nb.dedup();
    nb.retain(|&j| j != id);
    nb
}

/// `--talker ENDPOINT ID N DEGREE PERIOD_NS TICKS EVERY`: see the module doc. Prints
/// `cpu_s overruns p50_us p99_us` once its ticks are done.
pub fn talker_child(args: &[String]) {
    let num = |i: usize| -> u64 { args[i].parse().expect("a number") };
    let endpoint = args[0].clone();
    let (id, n, degree) = (num(1) as usize, num(2) as usize, num(3) as usize);
    let (period_ns, ticks, every) = (num(4), num(5), num(6).max(1));
    // Opened on a runtime of its own: zenoh 1.10's open never completes from inside
    // its own application runtime (it waits on work that runtime would run).
    let rt = runtime();
    let session = rt.block_on(client(&endpoint));
    let talk = async move {
        // Not express, as an agent's event samples (`agent/src/outbox.rs`).
        let publisher = net::Sender::declare(&session, format!("floor/rt/{id}"), false)
            .await
            .expect("a key");
        let latencies = Arc::new(Mutex::new(Vec::<u64>::with_capacity(4096)));
        let mut subs = Vec::new();
        for j in ring(id, n, degree) {
            let lat = Arc::clone(&latencies);
            let sub = session
                .declare_subscriber(format!("floor/rt/{j}"))
                .callback(move |s| {
                    let sent = word(&s.payload().to_bytes());
                    let d = net::unix_ns().saturating_sub(sent);
                    lat.lock().unwrap_or_else(|e| e.into_inner()).push(d);
                })
                .await
                .expect("a subscriber");
            subs.push(sub);
        }
        let (tx, rx) = tokio::sync::oneshot::channel::<u64>();
        let tx = Mutex::new(Some(tx));
        let _start = session
            .declare_subscriber(START)
            .callback(move |s| {
                if let Some(tx) = tx.lock().unwrap_or_else(|e| e.into_inner()).take() {
                    let _ = tx.send(word(&s.payload().to_bytes()));
                }
            })
            .await
            .expect("a subscriber");
        let _token = ready(&session, id as u64).await;
        let start_unix = rx.await.expect("the start");
        let cpu0 = super::own_cpu();
        let now_unix = net::unix_ns();
        let phase = (id as u64 - 1) * period_ns / n as u64;
        let t0 = tokio::time::Instant::now()
            + Duration::from_nanos(start_unix.saturating_sub(now_unix) + phase);
        let period = Duration::from_nanos(period_ns);
        let mut overruns = 0u64;
        let yields: u32 = match std::env::var("AFFINE_FLOOR_LAYOUT").as_deref() {
            Ok("app") => std::env::var("AFFINE_FLOOR_YIELDS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(1),
            _ => 0,
        };
        if std::env::var("AFFINE_FLOOR_TICK").as_deref() != Ok("tokio") {
            // As agents tick (`agent/src/ticks.rs`): on this thread, blocked in
            // clock_nanosleep to an absolute deadline; zenoh's tasks run on its
            // `app-0`. `AFFINE_FLOOR_TICK=tokio` ticks on the runtime's timer instead.
            let first = super::mono_ns() + start_unix.saturating_sub(now_unix) + phase;
            for k in 0..ticks {
                let due = first + period_ns * k;
                super::sleep_until_mono(due);
                if super::mono_ns().saturating_sub(due) > period_ns {
                    overruns += 1;
                }
                if (k + id as u64).is_multiple_of(every) {
                    let _ = publisher.put_now(net::unix_ns().to_le_bytes().to_vec(), 0);
                }
                // With `AFFINE_FLOOR_LAYOUT=app` this thread is zenoh's `app-0`: rx and
                // tx run only in these yields (BENCHMARKS.md, "Reading at the tick").
                for _ in 0..yields {
                    tokio::task::yield_now().await;
                }
            }
        } else {
            for k in 0..ticks {
                let due = t0 + Duration::from_nanos(period_ns * k);
                if due > tokio::time::Instant::now() {
                    tokio::time::sleep_until(due).await;
                }
                if tokio::time::Instant::now().saturating_duration_since(due) > period {
                    overruns += 1;
                }
                if (k + id as u64).is_multiple_of(every) {
                    let _ = publisher.put_now(net::unix_ns().to_le_bytes().to_vec(), 0);
                }
            }
        }
        let cpu = super::own_cpu() - cpu0;
        let mut lat = std::mem::take(&mut *latencies.lock().unwrap_or_else(|e| e.into_inner()));
        lat.sort_unstable();
        let q = |p: f64| {
            lat.get(((lat.len() as f64 - 1.0) * p).round() as usize)
                .map_or(f64::NAN, |&ns| ns as f64 / 1e3)
        };
        println!("{cpu} {overruns} {} {}", q(0.5), q(0.99));
        let _ = std::io::stdout().flush();
        drop(subs);
        let _ = session.close().await;
    };
    on_layout(&rt, talk);
}

/// The children, killed and reaped if the floor ends early.
pub(super) struct Kids(pub(super) Vec<Child>);

impl Drop for Kids {
    fn drop(&mut self) {
        for k in &mut self.0 {
            let _ = k.kill();
            let _ = k.wait();
        }
    }
}

impl Kids {
    /// Every child's stdout, once all have exited.
    pub(super) fn outputs(mut self) -> Result<Vec<String>, String> {
        let kids = std::mem::take(&mut self.0);
        kids.into_iter()
            .map(|k| {
                let out = k.wait_with_output().map_err(|e| e.to_string())?;
                Ok(String::from_utf8_lossy(&out.stdout).into_owned())
            })
            .collect()
    }
}

/// The benchmark's router and `n` children started with `args(id)`, all ready
/// (every liveliness token seen within a minute).
async fn start(
    n: usize,
    args: impl Fn(&str, usize) -> Vec<String>,
) -> Result<(zenoh::Session, Kids), String> {
    // `AFFINE_FLOOR_LISTEN=unixsock-stream//tmp/floor.sock`: the router (and so
    // every client) on another link, for experiments on the floor alone.
    let defaults = net::RouterOptions::default();
    let listen = std::env::var("AFFINE_FLOOR_LISTEN").unwrap_or(defaults.listen.clone());
    let mut config = net::router_config(&net::RouterOptions {
        max_sessions: n,
        listen,
        ..defaults
    })
    .map_err(|e| e.to_string())?;
    tweak(&mut config);
    let session = net::open(config).await.map_err(|e| e.to_string())?;
    let endpoint = net::bound_endpoint(&session)
        .await
        .map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut kids = Kids(Vec::with_capacity(n));
    for id in 1..=n {
        let child = Command::new(&exe)
            .args(args(&endpoint, id))
            .env("ZENOH_RUNTIME", net::AGENT_ZENOH_RUNTIME)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| format!("starting a bare client: {e}"))?;
        kids.0.push(child);
    }
    // A liveliness subscriber with a callback, not `liveliness().get()`: with more
    // than 256 matching tokens, zenoh 1.10's get (and a subscriber with history) on
    // the default FIFO handler deadlocks, replaying the tokens into the full channel
    // on the calling thread (eclipse-zenoh/zenoh#2678).
    let seen = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counter = Arc::clone(&seen);
    let _alive = session
        .liveliness()
        .declare_subscriber(ALIVE)
        .history(true)
        .callback(move |s| {
            if s.kind() == zenoh::sample::SampleKind::Put {
                counter.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
        })
        .await
        .map_err(|e| e.to_string())?;
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let ready = seen.load(std::sync::atomic::Ordering::Relaxed);
        if ready >= n {
            return Ok((session, kids));
        }
        if Instant::now() > deadline {
            return Err(format!(
                "only {ready} of {n} bare clients ready within 60 s"
            ));
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// `n` echo clients over `instants` steps, each publishing a sample every `every`-th
/// step to `degree` others: (instants per second, CPU µs per client-instant).
pub fn lockstep(n: usize, degree: usize, instants: u64, every: u64) -> Result<(f64, f64), String> {
    super::runtime().block_on(async {
        let (session, kids) = start(n, |e, id| {
            [
                "--echo".to_owned(),
                e.to_owned(),
                id.to_string(),
                n.to_string(),
                degree.to_string(),
                every.to_string(),
            ]
            .into()
        })
        .await?;
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<u64>();
        let _sub = session
            .declare_subscriber("floor/done/*")
            .callback(move |s| {
                let _ = tx.send(word(&s.payload().to_bytes()));
            })
            .await
            .map_err(|e| e.to_string())?;
        let step = net::declare_publisher(&session, STEP.to_owned())
            .await
            .map_err(|e| e.to_string())?;
        let t = Instant::now();
        for k in 0..instants {
            step.put(k.to_le_bytes().to_vec())
                .await
                .map_err(|e| e.to_string())?;
            let mut got = 0;
            while got < n {
                match tokio::time::timeout(Duration::from_secs(10), rx.recv()).await {
                    Ok(Some(j)) if j == k => got += 1,
                    Ok(Some(_)) => {}
                    _ => return Err(format!("instant {k}: {got} of {n} answers within 10 s")),
                }
            }
        }
        let rate = instants as f64 / t.elapsed().as_secs_f64();
        step.put(u64::MAX.to_le_bytes().to_vec())
            .await
            .map_err(|e| e.to_string())?;
        let cpu: f64 = kids
            .outputs()?
            .iter()
            .filter_map(|o| o.trim().parse::<f64>().ok())
            .sum();
        let _ = session.close().await;
        Ok((rate, cpu / (n as u64 * instants) as f64 * 1e6))
    })
}

/// What [`realtime`] measured: tick overruns (fraction), latency p50/p99 (µs,
/// medians over clients), CPU µs per tick.
pub struct Realtime {
    pub overruns: f64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub cpu_us: f64,
}

/// `n` talkers at `period` for `ticks`, each publishing every `every`-th tick to
/// `degree` subscribers.
pub fn realtime(
    n: usize,
    degree: usize,
    period: Duration,
    ticks: u64,
    every: u64,
) -> Result<Realtime, String> {
    super::runtime().block_on(async {
        let (session, kids) = start(n, |e, id| {
            [
                "--talker".to_owned(),
                e.to_owned(),
                id.to_string(),
                n.to_string(),
                degree.to_string(),
                period.as_nanos().to_string(),
                ticks.to_string(),
                every.to_string(),
            ]
            .into()
        })
        .await?;
        let begin = net::unix_ns() + 500_000_000;
        session
            .put(START, begin.to_le_bytes().to_vec())
            .await
            .map_err(|e| e.to_string())?;
        let outputs = tokio::task::spawn_blocking(move || kids.outputs())
            .await
            .map_err(|e| e.to_string())??;
        let _ = session.close().await;
        let (mut cpu, mut overruns) = (0.0, 0u64);
        let (mut p50, mut p99) = (Vec::new(), Vec::new());
        for o in &outputs {
            let f: Vec<f64> = o
                .split_whitespace()
                .filter_map(|v| v.parse().ok())
                .collect();
            if f.len() == 4 {
                cpu += f[0];
                overruns += f[1] as u64;
                p50.push(f[2]);
                p99.push(f[3]);
            }
        }
        if p50.len() < n {
            return Err(format!("{} of {n} talkers reported", p50.len()));
        }
        let ticks_all = (n as u64 * ticks) as f64;
        Ok(Realtime {
            overruns: overruns as f64 / ticks_all,
            p50_us: crate::support::median(&mut p50),
            p99_us: crate::support::median(&mut p99),
            cpu_us: cpu / ticks_all * 1e6,
        })
    })
}
