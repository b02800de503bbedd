//! What the paper's scheme does under an imperfect network: Case 1 and Case 2
//! (nominal row) with loss 0, 1 %, 5 %, 20 % and delays of 0, 2, 10 instants, medians
//! over seeds of the channel model of the final errors and the event counts.
//! `cargo bench -p report --bench network` prints the Markdown tables of the README.
//! The same run over processes: `coordinator run CONFIG --scenario nominal --loss P
//! --delay D --net-seed S` gives the same numbers (lockstep equals simulate).

use std::path::PathBuf;

use design::config::{NetworkOverrides, Swarm};
use report::build_report;

const LOSSES: [f64; 4] = [0.0, 0.01, 0.05, 0.2];
const DELAYS: [u32; 3] = [0, 2, 10];
const SEEDS: u64 = 7;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// (leader error, follower error, events, initial follower error) of one run.
fn run(swarm: &Swarm, loss: f64, delay: u32, seed: u64) -> (f64, f64, f64, f64) {
    let mut swarm = swarm.clone();
    swarm
        .network
        .override_with(&NetworkOverrides {
            seed: Some(seed),
            loss: Some(loss),
            delay: Some(delay),
            ..NetworkOverrides::default()
        })
        .expect("a valid model");
    let plan = &swarm.plans("nominal").expect("nominal")[0];
    let mut sim = design::reference(&swarm, plan).expect("targets");
    while !sim.done() {
        sim.step().expect("step");
    }
    let r = build_report(&swarm, plan, "in-process", &sim.outcomes(), None, None, 0.0);
    (
        r.final_leader_error,
        r.final_follower_error,
        r.total_events() as f64,
        r.initial_error.follower,
    )
}

fn table(name: &str, path: &str) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let swarm = Swarm::load(&root.join(path)).expect("config");
    println!(
        "\n{name} (`{path}`, nominal, {} instants of {} s; medians over {SEEDS} seeds)\n",
        swarm.steps, swarm.dt
    );
    println!("| loss | delay (instants) | leader err | follower err | events | converged |");
    println!("|---:|---:|---:|---:|---:|:---|");
    for &loss in &LOSSES {
        for &delay in &DELAYS {
            let runs: Vec<_> = (1..=SEEDS).map(|s| run(&swarm, loss, delay, s)).collect();
            let le = median(runs.iter().map(|r| r.0).collect());
            let fe = median(runs.iter().map(|r| r.1).collect());
            let ev = median(runs.iter().map(|r| r.2).collect());
            let initial = runs[0].3;
            // Converged: the worst follower within 1 % of the initial error.
            let worst = runs.iter().map(|r| r.1).fold(0.0, f64::max);
            let verdict = if !worst.is_finite() || worst > initial {
                "no: diverges".to_owned()
            } else if worst < 0.01 * initial {
                "yes".to_owned()
            } else {
                format!("no: worst seed {worst:.1e}")
            };
            println!(
                "| {:.0} % | {delay} | {le:.1e} | {fe:.1e} | {ev:.0} | {verdict} |",
                100.0 * loss
            );
        }
    }
}

fn main() {
    table("Case 1", "configs/case1-state.toml");
    table("Case 2", "configs/case2-output.toml");
}
