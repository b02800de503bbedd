//! The channel model against what it promises: reproducible fates, the loss rate and
//! delay range asked for, loss bursts that change the fates inside them only,
//! newest-wins holding and exact counts.

use nalgebra::DVector;

use super::*;

fn lossy(loss: f64, delay: u32, jitter: u32) -> LinkModel {
    LinkModel {
        loss,
        delay,
        jitter,
        ..LinkModel::PERFECT
    }
}

fn sample(x: f64) -> Sample {
    Sample {
        state: DVector::from_element(2, x),
        comp: DVector::from_element(1, x),
    }
}

use crate::law::Sample;
use wire::link::{
    Burst, BurstError, LinkModel, ModelError, NetSlice, NetSliceError, MAX_DELAY_INSTANTS,
};

#[test]
fn fates_are_a_function_of_seed_link_and_instant() {
    let m = lossy(0.3, 2, 3);
    for k in 0..200 {
        assert_eq!(fate(&m, &[], 7, 2, 5, k), fate(&m, &[], 7, 2, 5, k));
    }
    let differ = (0..200)
        .filter(|&k| fate(&m, &[], 7, 2, 5, k) != fate(&m, &[], 8, 2, 5, k))
        .count();
    assert!(
        differ > 50,
        "another seed changes the fates ({differ} of 200)"
    );
    let reversed = (0..200)
        .filter(|&k| fate(&m, &[], 7, 2, 5, k) != fate(&m, &[], 7, 5, 2, k))
        .count();
    assert!(
        reversed > 50,
        "the two directions of a link are independent"
    );
}

#[test]
fn loss_rate_and_delay_range_are_as_asked() {
    let m = lossy(0.2, 2, 3);
    let n = 100_000u64;
    let mut lost = 0u64;
    let mut seen = [0u64; 4];
    for k in 0..n {
        match fate(&m, &[], 1, 1, 2, k) {
            Fate::Lost => lost += 1,
            Fate::Delivered { instants, ns } => {
                assert!((2..=5).contains(&instants), "{instants}");
                assert_eq!(ns, 0);
                seen[(instants - 2) as usize] += 1;
            }
        }
    }
    let rate = lost as f64 / n as f64;
    // Binomial standard deviation √(0.2·0.8/10⁵) ≈ 0.0013: 5σ.
    assert!((rate - 0.2).abs() < 0.0065, "loss rate {rate}");
    let kept = n - lost;
    for (j, &c) in seen.iter().enumerate() {
        let share = c as f64 / kept as f64;
        assert!((share - 0.25).abs() < 0.01, "jitter {j}: {share}");
    }
    let ms = LinkModel {
        delay_ms: 20.0,
        jitter_ms: 5.0,
        ..LinkModel::PERFECT
    };
    for k in 0..1000 {
        let Fate::Delivered { ns, instants } = fate(&ms, &[], 3, 1, 2, k) else {
            panic!("nothing is lost at loss 0");
        };
        assert_eq!(instants, 0);
        assert!((20_000_000..25_000_000).contains(&ns), "{ns}");
    }
}

#[test]
fn a_perfect_link_delivers_at_once_and_loss_one_loses_everything() {
    for k in 0..100 {
        assert_eq!(
            fate(&LinkModel::PERFECT, &[], 1, 1, 2, k),
            Fate::Delivered { instants: 0, ns: 0 }
        );
        assert_eq!(fate(&lossy(1.0, 0, 0), &[], 1, 1, 2, k), Fate::Lost);
    }
}

#[test]
fn models_out_of_range_are_rejected() {
    assert_eq!(lossy(1.5, 0, 0).check(), Err(ModelError::Loss(1.5)));
    assert!(lossy(f64::NAN, 0, 0).check().is_err());
    assert!(lossy(0.0, MAX_DELAY_INSTANTS, 1).check().is_err());
    let m = LinkModel {
        jitter_ms: -1.0,
        ..LinkModel::PERFECT
    };
    assert!(matches!(
        m.check(),
        Err(ModelError::Ms {
            field: "jitter_ms",
            ..
        })
    ));
    let net = NetSlice::perfect(2);
    assert!(net.check(2).is_ok());
    assert!(matches!(net.check(3), Err(NetSliceError::Count { .. })));
}

