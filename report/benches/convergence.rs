//! Whether large formations form, and what it costs in messages (issue 17): the
//! README's convergence table.
//!
//! For n = 10, 30, 100, 300, 1000 agents, 60 s at dt = 0.01 in process (the reference,
//! equal to lockstep over processes to the bit), nominal scenario, on two kinds of
//! formation: the project's `generate` (uniform positions, Delaunay graph with
//! diagonals) and a formation it did not make (a jittered triangular lattice, every
//! pair within 2.05 spacings joined: mean degree ≈ 17), each with 3 leaders on the
//! hull against 5 % and 10 % spread (farthest-point) leaders. The stress is the loader's
//! default for n > 60 (`conditioned`) at the automatic scale. Printed per row:
//! λ_min(Ω_ff), cond(Ω_ff) and what the `local` method gives on the same formation,
//! the scale s, the estimated and measured largest dᵢ, t_ε
//! (error within 1e-2 of the diameter), the final error over the diameter, and the
//! events per agent per second.
//!
//! `cargo bench -p report --bench convergence` (all sizes; `-- 100 300` for some).

use std::time::Instant;

use design::config::Swarm;
use design::generate::{generate, layout::farthest_points, GenerateOptions, LeaderPlacement};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use report::{build_report, max_error, targets_at, Tracker, DEFAULT_TOLERANCE};

const DURATION: f64 = 60.0;

/// Leaders of a row: 3 on the hull, or a share of the agents spread.
#[derive(Clone, Copy)]
enum Leaders {
    Hull3,
    Spread(f64),
}

impl Leaders {
    fn label(self) -> String {
        match self {
            Leaders::Hull3 => "3 hull".into(),
            Leaders::Spread(f) => format!("{:.0} % spread", 100.0 * f),
        }
    }
    fn count(self, n: usize) -> usize {
        match self {
            Leaders::Hull3 => 3,
            Leaders::Spread(f) => ((f * n as f64).ceil() as usize).max(3),
        }
    }
}

fn generated(n: usize, leaders: Leaders) -> String {
    let o = GenerateOptions {
        leaders: leaders.count(n),
        placement: match leaders {
            Leaders::Hull3 => LeaderPlacement::Hull,
            Leaders::Spread(_) => LeaderPlacement::Spread,
        },
        seed: 7,
        duration: DURATION,
        ..GenerateOptions::new(n, 2)
    };
    generate(&o).expect("generate").toml
}

/// A jittered triangular lattice of n points scaled into [−10, 10]², its disc graph of
/// radius 2.05 spacings, and the leaders first.
fn lattice(n: usize, leaders: Leaders) -> (DMatrix<f64>, Vec<(usize, usize)>) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let cols = (n as f64 * 2.0 / 3f64.sqrt()).sqrt().ceil() as usize;
    let mut pts = Vec::with_capacity(n);
    let mut r = 0;
    while pts.len() < n {
        for c in 0..cols {
            if pts.len() == n {
                break;
            }
            let x = c as f64 + if r % 2 == 1 { 0.5 } else { 0.0 } + rng.gen_range(-0.15..0.15);
            let y = r as f64 * 3f64.sqrt() / 2.0 + rng.gen_range(-0.15..0.15);
            pts.push((x, y));
        }
        r += 1;
    }
    let (xmax, ymax) = pts
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), &(x, y)| (a.max(x), b.max(y)));
    let scale = 20.0 / xmax.max(ymax);
    let p = DMatrix::from_fn(n, 2, |i, c| {
        let v = if c == 0 { pts[i].0 } else { pts[i].1 };
        ((v * scale - 10.0) * 1e6).round() / 1e6 + 0.0
    });
    let first: Vec<usize> = match leaders {
        Leaders::Hull3 => {
            // The lattice points farthest along three directions 120° apart.
            (0..3)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / 3.0 + 0.3;
                    (0..n)
                        .max_by(|&a, &b| {
                            let f = |i: usize| p[(i, 0)] * t.cos() + p[(i, 1)] * t.sin();
                            f(a).total_cmp(&f(b))
                        })
                        .unwrap()
                })
                .collect()
        }
        Leaders::Spread(_) => farthest_points(&p, leaders.count(n)),
    };
    let mut order = first.clone();
    order.extend((0..n).filter(|i| !first.contains(i)));
    let p = DMatrix::from_fn(n, 2, |i, c| p[(order[i], c)]);
    let radius = 2.05 * scale;
    let mut edges = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            let d = ((p[(i, 0)] - p[(j, 0)]).powi(2) + (p[(i, 1)] - p[(j, 1)]).powi(2)).sqrt();
            if d <= radius {
                edges.push((i, j));
            }
        }
    }
    (p, edges)
}

