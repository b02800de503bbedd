//! The overload watch on made-up arrivals: a swarm keeping its rate, one falling
//! behind, one hiccup, a backlog at full rate, and the hang check's view of a run behind.

use super::*;

const MS: u64 = 1_000_000;
const START: u64 = 1_000_000 * MS;

/// Feeds `n` agents, each heard every `every` ms of the coordinator's clock from
/// `from` to `to` s, at the instant `k_at(agent, t_ms)` it has reached then.
fn feed(
    w: &mut PaceWatch,
    n: usize,
    every: u64,
    (from, to): (u64, u64),
    k_at: impl Fn(usize, u64) -> u64,
) {
    let mut t = from * 1000;
    while t < to * 1000 {
        for id in 1..=n {
            // Agents spread over the interval.
            let at = t + (id as u64 * every) / n as u64;
            w.observe(id, k_at(id, at), START + at * MS, Some(MS));
        }
        t += every;
    }
}

#[test]
fn a_swarm_that_keeps_its_rate_is_never_flagged() {
    // 100 ticks/s, messages 2 ms after their instant was due.
    let mut w = PaceWatch::new(10, START, 10 * MS, 1000);
    feed(&mut w, 10, 100, (0, 10), |_, t| t.saturating_sub(2) / 10);
    assert!(w.overload().is_none());
    let p = w.finish(START + 10_050 * MS, false, false, Some((1000, 1000)));
    assert!(p.windows.len() >= 5, "{p:?}");
    for win in &p.windows {
        assert!(!win.overloaded, "{win:?}");
        assert!((win.rate_fraction - 1.0).abs() < 0.02, "{win:?}");
        assert_eq!(win.late_share, 0.0);
    }
    assert!(!p.overloaded && p.message.is_none());
}

#[test]
fn a_swarm_at_forty_percent_is_an_overload_after_two_windows() {
    let mut w = PaceWatch::new(10, START, 10 * MS, 100_000);
    // Each agent advances at 40 ticks/s of the 100 asked; its lag grows.
    feed(&mut w, 10, 50, (0, 3), |_, t| t * 40 / 1000);
    assert!(w.overload().is_none(), "one window is not sustained");
    feed(&mut w, 10, 50, (3, 5), |_, t| t * 40 / 1000);
    let o = w.overload().expect("an overload").clone();
    assert!((o.rate - 40.0).abs() < 1.0, "{o:?}");
    assert_eq!(o.seconds, 4.0);
    let m = o.message(false);
    assert!(
        m.starts_with("overloaded: the swarm kept ")
            && m.contains(" ticks/s of the 100 asked (40 %)"),
        "{m}"
    );
    assert!(m.contains("--allow-overload"), "{m}");
    assert!(o.message(true).ends_with("(--allow-overload: carrying on)"));
    let p = w.finish(START + 5_000 * MS, false, true, Some((190, 200)));
    assert!(p.overloaded && p.stopped);
    assert!(p.sustained_rate.is_some_and(|r| (r - 40.0).abs() < 1.0));
    assert!(p.worst_window().is_some_and(|w| w.overloaded));
}

#[test]
fn one_slow_window_caught_up_is_no_overload() {
    let mut w = PaceWatch::new(4, START, 10 * MS, 100_000);
    // On time for 2 s, half speed for 2 s, then catching up at 3× until on time.
    let k = |_: usize, t: u64| match t {
        0..=2000 => t / 10,
        2001..=4000 => 200 + (t - 2000) / 20,
        _ => (300 + (t - 4000) * 3 / 10).min(t / 10),
    };
    feed(&mut w, 4, 50, (0, 12), k);
    assert!(w.overload().is_none());
    let p = w.finish(START + 12_000 * MS, false, false, None);
    assert_eq!(
        p.windows.iter().filter(|w| w.overloaded).count(),
        1,
        "{p:?}"
    );
}

#[test]
fn silence_after_lag_reads_as_lagging() {
    let mut w = PaceWatch::new(4, START, 10 * MS, 100_000);
    // Half speed for 1.5 s, then nothing for a second: the hang check's moment.
    feed(&mut w, 4, 50, (0, 1), |_, t| t / 20);
    let now = START + 2_900 * MS;
    w.tick(now);
    let o = w.lagging(now).expect("lagging");
    assert!(o.rate < 90.0, "{o:?}");
    // A swarm on time is not.
    let mut fine = PaceWatch::new(4, START, 10 * MS, 100_000);
    feed(&mut fine, 4, 50, (0, 1), |_, t| t / 10);
    assert!(fine.lagging(START + 1_100 * MS).is_none());
}

#[test]
fn windows_past_the_end_close_only_with_messages() {
    let mut w = PaceWatch::new(2, START, 10 * MS, 100);
    feed(&mut w, 2, 100, (0, 1), |_, t| (t / 10).min(99));
    // Long after the run's last instant with nothing heard: no empty windows.
    w.tick(START + 60_000 * MS);
    let p = w.finish(START + 60_000 * MS, true, false, None);
    assert!(p.windows.len() <= 1, "{p:?}");
    assert!(!p.overloaded);
}

