//! Resident memory over a chaos run: the coordinator's and every live agent
//! incarnation's VmRSS, sampled every [`SAMPLE_EVERY`], summarised per series for
//! `chaos.json`, and judged flat or growing.
//!
//! Why this exists: a start-and-end comparison cannot tell a warm-up from a leak, and
//! a leak in an agent is invisible from the coordinator's own figures. The criterion
//! ([`judge`]) is a pure function of a series so that it is unit-tested on synthetic
//! series, including ones that must fail:
//!
//! - the first [`SERIES_WARMUP`] of each series (process start, session, first
//!   allocations) is not judged;
//! - with at least [`MIN_JUDGED`] samples left, they are cut in thirds and the
//!   median of the last third may exceed the median of the second third by at most
//!   [`FLAT_FRACTION`] of the latter + a slack ([`AGENT_SLACK_KIB`],
//!   [`COORDINATOR_SLACK_KIB`]) + what the run legitimately keeps (the coordinator:
//!   16 bytes per sample counted over a third of the run);
//! - medians, not single samples: one allocator spike or a page-out does not fail a
//!   run, a sustained growth does; thirds, not the first sample: a 30 s run still
//!   has ten seconds between the two medians.

use std::time::{Duration, Instant};

use serde::Serialize;

use super::os;

/// How often every process is sampled.
pub const SAMPLE_EVERY: Duration = Duration::from_millis(500);
/// The start of every series that is not judged (nor counted in the peak).
pub const SERIES_WARMUP: Duration = Duration::from_secs(3);
/// Samples after the warm-up below which a series is recorded but not judged.
pub const MIN_JUDGED: usize = 12;
/// Growth allowed between the second and the last third's medians, as a fraction of
/// the former.
pub const FLAT_FRACTION: f64 = 0.10;
/// Growth allowed on top of the fraction for an agent, KiB.
pub const AGENT_SLACK_KIB: u64 = 4 * 1024;
/// Growth allowed on top of the fraction for the coordinator, KiB.
pub const COORDINATOR_SLACK_KIB: u64 = 16 * 1024;

/// One process's samples: (seconds since the run's instants started, KiB).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub pid: u32,
    pub points: Vec<(f64, u64)>,
}

/// What a series showed, as `chaos.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesSummary {
    pub pid: u32,
    pub samples: usize,
    /// The first and last sample's time, s.
    pub from_s: f64,
    pub to_s: f64,
    pub first_kib: u64,
    pub last_kib: u64,
    /// The largest sample after the warm-up (`None`: none after it).
    pub peak_kib: Option<u64>,
    /// Medians of the second and the last third after the warm-up, and the growth
    /// allowed between them (`None`: fewer than [`MIN_JUDGED`] samples, not judged).
    pub second_third_median_kib: Option<u64>,
    pub last_third_median_kib: Option<u64>,
    pub allowed_growth_kib: Option<u64>,
    /// Whether it stayed flat (`None`: not judged).
    pub flat: Option<bool>,
}

/// Every incarnation's series of one agent, in order.
#[derive(Debug, Clone, Serialize)]
pub struct AgentMemory {
    pub id: usize,
    pub lives: Vec<SeriesSummary>,
}

/// `chaos.json`'s `memory.series`: the sampling, the criterion's constants, and
/// every series' summary.
#[derive(Debug, Clone, Serialize)]
pub struct MemorySeries {
    pub every_ms: u64,
    pub warmup_s: f64,
    pub fraction: f64,
    pub agent_slack_kib: u64,
    pub coordinator_slack_kib: u64,
    pub coordinator: Option<SeriesSummary>,
    pub agents: Vec<AgentMemory>,
}

/// The median of `xs` (the upper one of an even count), sorting a copy.
fn median(xs: &[u64]) -> Option<u64> {
    let mut v = xs.to_vec();
    v.sort_unstable();
    v.get(v.len() / 2).copied()
}

