//! The overload watch of a real-time run: does the swarm keep the rate it was asked
//! for? Fed by what the coordinator already hears — every sample and heartbeat
//! carries its instant k, stamped on arrival in the Zenoh callback — it judges the
//! run in windows of [`WINDOW`] of the coordinator's clock.
//!
//! Why this exists: a machine that cannot keep the rate used to go on silently
//! (ticks late, latency growing, the router's queues filling) until a hang check or
//! the end-of-run deadline failed it minutes later, naming one agent. The watch
//! says so early and in figures: the run stops with a message naming the rate the
//! swarm sustained, or (`--allow-overload`) carries on and `report.json`'s `pace`
//! keeps the lag.
//!
//! The rule. A message of instant k arriving at t is late by t − (start + k·period)
//! (its lag; an agent's phase, under one period, included). A window is
//! **overloaded** when the rate the swarm reached in it (its agents' instants
//! advanced, Σ Δk / Σ Δt between their messages) is below [`MIN_FRACTION`] of the
//! target, **and** more than [`MAX_LATE_SHARE`] of its messages are late by more
//! than [`LATE_PERIODS`] periods (at least [`LATE_FLOOR`]), or their p99 lag exceeds
//! [`LAG_PERIODS`] periods (at least [`LAG_FLOOR`]). A window is overloaded at any
//! rate when more than [`BACKLOG_SHARE`] of its messages are late and their p99 lag
//! exceeds that limit: a backlog, where the agents keep their clocks but the router
//! delivers what they say seconds old (300 agents at 50 ticks/s on two cores: the
//! rate at 96–100 %, 76–93 % of the messages late, p99 lag 0.7–2.2 s, for 12 s).
//! One agent catching up after a stop makes a few late messages, not most.
//! [`SUSTAIN`] overloaded windows in a row are an overload: one hiccup does not stop
//! a run. A window without a message is not judged (silence is the hang check's,
//! `hang.rs`).

use std::time::Duration;

use report::{Pace, PaceWindow};

/// The length of a window.
pub const WINDOW: Duration = Duration::from_secs(2);
/// Below this share of the target rate a window may be overloaded.
pub const MIN_FRACTION: f64 = 0.9;
/// More than this share of late messages (with the rate low) is an overloaded window.
pub const MAX_LATE_SHARE: f64 = 0.25;
/// More than this share of late messages, with their p99 lag beyond the lag limit,
/// is an overloaded window at any rate (a backlog; see the module doc).
pub const BACKLOG_SHARE: f64 = 0.5;
/// Overloaded windows in a row that make an overload.
pub const SUSTAIN: usize = 2;
/// A message is late after this many periods…
pub const LATE_PERIODS: u64 = 5;
/// …and never before this.
pub const LATE_FLOOR: Duration = Duration::from_millis(20);
/// A p99 lag beyond this many periods (with the rate low) is an overloaded window…
pub const LAG_PERIODS: u64 = 25;
/// …and never below this.
pub const LAG_FLOOR: Duration = Duration::from_millis(250);
/// A window closes on the first message past its end, or this long after its end
/// when none comes.
const SLACK_NS: u64 = 1_000_000_000;

/// A sustained overload, as the watch saw it.
#[derive(Debug, Clone, PartialEq)]
pub struct Overload {
    /// Ticks per second the swarm kept over the overloaded windows.
    pub rate: f64,
    pub target: f64,
    /// How long the windows judged span, s.
    pub seconds: f64,
    /// The worst of their late shares and p99 lags.
    pub late_share: f64,
    pub lag_p99_ms: f64,
    pub late_after_ms: f64,
}

impl Overload {
    /// The run's error (or, with `--allow-overload`, its warning).
    pub fn message(&self, allowed: bool) -> String {
        let what = format!(
            "overloaded: the swarm kept {:.1} ticks/s of the {} asked ({:.0} %) over the last \
             {:.0} s; {:.0} % of its messages reached the coordinator more than {:.0} ms after \
             their tick was due, p99 lag {:.0} ms",
            self.rate,
            short(self.target),
            100.0 * self.rate / self.target,
            self.seconds,
            100.0 * self.late_share,
            self.late_after_ms,
            self.lag_p99_ms
        );
        if allowed {
            format!("{what} (--allow-overload: carrying on)")
        } else {
            format!(
                "{what}; lower --speedup or the swarm size, or pass --allow-overload to carry on \
                 and report the lag"
            )
        }
    }
}

