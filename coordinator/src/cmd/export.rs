//! `coordinator export RUN_DIR --mcap FILE`: a finished run's recording, made from
//! its traces after the fact (the work is `recording::export_dir`'s).

use std::path::PathBuf;

use anyhow::Result;

/// Arguments of `coordinator export`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// A `run`'s scenario result directory (report.json and trace/agent-<id>.csv),
    /// e.g. out/case1-state/nominal.
    pub run_dir: PathBuf,
    /// The MCAP file to write. The samples are re-encoded from the traces when every
    /// instant was traced (--trace-every 1), with publish time = log time = k·dt;
    /// a decimated trace gives no sample channels.
    #[arg(long, value_name = "FILE")]
    pub mcap: PathBuf,
    /// The scenario file (default: `config` of the run.json beside RUN_DIR).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let (path, exported) =
        crate::recording::export_dir(&args.run_dir, args.config.as_deref(), &args.mcap)?;
    println!(
        "recording {} ({} messages, {:.1} MB{})",
        path.display(),
        exported.stats.total(),
        exported.stats.bytes as f64 / 1e6,
        if exported.samples {
            ""
        } else {
            "; no sample channels: the trace is decimated"
        }
    );
    Ok(())
}
