//! More rounds of the real-time CPU comparison: plain UDP, bare Zenoh clients and
//! the swarm, run again in alternating order, with the medians and the median of the
//! per-round ratios printed. `AFFINE_SCALE_ROUNDS=R` sets how many rounds in all. The
//! default is 3 up to 100 agents and 1 above, where one round takes minutes.
//!
//! Why: on this shared machine one run of each is not enough to judge a ratio. The
//! UDP floor's own CPU per tick moved from 20 to 31 µs between four benchmark runs in
//! one afternoon, so a single run's "swarm ÷ UDP" spread from 1.7× to 2.5×
//! (BENCHMARKS.md). Rounds measured back to back, in alternating order, share the
//! machine's drift, and the median of their ratios is the figure to quote.

use crate::support::median;

/// CPU per tick, µs, of one round's three runs.
#[derive(Debug, Clone, Copy)]
pub struct Round {
    pub udp_us: f64,
    pub bare_us: f64,
    pub swarm_us: f64,
}

/// How many rounds in all at `n` agents.
pub fn rounds(n: usize) -> usize {
    match std::env::var("AFFINE_SCALE_ROUNDS") {
        Ok(v) => v.trim().parse().unwrap_or_else(|_| {
            eprintln!("AFFINE_SCALE_ROUNDS={v}: not a count of rounds; using 1");
            1
        }),
        Err(_) if n <= 100 => 3,
        Err(_) => 1,
    }
}

/// Runs `one(round)` for rounds 1.. (round 0 is `first`, already measured) and
/// prints every round and the medians. `one` decides the order of its three runs
/// by the round's parity. A round that fails is said and left out.
pub fn compare(
    n: usize,
    first: Round,
    total: usize,
    mut one: impl FnMut(usize) -> Result<Round, String>,
) {
    if total < 2 {
        return;
    }
    let mut all = vec![first];
    for round in 1..total {
        match one(round) {
            Ok(r) => all.push(r),
            Err(e) => println!("    round {}: the run failed: {e}", round + 1),
        }
    }
    let runs: Vec<String> = all
        .iter()
        .map(|r| {
            format!(
                "{:.1} / {:.1} / {:.1} µs ({:.1}×)",
                r.udp_us,
                r.bare_us,
                r.swarm_us,
                r.swarm_us / r.udp_us
            )
        })
        .collect();
    let col = |f: fn(&Round) -> f64| median(&mut all.iter().map(f).collect::<Vec<_>>());
    println!(
        "  real-time CPU per tick over {} alternating rounds at {n} agents (UDP / bare Zenoh / swarm, \
         swarm ÷ UDP): {}",
        all.len(),
        runs.join("; ")
    );
    println!(
        "  medians: plain UDP {:.1} µs, bare Zenoh {:.1} µs, swarm {:.1} µs; median ratio swarm ÷ UDP {:.2}×, \
         bare Zenoh ÷ UDP {:.2}×",
        col(|r| r.udp_us),
        col(|r| r.bare_us),
        col(|r| r.swarm_us),
        col(|r| r.swarm_us / r.udp_us),
        col(|r| r.bare_us / r.udp_us)
    );
}
