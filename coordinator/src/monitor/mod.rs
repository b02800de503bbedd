//! `coordinator monitor`: attaches to a running swarm over Zenoh and shows, refreshed
//! in the terminal, every agent's event count, its rate over the last second, the
//! age of its last sample and whether it is alive — this project's `ros2 topic hz`.
//!
//! It only subscribes (samples and liveliness); it publishes nothing and declares no
//! token, so it never disturbs the run. It exits when the coordinators it saw are
//! gone (printing the final table), or on Ctrl-C.

mod attach;
pub mod discover;
mod state;
mod view;
pub mod views;

use std::io::IsTerminal;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use wire::keys::{self, RunKeys};
use zenoh::sample::SampleKind;

pub use attach::Attach;
use state::MonitorState;

/// How the terminal table is shown.
#[derive(Debug, Clone, Copy)]
pub struct Table {
    /// Refresh period, ms.
    pub interval_ms: u64,
    /// The final counts as one JSON line instead of the final table.
    pub json: bool,
    /// Give up if no coordinator is seen within this many seconds.
    pub attach_timeout_s: f64,
}

/// `coordinator monitor`: attaches as `attach` says and shows the table until the
/// coordinators it saw are gone, or Ctrl-C.
pub async fn watch(attach: &Attach, table: Table) -> Result<()> {
    let (endpoint, run) = match (&attach.connect, &attach.run) {
        (Some(e), r) => (e.clone(), r.clone()),
        (None, r) => {
            let (e, id) = discover(&attach.out)?;
            (e, r.clone().or(Some(id)))
        }
    };
    let session = attach.open(&endpoint).await?;
    let pattern = match &run {
        Some(id) => RunKeys::new(id).map_err(anyhow::Error::msg)?.all_samples(),
        None => keys::any_run_samples(),
    };
    let state = Arc::new(Mutex::new(MonitorState::default()));

    let st = state.clone();
    let _samples = session
        .declare_subscriber(pattern)
        .callback(move |sample| {
            let key = sample.key_expr().as_str().to_owned();
            let Some((run, id, _)) = keys::parse_agent_key(&key) else {
                return;
            };
            let bytes = sample.payload().to_bytes();
            let now = Instant::now();
            let mut st = st.lock().unwrap_or_else(|e| e.into_inner());
            match wire::decode_sample_any(&bytes) {
                Ok(m) if m.agent as usize == id => {
                    st.on_sample(&run, id, m.events, m.instant, m.initial, now)
                }
                _ => st.on_malformed(&run),
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to samples: {e}"))?;

    let alive_pattern = match &run {
        Some(id) => RunKeys::new(id).map_err(anyhow::Error::msg)?.all_alive(),
        None => keys::any_run_alive(),
    };
    let st = state.clone();
    let _alive = session
        .liveliness()
        .declare_subscriber(alive_pattern)
        .history(true)
        .callback(move |sample| {
            let key = sample.key_expr().as_str();
            let alive = sample.kind() == SampleKind::Put;
            let Some(run) = keys::parse_run(key).map(str::to_owned) else {
                return;
            };
            let now = Instant::now();
            let mut st = st.lock().unwrap_or_else(|e| e.into_inner());
            if keys::is_alive_coordinator(key) {
                st.on_coordinator_alive(&run, alive, now);
            } else if let Some((id, _)) = keys::parse_alive_agent(key) {
                st.on_agent_alive(&run, id, alive, now);
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to liveliness: {e}"))?;

    let tty = std::io::stdout().is_terminal();
    let started = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(table.interval_ms.max(50)));
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    loop {
        tokio::select! {
            _ = &mut ctrl_c => break,
            _ = tick.tick() => {}
        }
        let st = state.lock().unwrap_or_else(|e| e.into_inner()).clone();
        if st.all_done() {
            break;
        }
        if !st.runs.values().any(|r| r.coordinator_seen)
            && started.elapsed().as_secs_f64() > table.attach_timeout_s
        {
            bail!(
                "no coordinator seen on {endpoint} within {} s{}",
                table.attach_timeout_s,
                run.as_deref()
                    .map(|r| format!(" for run {r}"))
                    .unwrap_or_default()
            );
        }
        if tty {
            if let Some((id, view)) = st.current() {
                print!("\x1b[2J\x1b[H{}", view::table(id, view, Instant::now()));
            }
        }
    }
    // Let samples already on the link arrive before the final count.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let st = state.lock().unwrap_or_else(|e| e.into_inner()).clone();
    match st.current() {
        Some((id, view)) if table.json => println!("{}", view::final_json(id, view)),
        Some((id, view)) => print!("{}", view::table(id, view, Instant::now())),
        None => println!("no agents seen"),
    }
    let _ = session.close().await;
    Ok(())
}

/// The endpoint and run id of the newest `run.json` under `out` whose coordinator is
/// still alive.
fn discover(out: &Path) -> Result<(String, String)> {
    let found = discover::newest_live_run(out, |v| {
        v["endpoint"].is_string() && v["run_id"].is_string()
    });
    match found {
        Some((_, v)) => Ok((
            v["endpoint"].as_str().unwrap_or_default().to_owned(),
            v["run_id"].as_str().unwrap_or_default().to_owned(),
        )),
        None => bail!(
            "no running swarm found under {} (no run.json of a live coordinator); pass --connect ENDPOINT",
            out.display()
        ),
    }
}
