//! Round trips and rejections of the run's messages.

use super::*;
use crate::codec::encode;

fn sample() -> SampleMsg {
    SampleMsg {
        agent: 3,
        instant: 17,
        initial: false,
        events: 4,
        sent_unix_ns: 1,
        state: vec![1.0, -2.5, 3.0],
        comp: vec![0.1, 0.2, 0.3],
    }
}

#[test]
fn sample_round_trip_is_exact() {
    let s = sample();
    let bytes = encode(&s);
    assert_eq!(decode_sample(&bytes, 3, 3).unwrap(), s);
}

#[test]
fn rejects_trailing_bytes() {
    let mut bytes = encode(&sample());
    bytes.push(0);
    assert_eq!(
        decode_sample(&bytes, 3, 3),
        Err(WireError::TrailingBytes(1))
    );
}

#[test]
fn rejects_wrong_length() {
    let bytes = encode(&sample());
    assert!(matches!(
        decode_sample(&bytes, 4, 3),
        Err(WireError::Length {
            field: "state",
            found: 3,
            expected: 4
        })
    ));
}

#[test]
fn rejects_non_finite() {
    let mut s = sample();
    s.comp[1] = f64::NAN;
    assert_eq!(
        decode_sample(&encode(&s), 3, 3),
        Err(WireError::NonFinite("comp"))
    );
}

#[test]
fn rejects_unknown_version() {
    let mut bytes = encode(&sample());
    bytes[0] = 9;
    assert_eq!(
        decode_sample(&bytes, 3, 3),
        Err(WireError::Version { found: 9 })
    );
}

#[test]
fn rejects_garbage_and_truncation() {
    assert!(decode_sample(b"", 3, 3).is_err());
    assert!(decode_sample(&[1, 255, 255, 255, 255, 255], 3, 3).is_err());
    let bytes = encode(&sample());
    assert!(decode_sample(&bytes[..bytes.len() - 1], 3, 3).is_err());
    assert!(decode_control(&bytes).is_err() || decode_status(&bytes).is_err());
}

#[test]
fn control_and_status_round_trip() {
    let c = Control::Step {
        k: 5,
        triggered: vec![1, 7],
        target_epoch: 0,
    };
    assert_eq!(decode_control(&encode(&c)).unwrap(), c);
    let s = Status::StepDone {
        k: 5,
        triggered: true,
    };
    assert_eq!(decode_status(&encode(&s)).unwrap(), s);
}