/// `x` without decimals when it has none.
fn short(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

/// The watch of one real-time plan.
#[derive(Debug, Clone)]
pub struct PaceWatch {
    start_ns: u64,
    period_ns: u64,
    /// When the last instant is due: windows past it are closed only with messages.
    end_ns: u64,
    window_ns: u64,
    late_ns: u64,
    lag_limit_ns: u64,
    /// Start of the window being filled (Unix ns).
    from_ns: u64,
    lags: Vec<u64>,
    latencies: Vec<u64>,
    /// Per agent (index id − 1): its newest (k, arrival) before this window, and in it.
    begin: Vec<Option<(u64, u64)>>,
    latest: Vec<Option<(u64, u64)>>,
    windows: Vec<PaceWindow>,
    overload: Option<Overload>,
    /// The window being filled at the end was judged ([`PaceWatch::end`]).
    ended: bool,
}

impl PaceWatch {
    /// A watch for `n` agents whose instant 0 is due at `start_unix_ns`, one instant
    /// per `period_ns`, `steps` instants.
    pub fn new(n: usize, start_unix_ns: u64, period_ns: u64, steps: u64) -> PaceWatch {
        let period_ns = period_ns.max(1);
        let scaled = |periods: u64, floor: Duration| {
            period_ns
                .saturating_mul(periods)
                .max(floor.as_nanos() as u64)
        };
        PaceWatch {
            start_ns: start_unix_ns,
            period_ns,
            end_ns: start_unix_ns.saturating_add(period_ns.saturating_mul(steps)),
            window_ns: WINDOW.as_nanos() as u64,
            late_ns: scaled(LATE_PERIODS, LATE_FLOOR),
            lag_limit_ns: scaled(LAG_PERIODS, LAG_FLOOR),
            from_ns: start_unix_ns,
            lags: Vec::new(),
            latencies: Vec::new(),
            // Instant 0 is due at the start: every agent's progress counts from there.
            begin: vec![Some((0, start_unix_ns)); n],
            latest: vec![None; n],
            windows: Vec::new(),
            overload: None,
            ended: false,
        }
    }

    /// Ticks per second asked.
    pub fn target(&self) -> f64 {
        1e9 / self.period_ns as f64
    }

    /// Agent `id`'s message of instant `k` arrived at `recv_ns` (Unix ns); a sample
    /// gives its publish-to-receive `latency_ns` too.
    pub fn observe(&mut self, id: usize, k: u64, recv_ns: u64, latency_ns: Option<u64>) {
        let Some(i) = id.checked_sub(1).filter(|&i| i < self.latest.len()) else {
            return;
        };
        self.close_until(recv_ns);
        let due = self
            .start_ns
            .saturating_add(self.period_ns.saturating_mul(k));
        self.lags.push(recv_ns.saturating_sub(due));
        if let Some(l) = latency_ns {
            self.latencies.push(l);
        }
        let newer = match self.latest[i].or(self.begin[i]) {
            Some((lk, _)) => k > lk,
            None => true,
        };
        if newer {
            self.latest[i] = Some((k, recv_ns));
        }
    }

    /// Closes the windows that ended long enough before `now_ns` with nothing heard
    /// after them; call it every now and then.
    pub fn tick(&mut self, now_ns: u64) {
        while now_ns >= self.from_ns + self.window_ns + SLACK_NS
            && (self.from_ns + self.window_ns <= self.end_ns || !self.lags.is_empty())
        {
            self.close();
        }
    }

    fn close_until(&mut self, t_ns: u64) {
        while t_ns >= self.from_ns + self.window_ns {
            self.close();
        }
    }

    /// Judges the window being filled and starts the next one.
    fn close(&mut self) {
        let (from, to) = (self.from_ns, self.from_ns + self.window_ns);
        self.from_ns = to;
        match self.judge(from, to) {
            Some(w) => {
                self.windows.push(w);
                self.begin_next();
                self.check_sustained();
            }
            None => self.begin_next(),
        }
    }

    fn begin_next(&mut self) {
        for (b, l) in self.begin.iter_mut().zip(self.latest.iter_mut()) {
            if let Some(l) = l.take() {
                *b = Some(l);
            }
        }
        self.lags.clear();
        self.latencies.clear();
    }

    /// The figures of the window [from, to) (none without a message in it).
    fn judge(&mut self, from: u64, to: u64) -> Option<PaceWindow> {
        if self.lags.is_empty() {
            return None;
        }
        let (mut dk, mut dt) = (0u64, 0u64);
        for (b, l) in self.begin.iter().zip(&self.latest) {
            if let (Some((bk, bt)), Some((lk, lt))) = (b, l) {
                if lt > bt && lk >= bk {
                    dk += lk - bk;
                    dt += lt - bt;
                }
            }
        }
        let target = self.target();
        let rate = if dt > 0 {
            dk as f64 / (dt as f64 / 1e9)
        } else {
            target
        };
        self.lags.sort_unstable();
        let late = self.lags.iter().filter(|&&l| l > self.late_ns).count();
        let late_share = late as f64 / self.lags.len() as f64;
        let lag_p99 = control::stats::quantile(&self.lags, 0.99).unwrap_or(0);
        self.latencies.sort_unstable();
        let latency_p99 = control::stats::quantile(&self.latencies, 0.99);
        let fraction = rate / target;
        // A backlog: most messages late beyond the lag limit, whatever the rate (the
        // agents keep their clocks, but what they say reaches the others seconds old).
        let backlog = late_share > BACKLOG_SHARE && lag_p99 > self.lag_limit_ns;
        let overloaded = backlog
            || (fraction < MIN_FRACTION
                && (late_share > MAX_LATE_SHARE || lag_p99 > self.lag_limit_ns));
        let s = |t: u64| t.saturating_sub(self.start_ns) as f64 / 1e9;
        Some(PaceWindow {
            from_s: s(from),
            to_s: s(to),
            rate,
            rate_fraction: fraction,
            messages: self.lags.len() as u64,
            late_share,
            lag_p99_ms: lag_p99 as f64 / 1e6,
            latency_p99_ms: latency_p99.map(|l| l as f64 / 1e6),
            overloaded,
        })
    }

    fn check_sustained(&mut self) {
        if self.overload.is_some() || self.windows.len() < SUSTAIN {
            return;
        }
        let last = &self.windows[self.windows.len() - SUSTAIN..];
        if last.iter().all(|w| w.overloaded) {
            self.overload = Some(self.summarize(last));
        }
    }

    fn summarize(&self, ws: &[PaceWindow]) -> Overload {
        let span: f64 = ws.iter().map(|w| w.to_s - w.from_s).sum();
        Overload {
            rate: ws.iter().map(|w| w.rate * (w.to_s - w.from_s)).sum::<f64>() / span.max(1e-9),
            target: self.target(),
            seconds: span,
            late_share: ws.iter().map(|w| w.late_share).fold(0.0, f64::max),
            lag_p99_ms: ws.iter().map(|w| w.lag_p99_ms).fold(0.0, f64::max),
            late_after_ms: self.late_ns as f64 / 1e6,
        }
    }

    /// Takes `o` (the hang check's view, [`PaceWatch::lagging`]) as the overload,
    /// unless there is one already.
    pub fn declare(&mut self, o: &Overload) {
        if self.overload.is_none() {
            self.overload = Some(o.clone());
        }
    }

    /// The sustained overload, once there is one.
    pub fn overload(&self) -> Option<&Overload> {
        self.overload.as_ref()
    }

    /// Whether the swarm is behind now: the last window judged was overloaded, or
    /// the one being filled (at least half of it gone by `now_ns`) would be, or most
    /// of its messages are late beyond the lag limit whatever the rate. For the hang check,
    /// so that silence in an overloaded run is said as an overload.
    pub fn lagging(&self, now_ns: u64) -> Option<Overload> {
        if let Some(o) = &self.overload {
            return Some(o.clone());
        }
        if now_ns >= self.from_ns + self.window_ns / 2 {
            let mut probe = self.clone();
            if let Some(mut w) = probe.judge(self.from_ns, now_ns) {
                let limit = self.lag_limit_ns as f64;
                // Most messages late, beyond the limit: the silence is the backlog
                // they wait in too. A hung agent delays nobody else, and one that
                // catches up after a stop makes a few late messages, not most.
                let others_late = w.late_share > BACKLOG_SHARE && w.lag_p99_ms * 1e6 > limit;
                // Nothing heard since a message is as late as the silence.
                let silent = now_ns.saturating_sub(self.newest_arrival());
                w.lag_p99_ms = w.lag_p99_ms.max(silent as f64 / 1e6);
                w.overloaded |=
                    others_late || (w.rate_fraction < MIN_FRACTION && w.lag_p99_ms * 1e6 > limit);
                if w.overloaded {
                    return Some(self.summarize(&[w]));
                }
            }
        }
        self.windows
            .last()
            .filter(|w| w.overloaded)
            .map(|w| self.summarize(std::slice::from_ref(w)))
    }

    /// Too early to tell: no window judged yet and less than half of the first one
    /// gone by `now_ns`. The hang check waits for the watch meanwhile, so that an
    /// agent silent in a run overloaded from its first tick is said as the overload
    /// (the hang timeout and half a window are both about a second: a race).
    pub fn undecided(&self, now_ns: u64) -> bool {
        self.windows.is_empty() && now_ns < self.from_ns + self.window_ns / 2
    }

    fn newest_arrival(&self) -> u64 {
        self.latest
            .iter()
            .chain(&self.begin)
            .filter_map(|x| x.map(|(_, t)| t))
            .max()
            .unwrap_or(self.start_ns)
    }

    /// The last window judged, in words ("the last window judged: …").
    pub fn last_window_line(&self) -> Option<String> {
        self.windows.last().map(|w| {
            format!(
                "the last window judged, {:.0}–{:.0} s: {:.1} ticks/s of the {} asked ({:.0} %), \
                 p99 lag {:.0} ms",
                w.from_s,
                w.to_s,
                w.rate,
                short(self.target()),
                100.0 * w.rate_fraction,
                w.lag_p99_ms
            )
        })
    }

    /// How late the swarm's messages arrive lately: the larger of the last window's
    /// p99 lag and the largest lag in the window being filled.
    pub fn recent_lag(&self) -> Duration {
        let last = self.windows.last().map_or(0.0, |w| w.lag_p99_ms);
        let now = self.lags.iter().copied().max().unwrap_or(0);
        Duration::from_nanos(((last * 1e6) as u64).max(now))
    }

    /// The lowest rate fraction of the windows judged (1 without any).
    pub fn slowest_fraction(&self) -> f64 {
        self.windows
            .iter()
            .map(|w| w.rate_fraction)
            .fold(1.0, f64::min)
    }

    /// The run is over at `now_ns` (every final status in): judges the window being
    /// filled when it spans at least half a window, under the same rule as the
    /// others, [`SUSTAIN`] in a row included. Returns the overload this finds, if
    /// the run had none before: a run overloaded to its very end, too short for its
    /// last windows to be judged while it ran (a 4 s run overloaded throughout).
    /// Once only; later calls find nothing.
    pub fn end(&mut self, now_ns: u64) -> Option<Overload> {
        if std::mem::replace(&mut self.ended, true) {
            return None;
        }
        let before = self.overload.is_some();
        if now_ns >= self.from_ns + self.window_ns / 2 {
            let to = now_ns.min(self.from_ns + self.window_ns);
            if let Some(w) = self.judge(self.from_ns, to) {
                self.windows.push(w);
                self.check_sustained();
            }
        }
        self.overload.clone().filter(|_| !before)
    }

    /// The report's `pace`. Unless the run was `stopped`, the window being filled is
    /// judged first ([`PaceWatch::end`], if not called yet).
    pub fn finish(
        mut self,
        now_ns: u64,
        allowed: bool,
        stopped: bool,
        instants_run: Option<(u64, u64)>,
    ) -> Pace {
        if !stopped {
            self.end(now_ns);
        }
        let worst = self
            .windows
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.rate_fraction.total_cmp(&b.1.rate_fraction))
            .map(|(i, _)| i);
        Pace {
            target_rate: self.target(),
            period_ms: self.period_ns as f64 / 1e6,
            late_after_ms: self.late_ns as f64 / 1e6,
            min_fraction: MIN_FRACTION,
            max_late_share: MAX_LATE_SHARE,
            lag_limit_ms: self.lag_limit_ns as f64 / 1e6,
            sustain: SUSTAIN,
            worst,
            overloaded: self.overload.is_some(),
            allowed,
            stopped,
            sustained_rate: self.overload.as_ref().map(|o| o.rate),
            instants_run,
            message: self.overload.as_ref().map(|o| o.message(allowed)),
            windows: self.windows,
        }
    }
}

#[cfg(test)]
#[path = "pace_tests.rs"]
mod tests;