/// Summarises `s` and judges it: growth allowed = `fraction` × the second third's
/// median + `slack_kib` + `extra_kib`.
pub fn judge(
    s: &Series,
    warmup: Duration,
    fraction: f64,
    slack_kib: u64,
    extra_kib: u64,
) -> Option<SeriesSummary> {
    let (&(from_s, first_kib), &(to_s, last_kib)) = (s.points.first()?, s.points.last()?);
    let after: Vec<u64> = s
        .points
        .iter()
        .filter(|(t, _)| *t - from_s >= warmup.as_secs_f64())
        .map(|&(_, kib)| kib)
        .collect();
    let mut out = SeriesSummary {
        pid: s.pid,
        samples: s.points.len(),
        from_s,
        to_s,
        first_kib,
        last_kib,
        peak_kib: after.iter().copied().max(),
        second_third_median_kib: None,
        last_third_median_kib: None,
        allowed_growth_kib: None,
        flat: None,
    };
    if after.len() >= MIN_JUDGED {
        let third = after.len() / 3;
        let second = median(&after[third..2 * third])?;
        let last = median(&after[after.len() - third..])?;
        let allowed = (fraction * second as f64).round() as u64 + slack_kib + extra_kib;
        out.second_third_median_kib = Some(second);
        out.last_third_median_kib = Some(last);
        out.allowed_growth_kib = Some(allowed);
        out.flat = Some(last.saturating_sub(second) <= allowed);
    }
    Some(out)
}

/// The series being sampled during a run.
#[derive(Debug)]
pub struct Sampler {
    coordinator: Series,
    /// Index id − 1: the series of each incarnation, in order.
    agents: Vec<Vec<Series>>,
}

impl Default for Sampler {
    fn default() -> Sampler {
        Sampler::new()
    }
}

impl Sampler {
    /// The coordinator's last sample while the run went on (KiB), if any.
    pub fn coordinator_last_kib(&self) -> Option<u64> {
        self.coordinator.points.last().map(|&(_, kib)| kib)
    }

    pub fn new() -> Sampler {
        Sampler {
            coordinator: Series {
                pid: std::process::id(),
                points: Vec::new(),
            },
            agents: Vec::new(),
        }
    }

    /// Samples the coordinator and every agent of `pids` (index id − 1; a pid that
    /// is gone or a zombie is skipped) at `now`, once the instants started (`t0`).
    pub fn sample(&mut self, t0: Option<Instant>, pids: &[u32], now: Instant) {
        let Some(t0) = t0 else { return };
        let t = now.saturating_duration_since(t0).as_secs_f64();
        if let Some(kib) = os::rss_kib() {
            self.coordinator.points.push((t, kib));
        }
        if self.agents.len() < pids.len() {
            self.agents.resize_with(pids.len(), Vec::new);
        }
        for (lives, &pid) in self.agents.iter_mut().zip(pids) {
            let Some(kib) = os::rss_kib_of(pid) else {
                continue;
            };
            match lives.last_mut() {
                Some(s) if s.pid == pid => s.points.push((t, kib)),
                _ => lives.push(Series {
                    pid,
                    points: vec![(t, kib)],
                }),
            }
        }
    }

