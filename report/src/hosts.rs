//! Sample latency per host pair, for a swarm spread over several hosts
//! (`run --hosts`): every agent reports the publish-to-receive latencies of each
//! neighbour's samples (an even spread of them, `wire::SenderLatency`), and this
//! groups them by (sender's host, receiver's host). One-way figures: across real
//! machines they include the clocks' offset.

use serde::{Deserialize, Serialize};

use wire::SenderLatency;

/// The samples that went from agents on one host to agents on another (or the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostPairLatency {
    pub from_host: String,
    pub to_host: String,
    /// Samples received over this pair.
    pub samples: u64,
    /// Of which the percentiles are taken (an even spread per link).
    pub kept: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

/// Groups every agent's per-neighbour latencies by host pair; `host_of[i]` is agent
/// i + 1's host, `from[i]` what agent i + 1 received. Pairs sorted by name.
pub fn host_pair_latency(host_of: &[String], from: &[&[SenderLatency]]) -> Vec<HostPairLatency> {
    let mut pairs: std::collections::BTreeMap<(&str, &str), (u64, Vec<u32>)> =
        std::collections::BTreeMap::new();
    for (i, links) in from.iter().enumerate() {
        let Some(to) = host_of.get(i) else { continue };
        for l in links.iter() {
            let Some(sender) = host_of.get((l.from as usize).wrapping_sub(1)) else {
                continue;
            };
            let e = pairs.entry((sender, to)).or_default();
            e.0 += l.count;
            e.1.extend_from_slice(&l.us);
        }
    }
    pairs
        .into_iter()
        .filter(|(_, (_, us))| !us.is_empty())
        .map(|((f, t), (samples, mut us))| {
            us.sort_unstable();
            let at = |q: f64| f64::from(control::stats::quantile(&us, q).unwrap_or(0));
            HostPairLatency {
                from_host: f.to_owned(),
                to_host: t.to_owned(),
                samples,
                kept: us.len() as u64,
                p50_us: at(0.5),
                p99_us: at(0.99),
                max_us: at(1.0),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(from: u32, us: &[u32]) -> SenderLatency {
        SenderLatency {
            from,
            count: us.len() as u64 * 2,
            us: us.to_vec(),
        }
    }

    #[test]
    fn groups_by_sender_and_receiver_host() {
        let hosts: Vec<String> = ["a", "b", "a"].iter().map(|s| s.to_string()).collect();
        let l1 = [link(2, &[100, 300]), link(3, &[10])];
        let l2 = [link(1, &[50, 60, 70])];
        let l3 = [link(1, &[20])];
        let pairs = host_pair_latency(&hosts, &[&l1, &l2, &l3]);
        let names: Vec<(&str, &str)> = pairs
            .iter()
            .map(|p| (p.from_host.as_str(), p.to_host.as_str()))
            .collect();
        assert_eq!(names, [("a", "a"), ("a", "b"), ("b", "a")]);
        assert_eq!((pairs[0].kept, pairs[0].samples), (2, 4));
        assert_eq!((pairs[0].p50_us, pairs[0].max_us), (20.0, 20.0));
        assert_eq!((pairs[1].p50_us, pairs[1].p99_us), (60.0, 70.0));
        assert_eq!(pairs[2].max_us, 300.0);
    }
}
