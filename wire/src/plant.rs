//! The external plant's messages: a measurement (plant → agent) and an input (agent →
//! plant), each an instant and a vector, in a tiny fixed layout of its own.
//!
//! Why apart from the bincode codec of `codec.rs`: a plant is written by someone else,
//! in any language (`examples/python/plant.py`), against `docs/plant.md` alone, so the
//! layout is the plainest there is — no envelope, no varints: the instant k as a
//! little-endian `u64`, then the vector as little-endian IEEE 754 `f64`s, its length
//! given by the payload's (8 + 8·len bytes). The run's `wire::VERSION` does not cover
//! it; it never changes shape.

/// Why a plant message was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlantMsgError {
    #[error("{len} bytes: a plant message is 8 + 8·{expected} bytes ({} here)", 8 + 8 * expected)]
    Length { len: usize, expected: usize },
    #[error("component {index} is not finite ({value})")]
    NotFinite { index: usize, value: String },
}

/// `k` as a little-endian u64, then `values` as little-endian f64s.
pub fn encode_plant(k: u64, values: &[f64]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 8 * values.len());
    out.extend_from_slice(&k.to_le_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The instant and the vector of `bytes`, which must hold exactly `expected`
/// components, every one finite.
pub fn decode_plant(bytes: &[u8], expected: usize) -> Result<(u64, Vec<f64>), PlantMsgError> {
    if bytes.len() != 8 + 8 * expected {
        return Err(PlantMsgError::Length {
            len: bytes.len(),
            expected,
        });
    }
    let word = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[i..i + 8]);
        b
    };
    let k = u64::from_le_bytes(word(0));
    let mut values = Vec::with_capacity(expected);
    for index in 0..expected {
        let value = f64::from_le_bytes(word(8 + 8 * index));
        if !value.is_finite() {
            return Err(PlantMsgError::NotFinite {
                index,
                value: value.to_string(),
            });
        }
        values.push(value);
    }
    Ok((k, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_refusals() {
        let bytes = encode_plant(3, &[1.5, -2.0]);
        assert_eq!(&bytes[..8], &[3, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(&bytes[8..16], &1.5f64.to_le_bytes());
        assert_eq!(decode_plant(&bytes, 2), Ok((3, vec![1.5, -2.0])));
        assert!(matches!(
            decode_plant(&bytes, 3),
            Err(PlantMsgError::Length { len: 24, .. })
        ));
        let nan = encode_plant(1, &[0.0, f64::NAN]);
        assert!(matches!(
            decode_plant(&nan, 2),
            Err(PlantMsgError::NotFinite { index: 1, .. })
        ));
    }
}