    /// Every series summarised and judged; `coordinator_extra_kib`: what the
    /// coordinator legitimately keeps over a third of the run.
    pub fn summary(&self, coordinator_extra_kib: u64) -> MemorySeries {
        MemorySeries {
            every_ms: SAMPLE_EVERY.as_millis() as u64,
            warmup_s: SERIES_WARMUP.as_secs_f64(),
            fraction: FLAT_FRACTION,
            agent_slack_kib: AGENT_SLACK_KIB,
            coordinator_slack_kib: COORDINATOR_SLACK_KIB,
            coordinator: judge(
                &self.coordinator,
                SERIES_WARMUP,
                FLAT_FRACTION,
                COORDINATOR_SLACK_KIB,
                coordinator_extra_kib,
            ),
            agents: self
                .agents
                .iter()
                .enumerate()
                .map(|(i, lives)| AgentMemory {
                    id: i + 1,
                    lives: lives
                        .iter()
                        .filter_map(|s| judge(s, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0))
                        .collect(),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples every 0.5 s for `secs`, of `f(t)` KiB.
    fn series(secs: f64, f: impl Fn(f64) -> f64) -> Series {
        let n = (secs / 0.5) as usize;
        Series {
            pid: 1,
            points: (0..n)
                .map(|i| {
                    let t = i as f64 * 0.5;
                    (t, f(t).round() as u64)
                })
                .collect(),
        }
    }

    fn flat(s: &Series) -> Option<bool> {
        judge(s, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0)
            .unwrap()
            .flat
    }

    #[test]
    fn flat_noisy_and_warming_up_series_pass() {
        // 20 MiB ± 1 MiB of noise (a deterministic saw), 30 s.
        let noisy = series(30.0, |t| 20_480.0 + 1024.0 * ((t * 7.3).sin()));
        assert_eq!(flat(&noisy), Some(true));
        // Doubling within the warm-up, then flat.
        let warm = series(30.0, |t| if t < 2.0 { 8_000.0 } else { 20_000.0 });
        assert_eq!(flat(&warm), Some(true));
        // One spike of +50 MiB in the last third: a median does not see it.
        let mut spike = series(30.0, |_| 20_000.0);
        let i = spike.points.len() - 3;
        spike.points[i].1 += 50 * 1024;
        assert_eq!(flat(&spike), Some(true));
        let s = judge(&spike, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0).unwrap();
        assert_eq!(s.peak_kib, Some(20_000 + 50 * 1024));
        assert_eq!((s.first_kib, s.last_kib), (20_000, 20_000));
    }

    #[test]
    fn sustained_growth_fails() {
        // A leak of 1 MiB/s from a 20 MiB agent: the thirds' medians ~9 MiB apart.
        let leak = series(30.0, |t| 20_480.0 + 1024.0 * t);
        let s = judge(&leak, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0).unwrap();
        assert_eq!(s.flat, Some(false), "{s:?}");
        assert!(s.last_third_median_kib > s.second_third_median_kib);
        // The same leak, 4× slower over a 4× longer run, fails too.
        let slow = series(120.0, |t| 20_480.0 + 256.0 * t);
        assert_eq!(flat(&slow), Some(false));
        // A step up in the last third (a buffer that never comes back) fails.
        let step = series(30.0, |t| if t < 22.0 { 20_000.0 } else { 30_000.0 });
        assert_eq!(flat(&step), Some(false));
        // What the coordinator may keep is added to its allowance.
        let keep = judge(&leak, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 16_384).unwrap();
        assert_eq!(keep.flat, Some(true));
    }

    #[test]
    fn short_series_are_recorded_not_judged() {
        let short = series(8.0, |t| 1000.0 * t);
        let s = judge(&short, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0).unwrap();
        assert_eq!(s.flat, None);
        assert_eq!(s.samples, 16);
        assert!(s.peak_kib.is_some());
        let empty = Series {
            pid: 1,
            points: Vec::new(),
        };
        assert!(judge(&empty, SERIES_WARMUP, FLAT_FRACTION, AGENT_SLACK_KIB, 0).is_none());
    }

    #[test]
    fn the_sampler_starts_a_series_per_incarnation() {
        let mut s = Sampler::new();
        let t0 = Instant::now();
        let me = std::process::id();
        s.sample(None, &[me], t0);
        assert!(s.coordinator.points.is_empty(), "nothing before the start");
        s.sample(Some(t0), &[me, u32::MAX], t0);
        s.sample(Some(t0), &[me, u32::MAX], t0 + SAMPLE_EVERY);
        assert_eq!(s.coordinator.points.len(), 2);
        assert_eq!(s.agents[0].len(), 1);
        assert_eq!(s.agents[0][0].points.len(), 2);
        assert!(
            s.agents[1].is_empty(),
            "a pid that does not exist is skipped"
        );
        let m = s.summary(0);
        assert_eq!(m.agents.len(), 2);
        assert_eq!(m.agents[0].lives[0].pid, me);
    }
}