#[test]
fn delayed_samples_arrive_later_and_never_step_back() {
    // Delay 2 with jitter 3: samples of consecutive instants may swap.
    let net = NetSlice {
        seed: 11,
        links: vec![lossy(0.0, 2, 3)],
        bursts: Vec::new(),
    };
    let mut inb = Inbound::new(1, &[2], &net);
    inb.note_held(0, (0, false));
    let mut held: Vec<f64> = Vec::new();
    let mut out = Vec::new();
    for k in 1..200u64 {
        assert!(inb.offer(0, k, sample(k as f64), k, false).is_none());
        out.clear();
        inb.due(k, &mut out);
        held.extend(out.iter().map(|(_, s)| s.state[0]));
    }
    assert!(
        held.windows(2).all(|w| w[0] < w[1]),
        "the hold never goes back"
    );
    let st = inb.stats()[0];
    assert_eq!(st.from, 2);
    assert_eq!(st.delayed, 199);
    assert_eq!(st.delivered + st.superseded + st.in_flight, 199);
    assert_eq!(st.delivered as usize, held.len());
    assert!(st.superseded > 0, "jitter 3 reorders some samples");
    assert!(st.in_flight <= 5);
}

#[test]
fn real_time_delays_count_in_ns() {
    let net = NetSlice {
        seed: 1,
        links: vec![LinkModel {
            delay_ms: 10.0,
            ..LinkModel::PERFECT
        }],
        bursts: Vec::new(),
    };
    let mut inb = Inbound::new(1, &[2], &net);
    assert!(inb.offer(0, 1, sample(1.0), 1_000, true).is_none());
    let mut out = Vec::new();
    inb.due(1_000 + 9_999_999, &mut out);
    assert!(out.is_empty());
    inb.due(1_000 + 10_000_000, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(inb.stats()[0].delivered, 1);
}

fn burst(from_instant: u64, to_instant: u64, loss: f64) -> Burst {
    Burst {
        from_instant,
        to_instant,
        loss,
    }
}

#[test]
fn a_burst_of_one_loses_every_sample_inside_and_changes_nothing_outside() {
    let bursts = [burst(100, 150, 1.0)];
    for m in [LinkModel::PERFECT, lossy(0.2, 2, 3)] {
        for k in 0..300 {
            let with = fate(&m, &bursts, 9, 3, 4, k);
            if (100..150).contains(&k) {
                assert_eq!(with, Fate::Lost, "instant {k} inside the burst");
            } else {
                assert_eq!(with, fate(&m, &[], 9, 3, 4, k), "instant {k} outside");
            }
        }
    }
}

#[test]
fn burst_fates_are_seeded_and_lose_the_share_asked_for() {
    let bursts = [burst(0, 100_000, 0.4), burst(50_000, 60_000, 0.1)];
    let m = lossy(0.1, 0, 0);
    let mut lost = 0u64;
    for k in 0..100_000u64 {
        let f = fate(&m, &bursts, 5, 1, 2, k);
        assert_eq!(f, fate(&m, &bursts, 5, 1, 2, k), "deterministic");
        // A sample the link loses on its own stays lost in a burst.
        if fate(&m, &[], 5, 1, 2, k) == Fate::Lost {
            assert_eq!(f, Fate::Lost);
        }
        lost += (f == Fate::Lost) as u64;
    }
    // 1 − 0.9·0.6 = 0.46 (the overlapping burst of 0.1 is below 0.4: the larger
    // applies); σ ≈ 0.0016, 5σ.
    let rate = lost as f64 / 1e5;
    assert!((rate - 0.46).abs() < 0.008, "loss rate {rate}");
    let other_seed = (0..1000)
        .filter(|&k| fate(&m, &bursts, 5, 1, 2, k) != fate(&m, &bursts, 6, 1, 2, k))
        .count();
    assert!(other_seed > 200, "another seed, other fates ({other_seed})");
}

#[test]
fn bursts_reach_the_inbound_links_and_bad_ones_are_rejected() {
    let net = NetSlice {
        seed: 3,
        links: vec![LinkModel::PERFECT],
        bursts: vec![burst(10, 20, 1.0)],
    };
    assert!(net.check(1).is_ok());
    let mut inb = Inbound::new(1, &[2], &net);
    let held = (1..30u64)
        .filter(|&k| inb.offer(0, k, sample(k as f64), k, false).is_some())
        .count();
    assert_eq!(held, 19);
    let st = inb.stats()[0];
    assert_eq!((st.delivered, st.dropped), (19, 10));
    let bad = NetSlice {
        bursts: vec![burst(0, 5, 0.5), burst(7, 7, 0.5)],
        ..net.clone()
    };
    assert!(matches!(
        bad.check(1),
        Err(NetSliceError::Burst {
            pos: 1,
            source: BurstError::Empty { from: 7, to: 7 }
        })
    ));
    let e = NetSlice {
        bursts: vec![burst(0, 5, 1.5)],
        ..net
    }
    .check(1)
    .unwrap_err()
    .to_string();
    assert!(e.contains("burst #0") && e.contains("1.5"), "{e}");
}
