//! Loss bursts of a chaos run and the `channel` check: the planned bursts as
//! instant ranges in the channel model (before any slice is encoded, so the agents
//! and the in-process reference apply the very same fates), what each burst lost,
//! and whether the agents' lost counts match what the model says of the samples
//! counted on the wire.
//!
//! Why this exists: a burst is not a signal to a process — nothing "detects" it —
//! so what a loss fault must show is that it happened as planned and nothing else
//! was lost: the counts stay exact (`counts`) and every link's lost count is the
//! model's. The bounds of the latter, per link into agent `to` from `from`, over the
//! instants `k` of `from`'s events counted on the wire: at least those lost with
//! `r ≤ k ≤ steps − 2` (`r`: where `to`'s last incarnation resumed, 0 if never
//! restarted; the last instant's samples may arrive after `to`'s last tick), at most
//! those lost at any `k` (a replacement also judges samples from before its resume
//! point, then finds them superseded).

use control::channel::{fate, Fate};
use design::config::Swarm;
use report::Report;
use wire::link::Burst;

use super::record::{BurstRecord, Check, FaultRecord};
use super::schedule::Planned;
use super::spec::FaultKind;

/// The bursts of `planned` as instant ranges of the run's period (s per instant),
/// in plan order (one per loss fault).
pub fn bursts(planned: &[Planned], period_s: f64) -> Vec<Burst> {
    planned
        .iter()
        .filter_map(|p| {
            let (len, loss) = p.burst?;
            let from_instant = (p.at.as_secs_f64() / period_s).round() as u64;
            let to_instant = ((p.at + len).as_secs_f64() / period_s).round() as u64;
            Some(Burst {
                from_instant,
                to_instant: to_instant.max(from_instant + 1),
                loss,
            })
        })
        .collect()
}

/// Fills the loss faults' records: in the model from the start, so injected (at the
/// burst's first instant) and over (after its last) as planned; nothing detects it.
pub fn file_bursts(faults: &mut [FaultRecord], bursts: &[Burst], period_s: f64) {
    let records = faults.iter_mut().filter(|f| f.kind == FaultKind::Loss);
    for (f, b) in records.zip(bursts) {
        f.injected_s = Some(b.from_instant as f64 * period_s);
        f.back_s = Some(b.to_instant as f64 * period_s);
        f.burst = Some(BurstRecord {
            from_instant: b.from_instant,
            to_instant: b.to_instant,
            loss: b.loss,
            samples: None,
            lost: None,
            lost_by_burst: None,
        });
    }
}

/// Whether the sample `from` broadcast at `k` is lost on its way to `to` (0-based).
fn lost(swarm: &Swarm, bursts: &[Burst], from: usize, to: usize, k: u64) -> bool {
    let net = &swarm.network;
    let model = net.model(from, to);
    fate(&model, bursts, net.seed, to as u32 + 1, from as u32 + 1, k) == Fate::Lost
}

/// Counts, over the events counted on the wire, the samples each burst concerned
/// (events × receivers) and lost — in all, and those only the burst lost.
pub fn count_bursts(faults: &mut [FaultRecord], swarm: &Swarm, wire_events: &[Vec<u64>]) {
    let net = &swarm.network;
    for f in faults.iter_mut().filter(|f| f.kind == FaultKind::Loss) {
        let Some(b) = f.burst.as_mut() else { continue };
        let one = [Burst {
            from_instant: b.from_instant,
            to_instant: b.to_instant,
            loss: b.loss,
        }];
        let (mut samples, mut lost_all, mut by_burst) = (0u64, 0u64, 0u64);
        for to in 0..swarm.n {
            for nb in &swarm.neighbours[to] {
                let Some(ev) = wire_events.get(nb.index) else {
                    continue;
                };
                for &k in ev.iter().filter(|&&k| one[0].contains(k)) {
                    samples += 1;
                    if lost(swarm, &net.bursts, nb.index, to, k) {
                        lost_all += 1;
                        if !lost(swarm, &[], nb.index, to, k) {
                            by_burst += 1;
                        }
                    }
                }
            }
        }
        b.samples = Some(samples);
        b.lost = Some(lost_all);
        b.lost_by_burst = Some(by_burst);
    }
}

