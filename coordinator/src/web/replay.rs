//! `coordinator replay RUN_DIR`: the live view's page, served from a finished run's
//! `trace.csv` (the true states pᵢ and the events per instant) and `report.json`,
//! played back at real speed or `--speed X`, looping or holding the final state.
//!
//! The scenario file comes from `--config` or from the `run.json` beside the
//! scenario directory (what `run` leaves); the trace is read row by row as the
//! playback goes, so memory does not grow with its length.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use design::config::Swarm;
use report::Report;

use super::layout::{plan_named, Layout, LayoutInfo};
use super::live::{period_for, publish};
use super::server::{parse_addr, Server};
use super::state::WebState;

/// What to replay, and how (`coordinator replay`'s flags).
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// A scenario's result directory (with trace.csv and report.json), e.g.
    /// out/case1-state/nominal.
    pub run_dir: PathBuf,
    /// The scenario file (default: `config` of the run.json beside RUN_DIR).
    pub config: Option<PathBuf>,
    /// Playback speed: X× the run's own time (dt per instant).
    pub speed: f64,
    /// Start again from the beginning after the end (2 s on the final state between).
    pub repeat: bool,
    /// Address of the page (port 0: chosen at run time).
    pub web: String,
    /// Without --loop: exit this many seconds after the end (default: hold the final
    /// state until Ctrl-C).
    pub linger: Option<f64>,
}

/// Where each agent's values are in a `trace.csv` row.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    /// Per agent (index id − 1): the columns of p0..p{d-1}.
    pub p: Vec<Vec<usize>>,
    /// Per agent: the `event` column (events since the previous row).
    pub event: Vec<usize>,
    pub width: usize,
}

impl Columns {
    /// From the header line (`k,t,a1.p0,…,a1.event,a2.p0,…`).
    pub fn parse(header: &str, n: usize, d: usize) -> Result<Columns> {
        let names: Vec<&str> = header.trim().split(',').collect();
        let find = |name: &str| {
            names
                .iter()
                .position(|c| *c == name)
                .with_context(|| format!("trace.csv has no column {name}"))
        };
        if names.first() != Some(&"k") {
            bail!("trace.csv: the header does not start with k");
        }
        let mut p = Vec::with_capacity(n);
        let mut event = Vec::with_capacity(n);
        for id in 1..=n {
            p.push(
                (0..d)
                    .map(|j| find(&format!("a{id}.p{j}")))
                    .collect::<Result<Vec<_>>>()?,
            );
            event.push(find(&format!("a{id}.event"))?);
        }
        Ok(Columns {
            p,
            event,
            width: names.len(),
        })
    }
}

/// One row: the instant, each agent's p and its events since the previous row.
pub fn parse_row(line: &str, cols: &Columns) -> Result<(u64, Vec<Vec<f64>>, Vec<u64>)> {
    let vals: Vec<&str> = line.trim().split(',').collect();
    if vals.len() != cols.width {
        bail!("{} columns, expected {}", vals.len(), cols.width);
    }
    let num = |i: usize| -> Result<f64> {
        vals[i]
            .parse::<f64>()
            .with_context(|| format!("column {i}: {:?} is not a number", vals[i]))
    };
    let k = num(0)?;
    if !(k >= 0.0 && k.is_finite()) {
        bail!("instant {k}");
    }
    let mut p = Vec::with_capacity(cols.p.len());
    for c in &cols.p {
        p.push(c.iter().map(|&i| num(i)).collect::<Result<Vec<_>>>()?);
    }
    let events = cols
        .event
        .iter()
        .map(|&i| num(i).map(|e| e.max(0.0) as u64))
        .collect::<Result<Vec<_>>>()?;
    Ok((k as u64, p, events))
}

