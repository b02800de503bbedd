//! The messages of `scene` agree with the schemas of `schemas`: every field a
//! message has is in its schema, of the schema's type, and every required field
//! is there (a small checker for the parts of JSON Schema the schemas use).

use foxglove_live::scene::{self, Color, Event, LinePrimitive, Pose, PosesInFrame, Time, Vector3};
use foxglove_live::schemas::{self, Schema};
use serde_json::Value;

/// Problems of `value` against `schema`, each with its path.
fn check(value: &Value, schema: &Value, path: &str, problems: &mut Vec<String>) {
    if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
        if !options.iter().any(|o| o.get("const") == Some(value)) {
            problems.push(format!("{path}: {value} is none of {options:?}"));
        }
        return;
    }
    let ty = schema["type"]
        .as_str()
        .unwrap_or_else(|| panic!("{path}: schema without a type"));
    let fits = match ty {
        "object" => value.is_object(),
        "array" => value.is_array(),
        "number" => value.is_number(),
        "integer" => value.is_u64() || value.is_i64(),
        "string" => value.is_string(),
        "boolean" => value.is_boolean(),
        other => panic!("{path}: type {other} not handled"),
    };
    if !fits {
        problems.push(format!("{path}: {value} is not {ty}"));
        return;
    }
    if let Some(min) = schema.get("minimum").and_then(Value::as_f64) {
        if value.as_f64().unwrap() < min {
            problems.push(format!("{path}: {value} < {min}"));
        }
    }
    match ty {
        "object" => {
            let props = schema["properties"].as_object().unwrap();
            for (k, v) in value.as_object().unwrap() {
                match props.get(k) {
                    Some(s) => check(v, s, &format!("{path}.{k}"), problems),
                    None => problems.push(format!("{path}.{k}: not in the schema")),
                }
            }
            for r in schema["required"].as_array().into_iter().flatten() {
                if value.get(r.as_str().unwrap()).is_none() {
                    problems.push(format!("{path}: required {r} missing"));
                }
            }
        }
        "array" => {
            for (i, v) in value.as_array().unwrap().iter().enumerate() {
                check(v, &schema["items"], &format!("{path}[{i}]"), problems);
            }
        }
        _ => {}
    }
}

fn assert_fits<T: serde::Serialize>(message: &T, schema: &Schema) {
    let value: Value = serde_json::from_slice(&scene::to_json(message)).unwrap();
    let schema_value: Value = serde_json::from_str(&schema.data).unwrap();
    assert_eq!(schema_value["title"], schema.name);
    let mut problems = Vec::new();
    check(&value, &schema_value, schema.name, &mut problems);
    assert!(
        problems.is_empty(),
        "{}:\n{}",
        schema.name,
        problems.join("\n")
    );
}

#[test]
fn scene_updates_fit_their_schema() {
    let blue = Color::rgba(0.2, 0.4, 1.0, 1.0);
    let at = [
        Vector3::from_slice(&[1.0, 2.0]),
        Vector3::from_slice(&[-1.0, 0.5, 3.0]),
    ];
    let mut agents = scene::points(
        "agent-",
        "world",
        Time::from_ns(1_500_000_000),
        &at,
        0.2,
        blue,
    );
    assert_eq!(agents.entities[1].id, "agent-2");
    assert_eq!(agents.entities[1].spheres[0].pose.position.z, 3.0);
    let edges = LinePrimitive::segments(&[(at[0], at[1])], 2.0, blue);
    agents.entities[0].lines.push(edges);
    agents.deletions.push(scene::SceneEntityDeletion {
        timestamp: Time::default(),
        kind: 1,
        id: String::new(),
    });
    assert_fits(&agents, &schemas::scene_update());

    let poses = PosesInFrame {
        timestamp: Time::from_secs_f64(2.25),
        frame_id: "world".into(),
        poses: vec![Pose::at(at[0])],
    };
    assert_eq!(
        poses.timestamp,
        Time {
            sec: 2,
            nsec: 250_000_000
        }
    );
    assert_fits(&poses, &schemas::poses_in_frame());

    let event = Event {
        timestamp: Time::from_ns(7),
        agent: 3,
        instant: 120,
        time: 1.2,
        events: 9,
    };
    assert_fits(&event, &schemas::event());
}

#[test]
fn every_schema_is_json_schema_text() {
    let all = schemas::all();
    assert_eq!(all.len(), 3);
    for s in all {
        assert_eq!(s.encoding, "jsonschema");
        let v: Value = serde_json::from_str(&s.data).unwrap();
        assert_eq!(v["type"], "object", "{}", s.name);
    }
}

#[test]
fn times_convert_and_saturate() {
    assert_eq!(Time::from_ns(3_000_000_007), Time { sec: 3, nsec: 7 });
    assert_eq!(Time::from_secs_f64(-1.0), Time::default());
    assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
    assert_eq!(Time::from_ns(u64::MAX).sec, u32::MAX);
}
