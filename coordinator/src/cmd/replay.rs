//! `coordinator replay RUN_DIR`: the live view of a finished run, from its
//! `trace.csv` and `report.json` (the playback itself is `web::replay`).

use std::path::PathBuf;

use anyhow::Result;

use crate::web::replay::{replay, ReplayOptions};

/// Arguments of `coordinator replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// A scenario's result directory (with trace.csv and report.json), e.g.
    /// out/case1-state/nominal.
    pub run_dir: PathBuf,
    /// The scenario file (default: `config` of the run.json beside RUN_DIR).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Playback speed: X× the run's own time (dt per instant).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Start again from the beginning after the end (2 s on the final state between).
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Address of the page (port 0: chosen at run time).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:0")]
    pub web: String,
    /// Without --loop: exit this many seconds after the end (default: hold the final
    /// state until Ctrl-C).
    #[arg(long, value_name = "SECS")]
    pub linger: Option<f64>,
}

pub fn run(args: Args) -> Result<()> {
    let options = ReplayOptions {
        run_dir: args.run_dir,
        config: args.config,
        speed: args.speed,
        repeat: args.repeat,
        web: args.web,
        linger: args.linger,
    };
    net::runtime(1)?.block_on(replay(options))
}