/// The scenario file: `--config`, else run.json's `config` beside the directory.
fn config_of(args: &ReplayOptions) -> Result<PathBuf> {
    if let Some(c) = &args.config {
        return Ok(c.clone());
    }
    let run_json = args
        .run_dir
        .parent()
        .map(|p| p.join("run.json"))
        .unwrap_or_else(|| PathBuf::from("run.json"));
    let text = std::fs::read_to_string(&run_json).with_context(|| {
        format!(
            "reading {} (pass --config FILE for a run without one, e.g. from simulate)",
            run_json.display()
        )
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", run_json.display()))?;
    v["config"]
        .as_str()
        .map(PathBuf::from)
        .with_context(|| format!("{}: no config", run_json.display()))
}

fn read_report(dir: &Path) -> Result<Report> {
    let path = dir.join("report.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// The trace being played: the open file and each agent's events so far.
struct Playback {
    lines: std::io::Lines<BufReader<std::fs::File>>,
    cols: Columns,
    events: Vec<u64>,
    line: usize,
    /// A row read ahead, not yet due.
    ahead: Option<(u64, Vec<Vec<f64>>, Vec<u64>)>,
}

impl Playback {
    fn open(path: &Path, n: usize, d: usize) -> Result<Playback> {
        let file =
            std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = BufReader::new(file).lines();
        let header = lines
            .next()
            .transpose()
            .with_context(|| format!("reading {}", path.display()))?
            .with_context(|| format!("{} is empty", path.display()))?;
        let cols = Columns::parse(&header, n, d)
            .with_context(|| format!("{} does not fit the scenario", path.display()))?;
        Ok(Playback {
            lines,
            cols,
            events: vec![0; n],
            line: 1,
            ahead: None,
        })
    }

    /// Applies every row up to instant `until`; `Ok(false)` at the end of the file.
    fn advance(&mut self, until: u64, state: &mut WebState, now: f64) -> Result<bool> {
        loop {
            let row = match self.ahead.take() {
                Some(r) => r,
                None => {
                    let Some(line) = self.lines.next() else {
                        return Ok(false);
                    };
                    self.line += 1;
                    let line = line.context("reading trace.csv")?;
                    parse_row(&line, &self.cols)
                        .with_context(|| format!("trace.csv line {}", self.line))?
                }
            };
            if row.0 > until {
                self.ahead = Some(row);
                return Ok(true);
            }
            let (k, p, new) = row;
            for (i, state_i) in p.iter().enumerate() {
                self.events[i] += new[i];
                state.on_trace_row(i + 1, k, self.events[i], state_i, now);
            }
        }
    }
}

/// Serves the page of `args.run_dir` until the playback ends (and its linger) or Ctrl-C.
pub async fn replay(args: ReplayOptions) -> Result<()> {
    if !(args.speed.is_finite() && args.speed > 0.0) {
        bail!("--speed must be a positive number, not {}", args.speed);
    }
    if let Some(l) = args.linger {
        if !(l.is_finite() && l >= 0.0) {
            bail!("--linger must be a number of seconds ≥ 0, not {l}");
        }
    }
    let report = read_report(&args.run_dir)?;
    let config = config_of(&args)?;
    let swarm = Swarm::load(&config).with_context(|| format!("loading {}", config.display()))?;
    let plan = plan_named(&swarm, &report.scenario)
        .with_context(|| format!("{} has no plan {:?}", config.display(), report.scenario))?;
    if report.agents.len() != swarm.n {
        bail!(
            "report.json has {} agents, {} has {}",
            report.agents.len(),
            config.display(),
            swarm.n
        );
    }
    let trace = args.run_dir.join("trace.csv");
    let (n, d, dt) = (swarm.n, swarm.system.dim(), swarm.dt);
    Playback::open(&trace, n, d)?;
    let mode = format!("replay ({} run) at {}×", report.mode, args.speed);
    let plans = vec![plan.name.clone()];
    let layout = Layout::of(
        &swarm,
        &plan,
        &LayoutInfo {
            run: "replay",
            config: &config.display().to_string(),
            mode: &mode,
            plan_index: 0,
            plans: &plans,
            positions: "the true states pᵢ recorded in trace.csv",
        },
    );
    let swarm = Arc::new(swarm);
    let mut state = WebState::new(Arc::clone(&swarm), plan.clone(), layout.clone());
    let server = Server::bind(parse_addr(&args.web)?).await?;
    println!(
        "replay: serving {} ({})",
        server.url,
        args.run_dir.display()
    );
    let _ = std::io::stdout().flush();

    let ctrl_c = crate::process::shutdown_signal();
    tokio::pin!(ctrl_c);
    let started = Instant::now();
    let mut cache: (u64, Arc<str>) = (0, Arc::from("null"));
    let mut period = period_for(n, Duration::ZERO);
    loop {
        let mut playback = Playback::open(&trace, n, d)?;
        let t0 = Instant::now();
        let mut ended = false;
        loop {
            let now = started.elapsed().as_secs_f64();
            if !ended {
                let until = (t0.elapsed().as_secs_f64() * args.speed / dt).floor() as u64;
                if !playback.advance(until, &mut state, now)? {
                    state.set_report(&report);
                    ended = true;
                }
            }
            // After the end, frames go on while the rates decay.
            if ended && !state.changed(now) {
                break;
            }
            period = period_for(n, publish(&mut state, now, period, &mut cache, &server));
            tokio::select! {
                _ = &mut ctrl_c => return Ok(()),
                _ = tokio::time::sleep(period) => {}
            }
        }
        let hold = match (args.repeat, args.linger) {
            (true, _) => Some(Duration::from_secs(2)),
            (false, Some(l)) => Some(Duration::from_secs_f64(l)),
            (false, None) => None,
        };
        match hold {
            Some(h) => tokio::select! {
                _ = &mut ctrl_c => return Ok(()),
                _ = tokio::time::sleep(h) => {}
            },
            None => {
                (&mut ctrl_c).await;
                return Ok(());
            }
        }
        if !args.repeat {
            return Ok(());
        }
        state.switch_plan(plan.clone(), layout.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_rows() {
        let header = "k,t,a1.p0,a1.p1,a1.gamma,a1.event,a2.p0,a2.p1,a2.y0,a2.event";
        let cols = Columns::parse(header, 2, 2).unwrap();
        assert_eq!(cols.p, vec![vec![2, 3], vec![6, 7]]);
        assert_eq!(cols.event, vec![5, 9]);
        let (k, p, ev) = parse_row("3,0.03,1,2,6,1,3,4,0.5,0", &cols).unwrap();
        assert_eq!(
            (k, p, ev),
            (3, vec![vec![1.0, 2.0], vec![3.0, 4.0]], vec![1, 0])
        );
        assert!(parse_row("3,0.03,1,2", &cols).is_err());
        assert!(parse_row("3,0.03,x,2,6,1,3,4,0.5,0", &cols).is_err());
        assert!(Columns::parse(header, 3, 2).is_err());
        assert!(Columns::parse("t,k", 1, 1).is_err());
    }
}
