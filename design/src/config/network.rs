//! The scenario's `[network]` section: the channel model on every link, with
//! per-link overrides, and the command-line values that replace its defaults.
//!
//! ```toml
//! [network]
//! seed = 7          # the fates of all samples (default 0)
//! loss = 0.05       # probability a sample is lost
//! delay = 2         # instants (simulate, lockstep)
//! jitter = 1        # extra instants, uniform in 0..=jitter
//! delay_ms = 20.0   # real time
//! jitter_ms = 5.0
//!
//! [[network.link]]  # overrides, in order; `from`/`to` may be left out (any agent)
//! to = 5
//! loss = 0.5
//! ```
//!
//! Why apart from `resolve.rs`: the section is optional and self-contained, and the
//! same resolution serves the file and the command line (`--loss`, `--delay`, …).

use serde::Deserialize;

use control::law::Neighbour;

use super::ConfigError;
use wire::link::{Burst, LinkModel, NetSlice};

type Result<T> = std::result::Result<T, ConfigError>;

/// The `[network]` section as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNetwork {
    pub seed: Option<u64>,
    pub loss: Option<f64>,
    pub delay: Option<i64>,
    pub jitter: Option<i64>,
    pub delay_ms: Option<f64>,
    pub jitter_ms: Option<f64>,
    #[serde(default, rename = "link")]
    pub links: Vec<RawLink>,
}

/// One `[[network.link]]` override.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    /// 1-based sender (any sender when absent).
    pub from: Option<i64>,
    /// 1-based receiver (any receiver when absent).
    pub to: Option<i64>,
    pub loss: Option<f64>,
    pub delay: Option<i64>,
    pub jitter: Option<i64>,
    pub delay_ms: Option<f64>,
    pub jitter_ms: Option<f64>,
}

/// Values that replace the `[network]` defaults (the command line); `None` keeps
/// the file's value. `[[network.link]]` overrides still apply on top.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NetworkOverrides {
    pub seed: Option<u64>,
    pub loss: Option<f64>,
    pub delay: Option<u32>,
    pub jitter: Option<u32>,
    pub delay_ms: Option<f64>,
    pub jitter_ms: Option<f64>,
}

impl NetworkOverrides {
    pub fn is_empty(&self) -> bool {
        *self == NetworkOverrides::default()
    }
}

/// A resolved per-link override: 0-based sender and receiver (None = any).
#[derive(Debug, Clone, PartialEq)]
struct LinkRule {
    from: Option<usize>,
    to: Option<usize>,
    loss: Option<f64>,
    delay: Option<u32>,
    jitter: Option<u32>,
    delay_ms: Option<f64>,
    jitter_ms: Option<f64>,
}

/// The validated channel model of a swarm.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Network {
    pub seed: u64,
    /// The model of every link without an override.
    pub base: LinkModel,
    rules: Vec<LinkRule>,
    /// Loss bursts on every link (set by `coordinator chaos --faults loss=…`, not
    /// by the file), in time order.
    pub bursts: Vec<Burst>,
}

fn instants(field: &str, x: Option<i64>) -> Result<Option<u32>> {
    match x {
        None => Ok(None),
        Some(v) if (0..=wire::link::MAX_DELAY_INSTANTS as i64).contains(&v) => Ok(Some(v as u32)),
        Some(v) => Err(ConfigError::invalid(
            field,
            format!(
                "must be a whole number of instants in 0..={}, found {v}",
                wire::link::MAX_DELAY_INSTANTS
            ),
        )),
    }
}

fn agent(field: &str, id: Option<i64>, n: usize) -> Result<Option<usize>> {
    match id {
        None => Ok(None),
        Some(v) if v >= 1 && v as u64 <= n as u64 => Ok(Some(v as usize - 1)),
        Some(v) => Err(ConfigError::invalid(
            field,
            format!("agent {v} does not exist (agents are 1..={n})"),
        )),
    }
}

