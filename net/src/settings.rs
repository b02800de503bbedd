//! Setting one key of a zenoh configuration, with values written as JSON5: the one
//! way every configuration of the project is built.
//!
//! Why this exists: the client, router and TLS parts (`config.rs`, `tls.rs`) all set
//! keys; this leaf is what they share, so neither calls back into the other.

use crate::NetError;

pub(crate) fn set(
    config: &mut zenoh::Config,
    key: &'static str,
    value: &str,
) -> Result<(), NetError> {
    config
        .insert_json5(key, value)
        .map_err(|e| NetError::Config {
            key,
            value: value.to_owned(),
            message: e.to_string(),
        })
}

/// `["a", "b"]` with JSON escaping of each string.
pub(crate) fn serde_json_string_list(items: &[&str]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| json_string(s)).collect();
    format!("[{}]", quoted.join(","))
}

pub(crate) fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
