//! The JSON messages of the decoded channels: `foxglove.SceneUpdate`s of the agents'
//! positions, the target formation and the graph's edges, the events, and an agent's
//! state row.
//!
//! Why this exists: the writer thread turns the plain data a producer hands over into
//! these bytes, so the run's threads never serialize; the shapes follow
//! `schemas.rs`, every field Foxglove requires present.

use serde::Serialize;

use crate::meta::{Point, StateRow};

#[derive(Serialize)]
struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn of_ns(ns: u64) -> Time {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Serialize)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl Vec3 {
    fn of(p: &Point) -> Vec3 {
        Vec3 {
            x: p[0],
            y: p[1],
            z: p[2],
        }
    }
}

#[derive(Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Serialize)]
struct Pose {
    position: Vec3,
    orientation: Quaternion,
}

impl Pose {
    fn at(p: &Point) -> Pose {
        Pose {
            position: Vec3::of(p),
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
        }
    }
}

/// An RGBA colour, each in 0..=1.
#[derive(Serialize, Clone, Copy)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

/// Leaders red, followers blue, targets translucent green, edges grey.
pub const LEADER: Color = Color {
    r: 0.85,
    g: 0.2,
    b: 0.15,
    a: 1.0,
};
pub const FOLLOWER: Color = Color {
    r: 0.15,
    g: 0.4,
    b: 0.85,
    a: 1.0,
};
pub const TARGET: Color = Color {
    r: 0.2,
    g: 0.7,
    b: 0.3,
    a: 0.4,
};
pub const EDGE: Color = Color {
    r: 0.5,
    g: 0.5,
    b: 0.5,
    a: 0.8,
};

#[derive(Serialize)]
struct Sphere {
    pose: Pose,
    size: Vec3,
    color: Color,
}

#[derive(Serialize)]
struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vec3>,
    color: Color,
    colors: [Color; 0],
    indices: [u32; 0],
}

#[derive(Serialize)]
struct KeyValue {
    key: &'static str,
    value: String,
}

#[derive(Serialize)]
struct Entity<'a> {
    timestamp: Time,
    frame_id: &'a str,
    id: String,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: [u8; 0],
    cubes: [u8; 0],
    spheres: Vec<Sphere>,
    cylinders: [u8; 0],
    lines: Vec<Line>,
    triangles: [u8; 0],
    texts: [u8; 0],
    models: [u8; 0],
}

impl<'a> Entity<'a> {
    fn new(log_ns: u64, frame_id: &'a str, id: String) -> Entity<'a> {
        Entity {
            timestamp: Time::of_ns(log_ns),
            frame_id,
            id,
            lifetime: Time { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: Vec::new(),
            arrows: [],
            cubes: [],
            spheres: Vec::new(),
            cylinders: [],
            lines: Vec::new(),
            triangles: [],
            texts: [],
            models: [],
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate<'a> {
    deletions: [u8; 0],
    entities: Vec<Entity<'a>>,
}

fn sphere(p: &Point, radius: f64, color: Color) -> Sphere {
    let d = 2.0 * radius;
    Sphere {
        pose: Pose::at(p),
        size: Vec3 { x: d, y: d, z: d },
        color,
    }
}

/// One entity per agent (`agent-<id>`, with its id in the metadata), a sphere at its
/// position coloured by `color_of`.
pub fn positions(
    log_ns: u64,
    frame_id: &str,
    radius: f64,
    points: &[(u32, Point)],
    color_of: impl Fn(u32) -> Color,
) -> serde_json::Result<Vec<u8>> {
    let entities = points
        .iter()
        .map(|(id, p)| {
            let mut e = Entity::new(log_ns, frame_id, format!("agent-{id}"));
            e.metadata.push(KeyValue {
                key: "agent",
                value: id.to_string(),
            });
            e.spheres.push(sphere(p, radius, color_of(*id)));
            e
        })
        .collect();
    serde_json::to_vec(&SceneUpdate {
        deletions: [],
        entities,
    })
}

/// One entity `targets` with a translucent sphere at every agent's target.
pub fn targets(
    log_ns: u64,
    frame_id: &str,
    radius: f64,
    points: &[(u32, Point)],
) -> serde_json::Result<Vec<u8>> {
    let mut e = Entity::new(log_ns, frame_id, "targets".to_owned());
    e.spheres = points
        .iter()
        .map(|(_, p)| sphere(p, radius, TARGET))
        .collect();
    serde_json::to_vec(&SceneUpdate {
        deletions: [],
        entities: vec![e],
    })
}

/// One entity `edges` with one line list: a segment per edge (i, j) between the
/// points given for i and j (edges whose ends have no point are left out).
pub fn edges(
    log_ns: u64,
    frame_id: &str,
    thickness: f64,
    edges: &[(u32, u32)],
    at: &[(u32, Point)],
) -> serde_json::Result<Vec<u8>> {
    let point = |id: u32| at.iter().find(|(i, _)| *i == id).map(|(_, p)| p);
    let mut points = Vec::with_capacity(2 * edges.len());
    for &(i, j) in edges {
        if let (Some(a), Some(b)) = (point(i), point(j)) {
            points.push(Vec3::of(a));
            points.push(Vec3::of(b));
        }
    }
    let mut e = Entity::new(log_ns, frame_id, "edges".to_owned());
    e.lines.push(Line {
        kind: 2,
        pose: Pose::at(&[0.0; 3]),
        thickness,
        scale_invariant: false,
        points,
        color: EDGE,
        colors: [],
        indices: [],
    });
    serde_json::to_vec(&SceneUpdate {
        deletions: [],
        entities: vec![e],
    })
}

#[derive(Serialize)]
struct Event {
    agent: u32,
    k: u64,
    t: f64,
}

/// `{"agent", "k", "t"}`.
pub fn event(agent: u32, k: u64, t: f64) -> serde_json::Result<Vec<u8>> {
    serde_json::to_vec(&Event { agent, k, t })
}

/// `{"k", "t", "p", ["z",] ["y",] the named scalars…, "events"}` (NaN as null).
pub fn state(row: &StateRow) -> serde_json::Result<Vec<u8>> {
    use serde::ser::SerializeMap;
    struct Row<'a>(&'a StateRow);
    impl Serialize for Row<'_> {
        fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let r = self.0;
            let mut m = s.serialize_map(None)?;
            m.serialize_entry("k", &r.k)?;
            m.serialize_entry("t", &r.t)?;
            m.serialize_entry("p", &r.p)?;
            if !r.z.is_empty() {
                m.serialize_entry("z", &r.z)?;
            }
            if !r.y.is_empty() {
                m.serialize_entry("y", &r.y)?;
            }
            for (name, v) in &r.named {
                m.serialize_entry(name, v)?;
            }
            m.serialize_entry("events", &r.events)?;
            m.end()
        }
    }
    serde_json::to_vec(&Row(row))
}
