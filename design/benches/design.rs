//! Design at scale (issue 21.5): how long validating a generated formation takes with its
//! stress computed (the conditioned method, the checks of Assumption 2 and of Ω_ff, the
//! scale), at 1000, 2000 and 10,000 agents, on the Delaunay formations of `coordinator
//! generate` and on denser k-nearest ones (k = 14 and 18: mean degree 15.7 and 20.0 at
//! 10,000 agents).
//!
//! `cargo test --release -p design --bench design` (the release build the workspace
//! already has; `cargo bench` works too). Each size is designed `DESIGN_REPEATS` times
//! (default 3) in process (`Swarm::from_toml`, what `coordinator design` and every run
//! do first), and the median wall and CPU seconds are printed. With `AFFINE_OLD` set to
//! an older `coordinator` binary (e.g. one built from main before this change), the
//! same files are also designed by `$AFFINE_OLD design FILE` in a child process, once
//! per size (the old path takes minutes at 10,000), and the ratio old/new is printed.
//! `DESIGN_SIZES=1000,2000` picks sizes, `DESIGN_GRAPHS=delaunay,knn` the graphs
//! (`knn` runs both k). CPU seconds are quoted beside the wall clock
//! because the machine is shared: they are what the design costs.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use design::config::Swarm;
use design::generate::{generate, GenerateOptions, GraphRule};

/// CPU seconds (user + system) of this process and of its waited-for children.
fn cpu_seconds() -> (f64, f64) {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<f64> = after
        .split_whitespace()
        .map(|f| f.parse().unwrap_or(0.0))
        .collect();
    // After the command: state(0) ppid … utime(11) stime(12) cutime(13) cstime(14).
    let tick = 100.0; // USER_HZ on Linux
    let at = |k: usize| fields.get(k).copied().unwrap_or(0.0) / tick;
    (at(11) + at(12), at(13) + at(14))
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

struct Case {
    label: String,
    toml: String,
    edges: usize,
}

fn case(n: usize, graph: GraphRule) -> Case {
    let o = GenerateOptions {
        graph,
        seed: 3,
        ..GenerateOptions::new(n, 2)
    };
    let g = generate(&o).expect("generate");
    let name = match graph {
        GraphRule::Knn { k } => format!("knn{k}"),
        other => other.name().to_string(),
    };
    Case {
        label: format!("{n} {name}"),
        toml: g.toml,
        edges: g.summary.edges,
    }
}

fn main() {
    let repeats: usize = std::env::var("DESIGN_REPEATS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let sizes: Vec<usize> = std::env::var("DESIGN_SIZES")
        .unwrap_or_else(|_| "1000,2000,10000".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let graphs = std::env::var("DESIGN_GRAPHS").unwrap_or_else(|_| "delaunay,knn".into());
    let old = std::env::var("AFFINE_OLD").ok().map(PathBuf::from);
    let dir = std::env::temp_dir().join(format!("design-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    println!(
        "{:<16} {:>7} {:>10} {:>10} {:>12} {:>12} {:>8} {:>10} {:>5}",
        "formation",
        "edges",
        "new wall",
        "new CPU",
        "old wall",
        "old CPU",
        "old/new",
        "cond(Ω_ff)",
        "iter"
    );
    for &n in &sizes {
        for graph in [
            GraphRule::Delaunay,
            GraphRule::Knn { k: 14 },
            GraphRule::Knn { k: 18 },
        ] {
            if !graphs.split(',').any(|g| g == graph.name()) {
                continue;
            }
            let c = case(n, graph);
            let (mut walls, mut cpus) = (Vec::new(), Vec::new());
            let mut cond = 0.0;
            let mut iterations = 0;
            for _ in 0..repeats {
                let (cpu0, _) = cpu_seconds();
                let t = Instant::now();
                let swarm = Swarm::from_toml(&c.toml, "bench").expect("the formation designs");
                walls.push(t.elapsed().as_secs_f64());
                cpus.push(cpu_seconds().0 - cpu0);
                cond = swarm.stress.omega_ff_condition().unwrap_or(0.0);
                if let Some(c) = swarm.stress.conditioning {
                    iterations = c.iterations;
                }
                std::hint::black_box(&swarm);
            }
            let (wall, cpu) = (median(walls), median(cpus));
            let (mut old_wall, mut old_cpu) = (f64::NAN, f64::NAN);
            if let Some(bin) = &old {
                let path = dir.join(format!("{}.toml", c.label.replace(' ', "-")));
                std::fs::write(&path, &c.toml).expect("write the formation");
                let (_, child0) = cpu_seconds();
                let t = Instant::now();
                let out = Command::new(bin).arg("design").arg(&path).output();
                old_wall = t.elapsed().as_secs_f64();
                old_cpu = cpu_seconds().1 - child0;
                match out {
                    Ok(o) if o.status.success() => {}
                    Ok(o) => {
                        eprintln!(
                            "old design of {} failed: {}",
                            c.label,
                            String::from_utf8_lossy(&o.stderr)
                        );
                        old_wall = f64::NAN;
                    }
                    Err(e) => eprintln!("could not run {}: {e}", bin.display()),
                }
            }
            println!(
                "{:<16} {:>7} {:>9.2}s {:>9.2}s {:>11.2}s {:>11.2}s {:>7.1}× {:>10.1} {:>5}",
                c.label,
                c.edges,
                wall,
                cpu,
                old_wall,
                old_cpu,
                old_cpu / cpu,
                cond,
                iterations
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
