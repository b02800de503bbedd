//! Medians and ranges over seeds of what `compare` measured, per plan and rule, and
//! `compare.md`, the page that shows them.

use std::fmt::Write;

use serde::Serialize;

use super::measure::RunMeasure;

/// Median and range of one figure over the runs of a rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// None for no values; the median of an even count is the mean of the middle two.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Spread> {
        let mut v: Vec<f64> = values.into_iter().collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Some(Spread {
            median,
            min: v[0],
            max: v[n - 1],
        })
    }
}

/// One rule on one plan (or on every plan pooled: `scenario` = "all").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleSummary {
    pub scenario: String,
    pub rule: String,
    pub runs: usize,
    pub events_total: Option<Spread>,
    pub events_leaders: Option<Spread>,
    pub events_followers: Option<Spread>,
    /// Per agent (ids 1..=n).
    pub events_per_agent: Vec<Option<Spread>>,
    pub final_leader_error: Option<Spread>,
    pub final_follower_error: Option<Spread>,
    pub error_integral: Option<Spread>,
    pub min_inter_event_s: Option<Spread>,
}

/// The summary of every rule (in `rules` order) over the runs of `scenario` (every
/// run when `scenario` is None, labelled "all").
pub fn summarize(
    runs: &[RunMeasure],
    rules: &[String],
    scenario: Option<&str>,
) -> Vec<RuleSummary> {
    rules
        .iter()
        .map(|rule| {
            let mine: Vec<&RunMeasure> = runs
                .iter()
                .filter(|r| &r.rule == rule && scenario.is_none_or(|s| r.scenario == s))
                .collect();
            let of = |f: &dyn Fn(&RunMeasure) -> f64| Spread::of(mine.iter().map(|r| f(r)));
            let n = mine.iter().map(|r| r.events.len()).max().unwrap_or(0);
            RuleSummary {
                scenario: scenario.unwrap_or("all").to_owned(),
                rule: rule.clone(),
                runs: mine.len(),
                events_total: of(&|r| r.events_total as f64),
                events_leaders: of(&|r| r.events_leaders as f64),
                events_followers: of(&|r| r.events_followers as f64),
                events_per_agent: (0..n)
                    .map(|i| {
                        Spread::of(
                            mine.iter()
                                .filter_map(|r| r.events.get(i))
                                .map(|&e| e as f64),
                        )
                    })
                    .collect(),
                final_leader_error: of(&|r| r.final_leader_error),
                final_follower_error: of(&|r| r.final_follower_error),
                error_integral: of(&|r| r.error_integral),
                min_inter_event_s: Spread::of(mine.iter().filter_map(|r| r.min_inter_event_s)),
            }
        })
        .collect()
}

fn count(s: &Option<Spread>) -> String {
    match s {
        None => "–".to_owned(),
        Some(s) if s.min == s.max => format!("{:.0}", s.median),
        Some(s) => format!("{:.0} ({:.0}–{:.0})", s.median, s.min, s.max),
    }
}

fn sci(s: &Option<Spread>) -> String {
    match s {
        None => "–".to_owned(),
        Some(s) => format!("{:.1e} ({:.1e}–{:.1e})", s.median, s.min, s.max),
    }
}

fn fixed(s: &Option<Spread>, decimals: usize) -> String {
    match s {
        None => "–".to_owned(),
        Some(s) if s.min == s.max => format!("{:.*}", decimals, s.median),
        Some(s) => format!(
            "{:.*} ({:.*}–{:.*})",
            decimals, s.median, decimals, s.min, decimals, s.max
        ),
    }
}

/// The main table of one plan: one row per rule, medians with ranges in parentheses.
pub fn table(summaries: &[RuleSummary]) -> String {
    let mut s = String::from(
        "| rule | events | leaders | followers | final leader err | final follower err | ∫ error dt | shortest gap (s) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in summaries {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.rule,
            count(&r.events_total),
            count(&r.events_leaders),
            count(&r.events_followers),
            sci(&r.final_leader_error),
            sci(&r.final_follower_error),
            fixed(&r.error_integral, 2),
            fixed(&r.min_inter_event_s, 2),
        );
    }
    s
}

/// Median events per agent, one row per rule; `leader[i]` marks leaders.
pub fn agent_table(summaries: &[RuleSummary], leader: &[bool]) -> String {
    let n = leader.len();
    let mut s = String::from("| rule |");
    for (i, &l) in leader.iter().enumerate() {
        let _ = write!(s, " {}{} |", i + 1, if l { "L" } else { "" });
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(n));
    s.push('\n');
    for r in summaries {
        let _ = write!(s, "| {} |", r.rule);
        for i in 0..n {
            let v = r.events_per_agent.get(i).copied().flatten();
            let _ = write!(
                s,
                " {} |",
                v.map_or("–".to_owned(), |v| format!("{:.0}", v.median))
            );
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_ranges() {
        let s = Spread::of([3.0, 1.0, 2.0]).unwrap();
        assert_eq!((s.median, s.min, s.max), (2.0, 1.0, 3.0));
        assert_eq!(Spread::of([1.0, 4.0]).unwrap().median, 2.5);
        assert_eq!(Spread::of(std::iter::empty()), None);
    }
}