/// Applies the set fields of an override to `m`.
fn apply(
    m: &mut LinkModel,
    loss: Option<f64>,
    delay: Option<u32>,
    jitter: Option<u32>,
    delay_ms: Option<f64>,
    jitter_ms: Option<f64>,
) {
    if let Some(x) = loss {
        m.loss = x;
    }
    if let Some(x) = delay {
        m.delay = x;
    }
    if let Some(x) = jitter {
        m.jitter = x;
    }
    if let Some(x) = delay_ms {
        m.delay_ms = x;
    }
    if let Some(x) = jitter_ms {
        m.jitter_ms = x;
    }
}

fn checked(field: &str, m: LinkModel) -> Result<LinkModel> {
    m.check()
        .map_err(|e| ConfigError::invalid(field, e.to_string()))?;
    Ok(m)
}

impl Network {
    /// Validates the section of a swarm of `n` agents (absent: perfect links).
    pub fn resolve(raw: Option<&RawNetwork>, n: usize) -> Result<Network> {
        let Some(raw) = raw else {
            return Ok(Network::default());
        };
        let mut base = LinkModel::PERFECT;
        apply(
            &mut base,
            raw.loss,
            instants("network.delay", raw.delay)?,
            instants("network.jitter", raw.jitter)?,
            raw.delay_ms,
            raw.jitter_ms,
        );
        let base = checked("network", base)?;
        let mut rules = Vec::with_capacity(raw.links.len());
        for (i, l) in raw.links.iter().enumerate() {
            let field = format!("network.link[{i}]");
            let rule = LinkRule {
                from: agent(&format!("{field}.from"), l.from, n)?,
                to: agent(&format!("{field}.to"), l.to, n)?,
                loss: l.loss,
                delay: instants(&format!("{field}.delay"), l.delay)?,
                jitter: instants(&format!("{field}.jitter"), l.jitter)?,
                delay_ms: l.delay_ms,
                jitter_ms: l.jitter_ms,
            };
            // Each override must be valid on its own, over a perfect link.
            let mut m = LinkModel::PERFECT;
            apply(
                &mut m,
                rule.loss,
                rule.delay,
                rule.jitter,
                rule.delay_ms,
                rule.jitter_ms,
            );
            checked(&field, m)?;
            rules.push(rule);
        }
        Ok(Network {
            seed: raw.seed.unwrap_or(0),
            base,
            rules,
            bursts: Vec::new(),
        })
    }

    /// Replaces the defaults by the set values of `o` (the command line).
    pub fn override_with(&mut self, o: &NetworkOverrides) -> Result<()> {
        if let Some(s) = o.seed {
            self.seed = s;
        }
        let mut base = self.base;
        apply(
            &mut base,
            o.loss,
            o.delay,
            o.jitter,
            o.delay_ms,
            o.jitter_ms,
        );
        self.base = checked("network (command line)", base)?;
        Ok(())
    }

    /// The model of the link from agent `from` to agent `to` (0-based).
    pub fn model(&self, from: usize, to: usize) -> LinkModel {
        let mut m = self.base;
        for r in &self.rules {
            if r.from.is_none_or(|f| f == from) && r.to.is_none_or(|t| t == to) {
                apply(&mut m, r.loss, r.delay, r.jitter, r.delay_ms, r.jitter_ms);
            }
        }
        m
    }

    /// Whether every link is perfect and no burst is planned (a run as if there were
    /// no model).
    pub fn is_perfect(&self) -> bool {
        self.bursts.is_empty()
            && self.base.is_perfect()
            && self.rules.iter().all(|r| {
                let mut m = LinkModel::PERFECT;
                apply(&mut m, r.loss, r.delay, r.jitter, r.delay_ms, r.jitter_ms);
                m.is_perfect()
            })
    }

    /// The network part of agent `to`'s slice (0-based), its neighbours in order.
    pub fn slice(&self, to: usize, neighbours: &[Neighbour]) -> NetSlice {
        NetSlice {
            seed: self.seed,
            links: neighbours
                .iter()
                .map(|nb| self.model(nb.index, to))
                .collect(),
            bursts: self.bursts.clone(),
        }
    }
}
