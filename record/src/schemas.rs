//! The schemas a recording declares: the raw sample's (a text description of wire
//! version [`wire::VERSION`], pointing at `docs/wire.md`), the JSON Schemas of the
//! parts of Foxglove's `foxglove.SceneUpdate` that the scene channels use, and
//! plain JSON Schemas of the events and of an agent's state row.
//!
//! Why this exists: Foxglove picks its 3-D panel by the schema's name and reads the
//! message by the JSON Schema; written by hand after Foxglove's published schemas
//! (`schemas/jsonschema/SceneUpdate.json` of foxglove-sdk), only the fields used
//! here, with every field Foxglove requires present in the messages.

use serde_json::{json, Value};

use crate::meta::StateRow;

/// Schema encoding of the JSON channels (MCAP's well-known name).
pub const JSONSCHEMA: &str = "jsonschema";
/// Message encoding of the JSON channels.
pub const JSON: &str = "json";
/// Message encoding of the raw samples: bincode 2, standard configuration.
pub const BINCODE: &str = "bincode";
/// Schema encoding of the raw samples' description (plain UTF-8 text).
pub const TEXT: &str = "text";
/// Name of Foxglove's scene schema.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
/// Name of the events' schema.
pub const EVENT: &str = "affine.Event";
/// Name of the state rows' schema.
pub const AGENT_STATE: &str = "affine.AgentState";

/// `affine.SampleMsg.v<wire::VERSION>`: the name of the raw samples' schema.
pub fn sample_schema_name() -> String {
    format!("affine.SampleMsg.v{}", wire::VERSION)
}

/// The raw samples' schema: what the bytes are, and where the layout is spelt out.
pub fn sample_schema_text() -> Vec<u8> {
    format!(
        "affine-swarm SampleMsg, wire version {v}: bincode 2 (standard configuration: \
         varint integers, little-endian f64, length-prefixed sequences) of \
         {{ version: u8 = {v}, body: SampleMsg {{ agent: u32, instant: u64, initial: bool, \
         events: u64, sent_unix_ns: u64, state: Vec<f64> (length d), comp: Vec<f64> \
         (length m) }} }}, with no trailing bytes. docs/wire.md of affine-swarm spells it \
         out byte by byte; wire::decode_sample decodes it.\n",
        v = wire::VERSION
    )
    .into_bytes()
}

fn number() -> Value {
    json!({ "type": "number" })
}

fn vector3(title: &str) -> Value {
    json!({
        "title": title,
        "type": "object",
        "properties": { "x": number(), "y": number(), "z": number() },
        "required": ["x", "y", "z"]
    })
}

fn color() -> Value {
    json!({
        "title": "foxglove.Color",
        "type": "object",
        "properties": { "r": number(), "g": number(), "b": number(), "a": number() },
        "required": ["r", "g", "b", "a"]
    })
}

fn time(title: &str) -> Value {
    json!({
        "type": "object",
        "title": title,
        "properties": {
            "sec": { "type": "integer" },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
        }
    })
}

fn pose() -> Value {
    json!({
        "title": "foxglove.Pose",
        "type": "object",
        "properties": {
            "position": vector3("foxglove.Vector3"),
            "orientation": {
                "title": "foxglove.Quaternion",
                "type": "object",
                "properties": { "x": number(), "y": number(), "z": number(), "w": number() },
                "required": ["x", "y", "z", "w"]
            }
        },
        "required": ["position", "orientation"]
    })
}

