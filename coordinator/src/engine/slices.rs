//! Every agent's slice of the scenario, served by the coordinator: the agents query
//! `affine/<run>/slice/<id>` at start and never read the scenario file themselves
//! (see `common::slice`). The slices are encoded once, before any agent is spawned.
//!
//! The slice query is also where an agent id is bound to a Zenoh session
//! ([`Bindings`]): the session named in the query's source info becomes agent id's
//! owner for the run, first come first served, and only its samples and status are
//! accepted (`wire::members`); a later query for the same id from another session
//! is refused. Replies carry the coordinator's own source info, which the agents then
//! accept control messages from.

use std::sync::{Arc, Mutex};

use anyhow::{anyhow, Result};
use design::config::Swarm;
use wire;
use wire::keys::{parse_slice_key, RunKeys};
use wire::members::SourceId;
use zenoh::query::Queryable;
use zenoh::Wait;

/// The session that owns each agent id in this plan (index id − 1), and the one
/// that owned it before its release (a dead process's, until a replacement binds).
#[derive(Debug)]
pub struct Bindings(Mutex<Vec<Option<SourceId>>>, Mutex<Vec<Option<SourceId>>>);

impl Bindings {
    pub fn new(n: usize) -> Arc<Bindings> {
        Arc::new(Bindings(
            Mutex::new(vec![None; n]),
            Mutex::new(vec![None; n]),
        ))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Option<SourceId>>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn lock_released(&self) -> std::sync::MutexGuard<'_, Vec<Option<SourceId>>> {
        self.1.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Every agent's session, an unbound one's being the session it had before its
    /// release (its dead process's: it speaks no more, and its replacement's
    /// session is announced when it resumes); else the first id never bound.
    pub fn all_or_released(&self) -> Result<Vec<SourceId>, usize> {
        let (v, was) = (self.lock(), self.lock_released());
        v.iter()
            .zip(was.iter())
            .enumerate()
            .map(|(i, (s, w))| s.or(*w).ok_or(i + 1))
            .collect()
    }

    /// Binds agent `id` to `source` unless another session holds it; whether
    /// `source` owns it now.
    fn bind(&self, id: usize, source: SourceId) -> bool {
        let mut v = self.lock();
        match id.checked_sub(1).and_then(|i| v.get_mut(i)) {
            Some(slot @ None) => {
                *slot = Some(source);
                true
            }
            Some(Some(held)) => *held == source,
            None => false,
        }
    }

    /// Frees agent `id` for the next session that asks (its process died and a
    /// replacement is starting).
    pub fn release(&self, id: usize) {
        let old = self
            .lock()
            .get_mut(id.wrapping_sub(1))
            .and_then(Option::take);
        if let (Some(old), Some(slot)) = (old, self.lock_released().get_mut(id.wrapping_sub(1))) {
            *slot = Some(old);
        }
    }

    /// The session of agent `id`, if bound.
    pub fn get(&self, id: usize) -> Option<SourceId> {
        self.lock().get(id.wrapping_sub(1)).copied().flatten()
    }

    /// Every agent's session, if every agent is bound; else the first unbound id.
    pub fn all(&self) -> Result<Vec<SourceId>, usize> {
        let v = self.lock();
        v.iter().enumerate().map(|(i, s)| s.ok_or(i + 1)).collect()
    }
}

/// The queryable answering the slice queries of one plan (dropping it undeclares).
pub struct SliceServer {
    _queryable: Queryable<()>,
}

impl SliceServer {
    /// Encodes every agent's slice and declares the queryable on `keys.all_slices()`;
    /// every answered query binds its agent id in `bindings`.
    pub async fn declare(
        session: &zenoh::Session,
        keys: &RunKeys,
        swarm: &Swarm,
        bindings: Arc<Bindings>,
    ) -> Result<SliceServer> {
        let encoded: Arc<Vec<Vec<u8>>> = Arc::new(
            (0..swarm.n)
                .map(|i| wire::encode(&design::slice_of(swarm, i)))
                .collect(),
        );
        let keys_for = keys.clone();
        let all = keys.all_slices();
        let own = net::session_source_info(session);
        let queryable = session
            .declare_queryable(all.clone())
            .callback(move |query| {
                let key = query.key_expr().as_str().to_owned();
                let id = parse_slice_key(&key).filter(|&id| id <= encoded.len());
                let from = query
                    .source_info()
                    .map(|i| i.source_id().zid().to_le_bytes());
                // Reply on the agent's own key (not the query's), as zenoh advises.
                let result = match (id, from) {
                    (Some(id), Some(from)) if bindings.bind(id, from) => query
                        .reply(keys_for.slice(id), encoded[id - 1].clone())
                        .source_info(own.clone())
                        .wait(),
                    (Some(id), Some(_)) => {
                        tracing::warn!("refused agent {id}'s slice to a second session");
                        query
                            .reply_err(format!("agent {id} is already bound to another session"))
                            .wait()
                    }
                    (Some(id), None) => query
                        .reply_err(format!(
                            "a query for agent {id}'s slice must name its session (source info)"
                        ))
                        .wait(),
                    (None, _) => query
                        .reply_err(format!(
                            "{} {key} (agents are 1..={})",
                            wire::keys::SLICE_REFUSAL,
                            encoded.len()
                        ))
                        .wait(),
                };
                if let Err(e) = result {
                    tracing::warn!("answering the slice query {key}: {e}");
                }
            })
            .await
            .map_err(|e| anyhow!("declaring the slice queryable {all}: {e}"))?;
        Ok(SliceServer {
            _queryable: queryable,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_session_wins() {
        let b = Bindings::new(2);
        assert!(b.bind(1, [1; 16]));
        assert!(b.bind(1, [1; 16]));
        assert!(!b.bind(1, [2; 16]));
        assert!(!b.bind(3, [2; 16]));
        assert_eq!(b.all(), Err(2));
        assert!(b.bind(2, [2; 16]));
        assert_eq!(b.all(), Ok(vec![[1; 16], [2; 16]]));
        assert_eq!(b.get(1), Some([1; 16]));
        assert_eq!(b.get(0), None);
    }
}