#[test]
fn the_watch_is_undecided_only_for_the_first_half_window() {
    let mut w = PaceWatch::new(4, START, 10 * MS, 1000);
    assert!(w.undecided(START));
    assert!(w.undecided(START + 999 * MS));
    assert!(!w.undecided(START + 1000 * MS));
    // Once a window is judged it never is again, whatever the clock says.
    feed(&mut w, 4, 100, (0, 3), |_, t| t / 10);
    w.tick(START + 3000 * MS);
    assert!(!w.undecided(START));
}

#[test]
fn messages_late_beyond_the_limit_read_as_lagging_at_full_rate() {
    // 100 ticks/s kept, but every message 600 ms behind its tick (a backlog).
    let mut w = PaceWatch::new(4, START, 10 * MS, 100_000);
    feed(&mut w, 4, 50, (0, 2), |_, t| t.saturating_sub(600) / 10);
    assert!(w.lagging(START + 1_900 * MS).is_some());
    // One agent of ten catching up a second late after a stop is not.
    let mut one = PaceWatch::new(10, START, 10 * MS, 100_000);
    feed(&mut one, 10, 50, (0, 2), |id, t| {
        let behind = if id == 3 { 1000 } else { 2 };
        t.saturating_sub(behind) / 10
    });
    assert!(one.lagging(START + 1_900 * MS).is_none());
    // 5 ms behind is on time.
    let mut fine = PaceWatch::new(4, START, 10 * MS, 100_000);
    feed(&mut fine, 4, 50, (0, 2), |_, t| t.saturating_sub(5) / 10);
    assert!(fine.lagging(START + 1_900 * MS).is_none());
}

#[test]
fn a_backlog_at_full_rate_is_an_overload_after_two_windows() {
    // 100 ticks/s kept from the first tick, but every message 600 ms behind it.
    let mut w = PaceWatch::new(4, START - 600 * MS, 10 * MS, 100_000);
    feed(&mut w, 4, 50, (0, 7), |_, t| t / 10);
    let o = w.overload().expect("an overload").clone();
    assert!(o.late_share > 0.9 && o.lag_p99_ms > 500.0, "{o:?}");
    // The first window's rate counts from the run's start, 600 ms before the first
    // message; every later one is at the full rate and overloaded all the same.
    let p = w.finish(START + 7_000 * MS, false, false, None);
    let later = &p.windows[1..];
    assert!(later.len() >= 2, "{p:?}");
    assert!(
        later.iter().all(|w| w.overloaded && w.rate_fraction > 0.98),
        "{p:?}"
    );
    // One agent of ten a second behind all along (a slow machine of its own, or
    // catching up) is no backlog of the swarm.
    let mut one = PaceWatch::new(10, START, 10 * MS, 100_000);
    feed(&mut one, 10, 50, (0, 8), |id, t| {
        let behind = if id == 3 { 1000 } else { 2 };
        t.saturating_sub(behind) / 10
    });
    assert!(one.overload().is_none());
    // Half the messages 300 ms late (beyond 25 periods) is not most of them.
    let mut half = PaceWatch::new(4, START, 10 * MS, 100_000);
    feed(&mut half, 4, 50, (0, 8), |id, t| {
        let behind = if id % 2 == 0 { 300 } else { 2 };
        t.saturating_sub(behind) / 10
    });
    assert!(half.overload().is_none());
}

#[test]
fn a_run_overloaded_to_its_end_is_found_as_it_ends() {
    // A 3 s run at 40 % of the rate: one window judged while it runs, the second
    // (half of one) only at the end; together they are the overload the run was
    // never stopped for.
    let mut w = PaceWatch::new(10, START, 10 * MS, 300);
    feed(&mut w, 10, 50, (0, 3), |_, t| t * 40 / 1000);
    assert!(w.overload().is_none(), "one window judged, not sustained");
    let o = w
        .end(START + 3_000 * MS)
        .expect("the overload, found at the end");
    assert!((o.rate - 40.0).abs() < 1.0, "{o:?}");
    assert_eq!(o.seconds, 3.0);
    assert!(w.end(START + 3_100 * MS).is_none(), "found once");
    let p = w.finish(START + 3_100 * MS, false, false, Some((120, 120)));
    assert!(p.overloaded && !p.stopped && p.message.is_some(), "{p:?}");
    assert_eq!(p.windows.len(), 2, "{p:?}");
}

#[test]
fn a_slow_last_window_alone_is_no_overload_at_the_end() {
    // On time for 2 s, then 1 s at 40 %: one overloaded window, not two in a row.
    let mut w = PaceWatch::new(10, START, 10 * MS, 300);
    feed(&mut w, 10, 50, (0, 3), |_, t| match t {
        0..=2000 => t / 10,
        _ => 200 + (t - 2000) * 40 / 1000,
    });
    assert!(w.end(START + 3_000 * MS).is_none());
    let p = w.finish(START + 3_000 * MS, false, false, None);
    assert!(!p.overloaded, "{p:?}");
    assert_eq!(
        p.windows.iter().filter(|w| w.overloaded).count(),
        1,
        "{p:?}"
    );
}