/// The `channel` check (see the module's doc).
pub fn check(
    swarm: &Swarm,
    steps: u64,
    report: Option<&Report>,
    wire_events: Option<&[Vec<u64>]>,
    resumed_from: &[u64],
) -> Check {
    let mk = |problems: Vec<String>, ok: String| Check {
        name: "channel",
        ok: problems.is_empty(),
        detail: if problems.is_empty() {
            ok
        } else {
            problems.join("; ")
        },
    };
    if swarm.network.is_perfect() {
        return mk(Vec::new(), "a perfect channel: nothing to lose".to_owned());
    }
    let (Some(report), Some(ev)) = (report, wire_events) else {
        return mk(vec!["no report or events.csv".to_owned()], String::new());
    };
    let bursts = &swarm.network.bursts;
    let mut problems = Vec::new();
    let (mut dropped, mut links) = (0u64, 0usize);
    for a in &report.agents {
        let to = a.id - 1;
        let Some(net) = &a.network else {
            problems.push(format!("agent {}: no network figures", a.id));
            continue;
        };
        let r = resumed_from.get(to).copied().unwrap_or(0);
        for l in &net.links {
            let from = l.from as usize - 1;
            let Some(sent) = ev.get(from) else { continue };
            let lost_at: Vec<u64> = sent
                .iter()
                .copied()
                .filter(|&k| lost(swarm, bursts, from, to, k))
                .collect();
            let low = lost_at
                .iter()
                .filter(|&&k| k >= r && k + 2 <= steps)
                .count() as u64;
            let high = lost_at.len() as u64;
            links += 1;
            dropped += l.dropped;
            if !(low..=high).contains(&l.dropped) {
                problems.push(format!(
                    "agent {} lost {} samples from agent {}, the model {low}..={high}",
                    a.id, l.dropped, l.from
                ));
            }
        }
    }
    mk(
        problems,
        format!(
            "{dropped} samples lost on {links} links, each link's count the model's for the \
             samples on the wire ({} bursts)",
            bursts.len()
        ),
    )
}

#[cfg(test)]
mod tests {
    use std::path::Path;
    use std::time::Duration;

    use super::*;

    /// Case 1 over 400 instants with a burst of p = 1 from 1 s to 2 s, in simulate:
    /// the burst loses every sample inside it, simulate's own counts pass the check,
    /// a link that lost more or fewer than the model says fails it.
    #[test]
    fn the_models_counts_pass_and_others_fail() {
        let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/case1-state.toml");
        let (mut swarm, plans) =
            crate::scenario::load(&cfg, "nominal", None, &Default::default()).unwrap();
        let mut plan = plans[0].clone();
        plan.steps = 400;
        let planned = [Planned {
            kind: FaultKind::Loss,
            at: Duration::from_secs(1),
            stop_for: None,
            burst: Some((Duration::from_secs(1), 1.0)),
            down_for: None,
        }];
        let b = bursts(&planned, swarm.dt);
        let one = (1.0 / swarm.dt).round() as u64;
        assert_eq!((b[0].from_instant, b[0].to_instant), (one, 2 * one));
        swarm.network.bursts = b.clone();
        let sim = crate::in_process::simulate_plan(&swarm, &plan).unwrap();
        let mut faults = vec![FaultRecord::planned(FaultKind::Loss, 1.0, None)];
        file_bursts(&mut faults, &b, swarm.dt);
        count_bursts(&mut faults, &swarm, &sim.events);
        let r = faults[0].burst.as_ref().unwrap();
        assert!(r.samples.unwrap() > 0);
        assert_eq!(r.lost, r.samples, "p = 1 loses every sample");
        assert_eq!(
            r.lost_by_burst, r.lost,
            "a perfect channel loses nothing else"
        );
        let fresh = vec![0; swarm.n];
        let steps = plan.steps as u64;
        let c = check(&swarm, steps, Some(&sim.report), Some(&sim.events), &fresh);
        assert!(c.ok, "{}", c.detail);
        for wrong in [0, 10_000] {
            let mut rep = sim.report.clone();
            let a = rep
                .agents
                .iter_mut()
                .find(|a| a.network.as_ref().is_some_and(|n| n.dropped > 0))
                .unwrap();
            a.network
                .as_mut()
                .unwrap()
                .links
                .iter_mut()
                .for_each(|l| l.dropped = wrong);
            let c = check(&swarm, steps, Some(&rep), Some(&sim.events), &fresh);
            assert!(!c.ok && c.detail.contains("the model"), "{}", c.detail);
        }
    }
}