/// `foxglove.SceneUpdate` with spheres and lines (the other primitive arrays are
/// declared as arrays and always sent empty).
pub fn scene_update() -> Vec<u8> {
    let sphere = json!({
        "title": "foxglove.SpherePrimitive",
        "type": "object",
        "properties": { "pose": pose(), "size": vector3("foxglove.Vector3"), "color": color() },
        "required": ["pose", "size", "color"]
    });
    let line = json!({
        "title": "foxglove.LinePrimitive",
        "type": "object",
        "properties": {
            "type": { "title": "foxglove.LineType", "type": "integer", "minimum": 0, "maximum": 2 },
            "pose": pose(),
            "thickness": number(),
            "scale_invariant": { "type": "boolean" },
            "points": { "type": "array", "items": vector3("foxglove.Point3") },
            "color": color(),
            "colors": { "type": "array", "items": color() },
            "indices": { "type": "array", "items": { "type": "integer", "minimum": 0 } }
        },
        "required": ["type", "pose", "thickness", "scale_invariant", "points", "color",
                     "colors", "indices"]
    });
    let key_value = json!({
        "title": "foxglove.KeyValuePair",
        "type": "object",
        "properties": { "key": { "type": "string" }, "value": { "type": "string" } },
        "required": ["key", "value"]
    });
    let unused = json!({ "type": "array" });
    let entity = json!({
        "title": "foxglove.SceneEntity",
        "type": "object",
        "properties": {
            "timestamp": time("time"),
            "frame_id": { "type": "string" },
            "id": { "type": "string" },
            "lifetime": time("duration"),
            "frame_locked": { "type": "boolean" },
            "metadata": { "type": "array", "items": key_value },
            "arrows": unused, "cubes": unused,
            "spheres": { "type": "array", "items": sphere },
            "cylinders": unused,
            "lines": { "type": "array", "items": line },
            "triangles": unused, "texts": unused, "models": unused
        },
        "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata",
                     "arrows", "cubes", "spheres", "cylinders", "lines", "triangles",
                     "texts", "models"]
    });
    let deletion = json!({
        "title": "foxglove.SceneEntityDeletion",
        "type": "object",
        "properties": {
            "timestamp": time("time"),
            "type": { "type": "integer", "minimum": 0, "maximum": 1 },
            "id": { "type": "string" }
        },
        "required": ["timestamp", "type", "id"]
    });
    to_bytes(json!({
        "title": SCENE_UPDATE,
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": { "type": "array", "items": deletion },
            "entities": { "type": "array", "items": entity }
        },
        "required": ["deletions", "entities"]
    }))
}

/// `affine.Event`: agent `agent` (1-based) broadcast at instant `k`, time `t` (s).
pub fn event() -> Vec<u8> {
    to_bytes(json!({
        "title": EVENT,
        "description": "An event: the agent broadcast its sample at instant k (time t, s)",
        "type": "object",
        "properties": {
            "agent": { "type": "integer", "minimum": 1 },
            "k": { "type": "integer", "minimum": 0 },
            "t": number()
        },
        "required": ["agent", "k", "t"]
    }))
}

/// `affine.AgentState` for rows shaped like `row`: `k`, `t`, the vectors it has,
/// its named scalars (null where the trace has NaN) and `events`.
pub fn agent_state(row: &StateRow) -> Vec<u8> {
    let vector = json!({ "type": "array", "items": number() });
    let mut props = serde_json::Map::new();
    props.insert("k".into(), json!({ "type": "integer", "minimum": 0 }));
    props.insert("t".into(), number());
    let mut required = vec![json!("k"), json!("t"), json!("p")];
    props.insert("p".into(), vector.clone());
    for (name, v) in [("z", &row.z), ("y", &row.y)] {
        if !v.is_empty() {
            props.insert(name.into(), vector.clone());
            required.push(json!(name));
        }
    }
    for (name, _) in &row.named {
        props.insert((*name).into(), json!({ "type": ["number", "null"] }));
        required.push(json!(name));
    }
    props.insert("events".into(), json!({ "type": "integer", "minimum": 0 }));
    required.push(json!("events"));
    to_bytes(json!({
        "title": AGENT_STATE,
        "description": "One agent's true state p, observer state z, estimate y, adaptive \
                        parameters and plant columns (the trace's names) at instant k",
        "type": "object",
        "properties": props,
        "required": required
    }))
}

fn to_bytes(v: Value) -> Vec<u8> {
    // A Value always serializes.
    serde_json::to_vec(&v).unwrap_or_default()
}
