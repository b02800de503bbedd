//! The external plant's side of the agent: its measurements, gated and held, and
//! what was refused.
//!
//! Why this exists: an agent on `[plant] model = "external"` reads its vehicle's
//! measurement from another process (`docs/plant.md`). The same rules hold as for a
//! neighbour's samples: only one session speaks for the plant — the first heard on
//! `plant/<id>/measurement` is bound, any other is counted as foreign — and only a
//! well-formed (`wire::plant`: the right length, every number finite), newer one is
//! held: an instant that goes back is refused and counted, one repeated (a plant
//! announcing its state until the run starts) is counted and ignored. Nothing refused
//! is ever applied. Shared, inside the `Filer`, by the mailbox (set-up, real time)
//! and the lockstep state machine, like the samples.

use std::time::Instant;

use wire::members::SourceId;
use wire::Extras;

/// The measurements received and what was refused.
#[derive(Debug, Clone)]
pub(crate) struct PlantInbox {
    /// Components of a measurement (d, or r in the output-based scheme).
    len: usize,
    /// The plant's session: the first heard.
    source: Option<SourceId>,
    /// The newest measurement held and not yet applied: (instant, values).
    newest: Option<(u64, Vec<f64>)>,
    /// The instant of the newest measurement taken in (held or applied).
    last_k: Option<u64>,
    /// When the last good measurement arrived.
    pub heard: Option<Instant>,
    /// Malformed (wrong length, not finite, undecodable).
    pub malformed: u64,
    /// From a session other than the plant's.
    pub foreign: u64,
    /// An instant before the last one.
    pub backwards: u64,
    /// The last instant again.
    pub repeated: u64,
    /// Real time: ticks that found no newer measurement (the last one held on).
    pub stale_ticks: u64,
    /// Real time: measurements superseded by a newer one before a tick used them.
    pub skipped: u64,
}

fn note(count: u64, what: std::fmt::Arguments<'_>) {
    if count == 1 {
        tracing::warn!("{what} (further ones at debug level)");
    } else {
        tracing::debug!("{what}");
    }
}

impl PlantInbox {
    pub fn new(len: usize) -> PlantInbox {
        PlantInbox {
            len,
            source: None,
            newest: None,
            last_k: None,
            heard: None,
            malformed: 0,
            foreign: 0,
            backwards: 0,
            repeated: 0,
            stale_ticks: 0,
            skipped: 0,
        }
    }

    /// Validates and holds `bytes` received on the measurement key from `source`.
    pub fn file(&mut self, bytes: &[u8], source: Option<SourceId>) {
        match (source, self.source) {
            (Some(s), None) => self.source = Some(s),
            (Some(s), Some(bound)) if s == bound => {}
            _ => {
                self.foreign += 1;
                return note(
                    self.foreign,
                    format_args!("rejected a measurement from a session other than the plant's"),
                );
            }
        }
        let (k, values) = match wire::plant::decode_plant(bytes, self.len) {
            Ok(m) => m,
            Err(e) => {
                self.malformed += 1;
                return note(self.malformed, format_args!("rejected a measurement: {e}"));
            }
        };
        match self.last_k {
            Some(last) if k < last => {
                self.backwards += 1;
                return note(
                    self.backwards,
                    format_args!("rejected the measurement of instant {k}: back from {last}"),
                );
            }
            Some(last) if k == last => {
                self.repeated += 1;
                return;
            }
            _ => {}
        }
        if self.newest.is_some() {
            self.skipped += 1;
        }
        self.last_k = Some(k);
        self.newest = Some((k, values));
        self.heard = Some(Instant::now());
    }

    /// Whether the measurement of instant `k` is held (lockstep).
    pub fn has(&self, k: u64) -> bool {
        self.newest.as_ref().is_some_and(|(at, _)| *at == k)
    }

    /// Takes the newest measurement held, if any: (instant, values).
    pub fn take(&mut self) -> Option<(u64, Vec<f64>)> {
        self.newest.take()
    }

    /// The instant of the newest measurement taken in.
    pub fn last_instant(&self) -> Option<u64> {
        self.last_k
    }

    /// What the link to the plant counted, for `report.json`'s `vehicle` map.
    pub fn extras(&self) -> Extras {
        [
            ("plant_malformed", self.malformed),
            ("plant_foreign", self.foreign),
            ("plant_backwards", self.backwards),
            ("plant_repeated", self.repeated),
            ("plant_stale_ticks", self.stale_ticks),
            ("plant_skipped", self.skipped),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), Some(v as f64)))
        .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wire::plant::encode_plant;

    #[test]
    fn first_session_bound_bad_input_counted_never_held() {
        let mut p = PlantInbox::new(2);
        p.file(&encode_plant(0, &[1.0, 2.0]), Some([1; 16]));
        assert!(p.has(0));
        p.file(&encode_plant(1, &[1.0, 2.0]), Some([2; 16])); // a second plant
        p.file(&encode_plant(1, &[1.0]), Some([1; 16])); // wrong length
        p.file(&encode_plant(1, &[1.0, f64::NAN]), Some([1; 16])); // NaN
        p.file(&encode_plant(0, &[5.0, 5.0]), Some([1; 16])); // repeated
        p.file(&encode_plant(1, &[1.0, 2.0]), None); // no session
        assert_eq!((p.foreign, p.malformed, p.repeated), (2, 2, 1));
        assert_eq!(p.take(), Some((0, vec![1.0, 2.0])));
        p.file(&encode_plant(3, &[3.0, 4.0]), Some([1; 16]));
        p.file(&encode_plant(2, &[9.0, 9.0]), Some([1; 16])); // back in time
        assert_eq!(p.backwards, 1);
        assert!(p.has(3));
        assert_eq!(p.take(), Some((3, vec![3.0, 4.0])));
        assert_eq!(p.take(), None);
    }
}
