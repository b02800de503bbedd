//! The codec every message goes through: bincode 2 in its standard configuration
//! behind a size limit, with a version byte in front of every message.
//!
//! Why this exists: one place decides how a message becomes bytes, so a change of
//! codec or version touches this file alone, and every decoder rejects the same
//! things — unknown versions, trailing bytes, non-finite numbers (`docs/wire.md`
//! spells the layout out byte by byte).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Version of the wire format; bumped on any incompatible change.
pub const VERSION: u8 = 8;

/// Largest message accepted (1 MiB): bounds allocation on hostile input.
const LIMIT: usize = 1 << 20;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<LIMIT>()
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("cannot decode: {0}")]
    Decode(String),
    #[error("{0} trailing bytes after the message")]
    TrailingBytes(usize),
    #[error("wire version {found}, expected {VERSION}")]
    Version { found: u8 },
    #[error("{field} has {found} entries, expected {expected}")]
    Length {
        field: &'static str,
        found: usize,
        expected: usize,
    },
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    #[error("{0}")]
    Invalid(String),
}

#[derive(Serialize, Deserialize)]
struct Envelope<T> {
    version: u8,
    body: T,
}

#[derive(Deserialize)]
struct VersionOnly {
    version: u8,
}

/// Encodes a message with its version byte.
pub fn encode<T: Serialize>(body: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(
        Envelope {
            version: VERSION,
            body,
        },
        config(),
    )
    // Encoding plain data into a Vec cannot fail except beyond LIMIT, which no
    // message of this project reaches.
    .unwrap_or_default()
}

pub(crate) fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, WireError> {
    // Check the version first so an old peer gets a clear error, not a garbled decode.
    let (v, _): (VersionOnly, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| WireError::Decode(e.to_string()))?;
    if v.version != VERSION {
        return Err(WireError::Version { found: v.version });
    }
    let (env, used): (Envelope<T>, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| WireError::Decode(e.to_string()))?;
    if used != bytes.len() {
        return Err(WireError::TrailingBytes(bytes.len() - used));
    }
    Ok(env.body)
}

pub(crate) fn finite(field: &'static str, xs: &[f64]) -> Result<(), WireError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(WireError::NonFinite(field))
    }
}

pub(crate) fn length(field: &'static str, xs: &[f64], expected: usize) -> Result<(), WireError> {
    if xs.len() == expected {
        Ok(())
    } else {
        Err(WireError::Length {
            field,
            found: xs.len(),
            expected,
        })
    }
}
