//! The messages of `crate::schemas` as Rust values, serialized to the JSON the
//! Foxglove app reads: what a publisher builds for the positions, target,
//! edges and events channels, with a few constructors for the plane (z = 0).

use serde::{Deserialize, Serialize};

/// `time`: seconds and nanoseconds since the epoch (or since the run's start).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds (saturating at `u32::MAX` seconds).
    pub fn from_ns(ns: u64) -> Time {
        let sec = (ns / 1_000_000_000).min(u32::MAX as u64) as u32;
        Time {
            sec,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// From seconds (negative and NaN become 0).
    pub fn from_secs_f64(s: f64) -> Time {
        Time::from_ns(if s > 0.0 { (s * 1e9) as u64 } else { 0 })
    }
}

/// `duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nsec: u32,
}

/// `foxglove.Vector3` and `foxglove.Point3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3 {
    /// A point of the plane, or of space when `p` has 3 coordinates (others ignored).
    pub fn from_slice(p: &[f64]) -> Vector3 {
        let at = |i: usize| p.get(i).copied().unwrap_or(0.0);
        Vector3 {
            x: at(0),
            y: at(1),
            z: at(2),
        }
    }

    pub fn splat(v: f64) -> Vector3 {
        Vector3 { x: v, y: v, z: v }
    }
}

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    /// At `position`, not rotated.
    pub fn at(position: Vector3) -> Pose {
        Pose {
            position,
            orientation: Quaternion::default(),
        }
    }
}

/// `foxglove.Color`, components in 0..=1.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl Color {
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
        Color { r, g, b, a }
    }
}

/// `foxglove.SpherePrimitive`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpherePrimitive {
    pub pose: Pose,
    pub size: Vector3,
    pub color: Color,
}

/// `foxglove.LineType`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "u8", try_from = "u8")]
pub enum LineType {
    Strip = 0,
    Loop = 1,
    List = 2,
}

impl From<LineType> for u8 {
    fn from(t: LineType) -> u8 {
        t as u8
    }
}

impl TryFrom<u8> for LineType {
    type Error = String;
    fn try_from(v: u8) -> Result<Self, String> {
        match v {
            0 => Ok(LineType::Strip),
            1 => Ok(LineType::Loop),
            2 => Ok(LineType::List),
            _ => Err(format!("line type {v} is not 0, 1 or 2")),
        }
    }
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinePrimitive {
    #[serde(rename = "type")]
    pub kind: LineType,
    pub pose: Pose,
    pub thickness: f64,
    pub scale_invariant: bool,
    pub points: Vec<Vector3>,
    pub color: Color,
    pub colors: Vec<Color>,
    pub indices: Vec<u32>,
}

impl LinePrimitive {
    /// Segments between pairs of points (`LINE_LIST`), `thickness` in pixels.
    pub fn segments(pairs: &[(Vector3, Vector3)], thickness: f64, color: Color) -> LinePrimitive {
        LinePrimitive {
            kind: LineType::List,
            pose: Pose::default(),
            thickness,
            scale_invariant: true,
            points: pairs.iter().flat_map(|&(a, b)| [a, b]).collect(),
            color,
            colors: Vec::new(),
            indices: Vec::new(),
        }
    }
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TextPrimitive {
    pub pose: Pose,
    pub billboard: bool,
    pub font_size: f64,
    pub scale_invariant: bool,
    pub color: Color,
    pub text: String,
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValuePair {
    pub key: String,
    pub value: String,
}

/// `foxglove.SceneEntity`: what it is drawn with, in frame `frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    pub timestamp: Time,
    pub frame_id: String,
    pub id: String,
    /// Zero: until replaced.
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub metadata: Vec<KeyValuePair>,
    pub spheres: Vec<SpherePrimitive>,
    pub lines: Vec<LinePrimitive>,
    pub texts: Vec<TextPrimitive>,
}

/// `foxglove.SceneEntityDeletion`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    pub timestamp: Time,
    /// 0: the entity `id`; 1: every entity of the topic.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneUpdate {
    pub deletions: Vec<SceneEntityDeletion>,
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.PosesInFrame`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PosesInFrame {
    pub timestamp: Time,
    pub frame_id: String,
    pub poses: Vec<Pose>,
}

/// `affine_swarm.Event`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub timestamp: Time,
    /// 1-based.
    pub agent: u32,
    pub instant: u64,
    /// Run time, s.
    pub time: f64,
    /// The agent's events so far.
    pub events: u64,
}

/// Serializes a message to the bytes `Server::publish` takes.
pub fn to_json<T: Serialize>(message: &T) -> Vec<u8> {
    // Plain structs of numbers, strings and vectors: serialization cannot fail.
    serde_json::to_vec(message).unwrap_or_default()
}

/// One sphere per point, each its own entity `{prefix}{i + 1}` with a text label,
/// e.g. the agents (`agent-`) or the target formation (`target-`).
pub fn points(
    prefix: &str,
    frame_id: &str,
    timestamp: Time,
    points: &[Vector3],
    diameter: f64,
    color: Color,
) -> SceneUpdate {
    let entities = points
        .iter()
        .enumerate()
        .map(|(i, &p)| SceneEntity {
            timestamp,
            frame_id: frame_id.into(),
            id: format!("{prefix}{}", i + 1),
            spheres: vec![SpherePrimitive {
                pose: Pose::at(p),
                size: Vector3::splat(diameter),
                color,
            }],
            texts: vec![TextPrimitive {
                pose: Pose::at(Vector3 {
                    z: p.z + diameter,
                    ..p
                }),
                billboard: true,
                font_size: 12.0,
                scale_invariant: true,
                color,
                text: format!("{}", i + 1),
            }],
            ..SceneEntity::default()
        })
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}
