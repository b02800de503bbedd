//! `monitor --web` and `monitor --foxglove` (either or both): attach to the swarm of
//! the newest live `run.json` under `--out` (or of `--run`), load its scenario from
//! run.json's `config`, and serve the views until its last plan ends (then the web
//! view's linger) or Ctrl-C.
//!
//! Why this exists: both viewers need the same run.json, scenario and plans, and
//! the same wait for the end; one attach serves them side by side.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context, Result};
use design::config::Swarm;

use super::Attach;
use crate::foxglove::{FoxgloveFlags, LiveFoxglove};
use crate::web::layout;
use crate::web::live::Follow;
use crate::web::members::Trust;
use crate::web::{LiveWeb, WebFlags};

/// The run attached to: its plans as the views follow them, its router, and the
/// coordinator's pid (0 if unknown).
struct Attached {
    follow: Follow,
    /// The run.json attached to.
    run_json: PathBuf,
    endpoint: String,
    pid: u64,
}

/// Reads the run.json to attach to and the scenario it names.
fn attached(attach: &Attach) -> Result<Attached> {
    let (path, info) = find_run_json(&attach.out, attach.run.as_deref())?;
    let field = |k: &str| -> Result<String> {
        info[k]
            .as_str()
            .map(str::to_owned)
            .with_context(|| format!("{}: no {k:?}", path.display()))
    };
    let endpoint = match &attach.connect {
        Some(e) => e.clone(),
        None => field("endpoint")?,
    };
    let config = PathBuf::from(field("config")?);
    let swarm = Swarm::load(&config)
        .with_context(|| format!("loading the run's scenario {}", config.display()))?;
    let names: Vec<String> = info["plans"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    if names.is_empty() {
        bail!("{}: no plans", path.display());
    }
    let plans = names
        .iter()
        .map(|n| layout::plan_named(&swarm, n))
        .collect::<Result<Vec<_>>>()?;
    let follow = Follow {
        swarm: Arc::new(swarm),
        plans,
        base_run_id: field("base_run_id")?,
        mode: field("mode")?,
        config: config.display().to_string(),
        out: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        trust: Trust::of_run_json(&info).with_context(|| {
            format!(
                "{}: no valid \"coordinator_source\" (the coordinator's session, 32 hex digits): \
                 the live view takes samples only from the members the coordinator names",
                path.display()
            )
        })?,
    };
    Ok(Attached {
        follow,
        run_json: path.clone(),
        endpoint,
        pid: info["pid"].as_u64().unwrap_or(0),
    })
}

/// Serves the views the flags ask for (at least one) until the run is over.
pub async fn serve(attach: &Attach, web: &WebFlags, foxglove: &FoxgloveFlags) -> Result<()> {
    let run = attached(attach)?;
    let session = attach.open(&run.endpoint).await?;
    let fox = match foxglove.foxglove.as_deref() {
        Some(addr) => {
            let fox = LiveFoxglove::start(addr, &session, run.follow.clone()).await?;
            fox.reseed(&run.run_json);
            println!("monitor: foxglove at {}", fox.url);
            Some(fox)
        }
        None => None,
    };
    let web = match web.web {
        Some(_) => {
            let view = LiveWeb::start(web, &session, run.follow.clone()).await?;
            view.reseed(&run.run_json);
            println!("monitor: live view at {}", view.url);
            Some(view)
        }
        None => None,
    };
    let mut signals = crate::process::Signals::new();
    loop {
        tokio::select! {
            _ = signals.recv() => {
                if let Some(fox) = fox {
                    fox.end().await;
                }
                let _ = session.close().await;
                return Ok(());
            }
            _ = tokio::time::sleep(Duration::from_millis(200)) => {}
        }
        let done = match (&web, &fox) {
            (Some(w), _) => w.all_done(),
            (None, Some(f)) => f.all_done(),
            (None, None) => true,
        };
        let gone = run.pid > 0 && !Path::new(&format!("/proc/{}", run.pid)).exists();
        if done || gone {
            break;
        }
    }
    if let Some(fox) = &fox {
        fox.finish(None);
    }
    if let Some(web) = web {
        web.end(None, &mut signals).await;
    }
    if let Some(fox) = fox {
        fox.end().await;
    }
    let _ = session.close().await;
    Ok(())
}

/// The `run.json` to attach to: the newest one under `out` whose coordinator is alive
/// (of run `run` if given).
fn find_run_json(out: &Path, run: Option<&str>) -> Result<(PathBuf, serde_json::Value)> {
    super::discover::newest_live_run(out, |v| {
        run.is_none_or(|r| v["run_id"] == r || v["base_run_id"] == r)
    })
    .with_context(|| {
        format!(
            "monitor --web/--foxglove: no run.json of a live coordinator under {}{} (the \
             view needs its scenario file and plans)",
            out.display(),
            run.map(|r| format!(" for run {r}")).unwrap_or_default()
        )
    })
}
