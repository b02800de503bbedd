//! Every agent's slice of the scenario, served by the coordinator: the agents query
//! `affine/<run>/slice/<id>` at start and never read the scenario file themselves
//! (see `common::slice`). The slices are encoded once, before any agent is spawned.

use std::sync::Arc;

use anyhow::{anyhow, Result};
use common::config::Swarm;
use common::keys::{parse_slice_key, RunKeys};
use common::slice::AgentSlice;
use common::wire;
use zenoh::query::Queryable;
use zenoh::Wait;

/// The queryable answering the slice queries of one plan (dropping it undeclares).
pub struct SliceServer {
    _queryable: Queryable<()>,
}

impl SliceServer {
    /// Encodes every agent's slice and declares the queryable on `keys.all_slices()`.
    pub async fn declare(
        session: &zenoh::Session,
        keys: &RunKeys,
        swarm: &Swarm,
    ) -> Result<SliceServer> {
        let encoded: Arc<Vec<Vec<u8>>> = Arc::new(
            (0..swarm.n)
                .map(|i| wire::encode(&AgentSlice::of(swarm, i)))
                .collect(),
        );
        let keys_for = keys.clone();
        let all = keys.all_slices();
        let queryable = session
            .declare_queryable(all.clone())
            .callback(move |query| {
                let key = query.key_expr().as_str().to_owned();
                let id = parse_slice_key(&key).filter(|&id| id <= encoded.len());
                // Reply on the agent's own key (not the query's), as zenoh advises.
                let result = match id {
                    Some(id) => query
                        .reply(keys_for.slice(id), encoded[id - 1].clone())
                        .wait(),
                    None => query
                        .reply_err(format!(
                            "{} {key} (agents are 1..={})",
                            common::keys::SLICE_REFUSAL,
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
