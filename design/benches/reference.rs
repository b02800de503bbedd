//! Speed of the in-process reference run, in agent-steps per second: Case 1 of the
//! paper (10 agents) and a generated 100-agent formation, side by side in one run.
//! `cargo bench -p design --bench reference`. Prints medians over repeated runs.

use std::path::PathBuf;
use std::time::Instant;

use design::config::Swarm;

fn agent_steps_per_s(swarm: &Swarm, repeats: usize) -> (f64, f64, f64) {
    let plan = &swarm.plans("nominal").expect("a nominal scenario")[0];
    let mut rates = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let start = Instant::now();
        let mut sim = design::reference(swarm, plan).expect("targets");
        while !sim.done() {
            sim.step().expect("step");
        }
        std::hint::black_box(sim.events(0));
        let secs = start.elapsed().as_secs_f64();
        rates.push((swarm.n * plan.steps) as f64 / secs);
    }
    rates.sort_by(f64::total_cmp);
    (rates[rates.len() / 2], rates[0], rates[rates.len() - 1])
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let case1 = Swarm::load(&root.join("configs/case1-state.toml")).expect("case 1");
    let case2 = Swarm::load(&root.join("configs/case2-output.toml")).expect("case 2");
    let t = Instant::now();
    let text = design::generate::generic_swarm_toml(100, 1).expect("generated formation");
    let gen_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let big = Swarm::from_toml(&text, "generic-100").expect("100 agents");
    let load_s = t.elapsed().as_secs_f64();
    println!("generated the 100-agent formation and its stress in {gen_s:.2} s; validating it took {load_s:.3} s");
    println!(
        "{:<28} {:>8} {:>16} {:>16} {:>16}",
        "swarm", "agents", "median agent-steps/s", "min", "max"
    );
    for (name, swarm, reps) in [
        ("case 1 (state, nominal)", &case1, 21),
        ("case 2 (output, nominal)", &case2, 11),
        ("generic-100 (state)", &big, 7),
    ] {
        let (med, lo, hi) = agent_steps_per_s(swarm, reps);
        println!(
            "{name:<28} {:>8} {med:>16.3e} {lo:>16.3e} {hi:>16.3e}",
            swarm.n
        );
    }
}
