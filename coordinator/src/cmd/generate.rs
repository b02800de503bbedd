//! `coordinator generate`: writes a scenario file for a large generated formation, so
//! that a user can try 1,000 agents in one command. The flags map one to one onto
//! `design::generate::GenerateOptions`; this file only parses them, calls the
//! library and writes the text.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use design::generate::{
    default_leaders, default_placement, generate, GenerateOptions, GraphRule, LeaderPlacement,
    Plant, StressOutput,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum GraphArg {
    /// Delaunay triangulation plus the far diagonal of every two adjacent triangles (2-D only).
    Delaunay,
    /// The Delaunay triangulation alone (2-D only; planar, usually fails Assumption 2).
    DelaunayPlain,
    /// Every agent joined to its --k nearest, symmetrized, components joined.
    Knn,
    /// The stacked triangulation of the benchmarks (own positions; leaders at its corners).
    Stacked,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlacementArg {
    /// Spread over the boundary of the box (the convex hull of the formation).
    Hull,
    /// At corners of the box (at most 2^dim leaders).
    Corners,
    /// Uniformly in the box, like the followers.
    Random,
    /// Spread through the formation (farthest-point sampling of the drawn agents), so
    /// that every follower is within a few hops of a leader.
    Spread,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// ṗ = u (A = 0, B = I), state = position.
    SingleIntegrator,
    /// Per axis ẋ = v, v̇ = u; state (x1, v1, x2, v2, ...), as Case 2 of the paper.
    DoubleIntegrator,
    /// ṗ = Ap + u with A = [[0, 1], [-1, 0]] in the x-y plane (B = I).
    Rotating,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StressArg {
    /// Write `stress_method = "conditioned"`: the loader computes the stress.
    Local,
    /// Design the stress now and write it as an n×n matrix (at most 200 agents).
    Dense,
}

#[derive(Debug, Clone, clap::Args)]
#[command(
    long_about = "Writes a scenario file for a generated formation: seeded pseudo-random \
nominal positions in the box [-extent, extent]^dim, the leaders first (agents 1..=leaders, \
checked to affinely span R^dim), a graph from --graph, the dynamics from --plant, the \
trigger and adaptive parameters of the paper's cases, three scenarios (nominal, rotation, \
scale-up) and a maneuver `tour` chaining them. The file is deterministic in the flags. \
Prints the path and a one-line summary (agents, edges, degrees)."
)]
pub struct Args {
    /// Number of agents n (at most 20000).
    #[arg(long)]
    pub agents: usize,
    /// Dimension of the positions: 2 or 3.
    #[arg(long, default_value_t = 2)]
    pub dim: usize,
    /// Number of leaders, at least dim + 1 [default: a tenth of --agents, at least
    /// dim + 1; dim + 1 for --graph stacked].
    #[arg(long)]
    pub leaders: Option<usize>,
    /// Where the leaders are [default: spread; hull for --graph stacked].
    #[arg(long, value_enum)]
    pub leader_placement: Option<PlacementArg>,
    /// Graph rule [default: delaunay for --dim 2, knn for --dim 3].
    #[arg(long, value_enum)]
    pub graph: Option<GraphArg>,
    /// Neighbours per agent for --graph knn, at least dim + 1 [default: 4·dim].
    #[arg(long)]
    pub k: Option<usize>,
    /// Agent dynamics.
    #[arg(long, value_enum, default_value_t = PlantArg::DoubleIntegrator)]
    pub plant: PlantArg,
    /// Seed of the positions and of the initial states.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Half the side of the box the followers are drawn in.
    #[arg(long, default_value_t = 10.0)]
    pub extent: f64,
    /// Seconds per scenario (`simulation.duration`; dt is 0.01).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// How the stress gets into the file.
    #[arg(long, value_enum, default_value_t = StressArg::Local)]
    pub stress: StressArg,
    /// `name` in the file [default: generated-<agents>].
    #[arg(long)]
    pub name: Option<String>,
    /// File to write [default: generated-<agents>.toml in the current directory].
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Overwrite the file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// The library options of the flags.
pub fn options(args: &Args) -> Result<GenerateOptions> {
    let defaults = GenerateOptions::new(args.agents, args.dim);
    let graph = match (args.graph, args.k) {
        (None, None) => defaults.graph,
        (None | Some(GraphArg::Knn), Some(k)) => GraphRule::Knn { k },
        (Some(GraphArg::Knn), None) => GraphRule::Knn { k: 4 * args.dim },
        (Some(g), Some(k)) => bail!(
            "--k {k} applies only to --graph knn, not --graph {}",
            g.to_possible_value()
                .map(|v| v.get_name().to_owned())
                .unwrap_or_default()
        ),
        (Some(GraphArg::Delaunay), None) => GraphRule::Delaunay,
        (Some(GraphArg::DelaunayPlain), None) => GraphRule::DelaunayPlain,
        (Some(GraphArg::Stacked), None) => GraphRule::Stacked,
    };
    Ok(GenerateOptions {
        leaders: args
            .leaders
            .unwrap_or_else(|| default_leaders(args.agents, args.dim, graph)),
        placement: match args.leader_placement {
            None => default_placement(graph),
            Some(PlacementArg::Hull) => LeaderPlacement::Hull,
            Some(PlacementArg::Corners) => LeaderPlacement::Corners,
            Some(PlacementArg::Random) => LeaderPlacement::Random,
            Some(PlacementArg::Spread) => LeaderPlacement::Spread,
        },
        graph,
        plant: match args.plant {
            PlantArg::SingleIntegrator => Plant::SingleIntegrator,
            PlantArg::DoubleIntegrator => Plant::DoubleIntegrator,
            PlantArg::Rotating => Plant::Rotating,
        },
        seed: args.seed,
        extent: args.extent,
        duration: args.duration,
        stress: match args.stress {
            StressArg::Local => StressOutput::Local,
            StressArg::Dense => StressOutput::Dense,
        },
        name: args.name.clone(),
        ..defaults
    })
}

pub fn run(args: Args) -> Result<()> {
    let options = options(&args)?;
    let path = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("generated-{}.toml", args.agents)));
    if path.exists() && !args.force {
        bail!(
            "{} exists; pass --force to overwrite it or -o to choose another file",
            path.display()
        );
    }
    let start = Instant::now();
    let generated = generate(&options)?;
    std::fs::write(&path, &generated.toml)
        .with_context(|| format!("writing the scenario file {}", path.display()))?;
    println!(
        "wrote {} in {:.3} s: {}",
        path.display(),
        start.elapsed().as_secs_f64(),
        generated.summary
    );
    Ok(())
}