/// A generated file of the same size with its formation replaced by `lattice`'s.
fn not_generated(n: usize, leaders: Leaders) -> String {
    let (p, edges) = lattice(n, leaders);
    let template = generated(n, Leaders::Spread(0.1));
    let start = template.find("[formation]").unwrap();
    let end = template.find("stress_method").unwrap();
    let mut f = String::from("[formation]\nnominal = [\n");
    for i in 0..n {
        f.push_str(&format!(
            "  [{:?}, 0.0, {:?}, 0.0],\n",
            p[(i, 0)],
            p[(i, 1)]
        ));
    }
    f.push_str(&format!(
        "]\nleaders = {:?}\nedges = [\n",
        (1..=leaders.count(n)).collect::<Vec<_>>()
    ));
    for (i, j) in &edges {
        f.push_str(&format!("  [{}, {}],\n", i + 1, j + 1));
    }
    f.push_str("]\nposition_components = [0, 2]\n");
    format!("{}{f}{}", &template[..start], &template[end..])
}

fn row(kind: &str, text: &str, leaders: Leaders) {
    let t0 = Instant::now();
    let swarm = match Swarm::from_toml(text, "bench") {
        Ok(s) => s,
        Err(e) => {
            println!("| {kind} | ? | {} | design failed: {e} |", leaders.label());
            return;
        }
    };
    let design_s = t0.elapsed().as_secs_f64();
    let plan = &swarm.plans("nominal").expect("nominal")[0];
    let t1 = Instant::now();
    let mut sim = design::reference(&swarm, plan).expect("targets");
    let mut formed = Tracker::new(&swarm, plan, DEFAULT_TOLERANCE);
    let mut diverged = None;
    while !sim.done() {
        let e = max_error(
            sim.nodes.iter().map(|n| n.agent().p()),
            targets_at(&swarm, plan, sim.k),
        );
        formed.observe(sim.k as u64, e);
        if let Err(d) = sim.step() {
            diverged = Some(d.to_string());
            break;
        }
    }
    let sim_s = t1.elapsed().as_secs_f64();
    let (lmin, cond) = (
        swarm.stress.omega_ff_min().unwrap_or(f64::NAN),
        swarm.stress.omega_ff_condition().unwrap_or(f64::NAN),
    );
    let local = Swarm::from_toml(
        &text.replace(
            "stress_method = \"conditioned\"",
            "stress_method = \"local\"",
        ),
        "local",
    )
    .ok()
    .and_then(|s| s.stress.omega_ff_condition())
    .map_or("fails".to_owned(), |c| format!("{c:.0}"));
    let sc = &swarm.stress_scale;
    let lead = format!(
        "| {kind} | {} | {} | {lmin:.2e} | {cond:.0} | {local} | {:.1} | {:.1}",
        swarm.n,
        leaders.label(),
        sc.scale,
        sc.d_max
    );
    if let Some(d) = diverged {
        println!("{lead} | diverged: {d} |");
        return;
    }
    let r = build_report(&swarm, plan, "in-process", &sim.outcomes(), None, None, 0.0);
    let f = formed.finish(
        plan.steps as u64,
        r.final_leader_error.max(r.final_follower_error),
        true,
    );
    let d_max = r
        .agents
        .iter()
        .filter_map(|a| a.adaptive.d)
        .fold(0.0, f64::max);
    let t_eps = f
        .t_eps_s
        .map_or("not formed".to_owned(), |t| format!("{t:.1}"));
    println!(
        "{lead} | {d_max:.1} | {t_eps} | {:.1e} | {:.1} | {design_s:.2} | {sim_s:.1} |",
        f.final_error / f.diameter,
        r.total_events() as f64 / swarm.n as f64 / DURATION
    );
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10, 30, 100, 300, 1000]
    } else {
        sizes
    };
    println!(
        "nominal, {DURATION} s at dt = 0.01, in process; t_ε: every agent within 1e-2 of \
         the diameter from then on\n"
    );
    println!(
        "| formation | n | leaders | λ_min(Ω_ff) | cond(Ω_ff) | cond, local method | scale s | \
         max dᵢ est. | max dᵢ | t_ε (s) | error / diameter | events/agent/s | design s | \
         simulate s |"
    );
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for &n in &sizes {
        for leaders in [Leaders::Hull3, Leaders::Spread(0.05), Leaders::Spread(0.1)] {
            if leaders.count(n) >= n {
                continue;
            }
            row("generated", &generated(n, leaders), leaders);
            row("lattice", &not_generated(n, leaders), leaders);
        }
    }
}
