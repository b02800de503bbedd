//! JSON schemas (`jsonschema` encoding) of the channels the swarm publishes: the
//! subsets of Foxglove's `foxglove.SceneUpdate` and `foxglove.PosesInFrame` that
//! `crate::scene` writes, and the swarm's own `affine_swarm.Event`. Written here
//! from the field names of Foxglove's message reference, so that a live server and
//! an MCAP file can describe their channels alike.

use serde_json::{json, Value};

/// A channel's schema: its name, encoding and text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schema {
    /// e.g. `foxglove.SceneUpdate`: the Foxglove app picks its panels by it.
    pub name: &'static str,
    /// `jsonschema`.
    pub encoding: &'static str,
    /// The schema, as JSON text.
    pub data: String,
}

impl Schema {
    fn json(name: &'static str, value: Value) -> Schema {
        Schema {
            name,
            encoding: "jsonschema",
            data: value.to_string(),
        }
    }
}

fn object(title: &str, properties: Value, required: &[&str]) -> Value {
    json!({ "title": title, "type": "object", "properties": properties, "required": required })
}

fn number() -> Value {
    json!({ "type": "number" })
}

fn array(items: Value) -> Value {
    json!({ "type": "array", "items": items })
}

fn time() -> Value {
    let sec = json!({ "type": "integer", "minimum": 0 });
    let nsec = json!({ "type": "integer", "minimum": 0, "maximum": 999_999_999 });
    object(
        "time",
        json!({ "sec": sec, "nsec": nsec }),
        &["sec", "nsec"],
    )
}

fn duration() -> Value {
    let nsec = json!({ "type": "integer", "minimum": 0, "maximum": 999_999_999 });
    object(
        "duration",
        json!({ "sec": { "type": "integer" }, "nsec": nsec }),
        &["sec", "nsec"],
    )
}

fn xyz(title: &str) -> Value {
    let p = json!({ "x": number(), "y": number(), "z": number() });
    object(title, p, &["x", "y", "z"])
}

fn quaternion() -> Value {
    let p = json!({ "x": number(), "y": number(), "z": number(), "w": number() });
    object("foxglove.Quaternion", p, &["x", "y", "z", "w"])
}

fn pose() -> Value {
    let p = json!({ "position": xyz("foxglove.Vector3"), "orientation": quaternion() });
    object("foxglove.Pose", p, &["position", "orientation"])
}

fn color() -> Value {
    let p = json!({ "r": number(), "g": number(), "b": number(), "a": number() });
    object("foxglove.Color", p, &["r", "g", "b", "a"])
}

fn sphere() -> Value {
    let p = json!({ "pose": pose(), "size": xyz("foxglove.Vector3"), "color": color() });
    object("foxglove.SpherePrimitive", p, &["pose", "size", "color"])
}

fn line() -> Value {
    let kind = json!({
        "title": "foxglove.LineType",
        "oneOf": [
            { "title": "LINE_STRIP", "const": 0 },
            { "title": "LINE_LOOP", "const": 1 },
            { "title": "LINE_LIST", "const": 2 },
        ]
    });
    let p = json!({
        "type": kind,
        "pose": pose(),
        "thickness": number(),
        "scale_invariant": { "type": "boolean" },
        "points": array(xyz("foxglove.Point3")),
        "color": color(),
        "colors": array(color()),
        "indices": array(json!({ "type": "integer", "minimum": 0 })),
    });
    let required = [
        "type",
        "pose",
        "thickness",
        "scale_invariant",
        "points",
        "color",
        "colors",
        "indices",
    ];
    object("foxglove.LinePrimitive", p, &required)
}

fn text() -> Value {
    let p = json!({
        "pose": pose(),
        "billboard": { "type": "boolean" },
        "font_size": number(),
        "scale_invariant": { "type": "boolean" },
        "color": color(),
        "text": { "type": "string" },
    });
    let required = [
        "pose",
        "billboard",
        "font_size",
        "scale_invariant",
        "color",
        "text",
    ];
    object("foxglove.TextPrimitive", p, &required)
}

fn key_value() -> Value {
    let p = json!({ "key": { "type": "string" }, "value": { "type": "string" } });
    object("foxglove.KeyValuePair", p, &["key", "value"])
}

fn deletion() -> Value {
    let kind = json!({
        "title": "foxglove.SceneEntityDeletionType",
        "oneOf": [{ "title": "MATCHING_ID", "const": 0 }, { "title": "ALL", "const": 1 }]
    });
    let p = json!({ "timestamp": time(), "type": kind, "id": { "type": "string" } });
    object(
        "foxglove.SceneEntityDeletion",
        p,
        &["timestamp", "type", "id"],
    )
}

fn entity() -> Value {
    let p = json!({
        "timestamp": time(),
        "frame_id": { "type": "string" },
        "id": { "type": "string" },
        "lifetime": duration(),
        "frame_locked": { "type": "boolean" },
        "metadata": array(key_value()),
        "spheres": array(sphere()),
        "lines": array(line()),
        "texts": array(text()),
    });
    let required = [
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
    ];
    object("foxglove.SceneEntity", p, &required)
}

/// `foxglove.SceneUpdate` (entities of spheres, lines and texts; deletions): agents,
/// the target formation and the graph's edges.
pub fn scene_update() -> Schema {
    let p = json!({ "deletions": array(deletion()), "entities": array(entity()) });
    Schema::json(
        "foxglove.SceneUpdate",
        object("foxglove.SceneUpdate", p, &["deletions", "entities"]),
    )
}

/// `foxglove.PosesInFrame`: every agent's position as one array of poses.
pub fn poses_in_frame() -> Schema {
    let p =
        json!({ "timestamp": time(), "frame_id": { "type": "string" }, "poses": array(pose()) });
    let value = object(
        "foxglove.PosesInFrame",
        p,
        &["timestamp", "frame_id", "poses"],
    );
    Schema::json("foxglove.PosesInFrame", value)
}

/// `affine_swarm.Event`: an agent's event (it published a sample), with its running
/// count; plain JSON for the Raw Messages and Plot panels.
pub fn event() -> Schema {
    let p = json!({
        "timestamp": time(),
        "agent": { "type": "integer", "minimum": 1, "description": "Agent id (1-based)" },
        "instant": { "type": "integer", "minimum": 0, "description": "Sampling instant k" },
        "time": { "type": "number", "description": "Run time, s" },
        "events": { "type": "integer", "minimum": 0, "description": "Events so far" },
    });
    let value = object(
        "affine_swarm.Event",
        p,
        &["timestamp", "agent", "instant", "time", "events"],
    );
    Schema::json("affine_swarm.Event", value)
}

/// Every schema of this module, for a writer that registers them all up front.
pub fn all() -> Vec<Schema> {
    vec![scene_update(), poses_in_frame(), event()]
}
