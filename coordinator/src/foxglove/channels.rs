//! What `--foxglove` publishes, as Foxglove messages built from the live view's
//! data: the agents' positions (spheres, leaders orange, followers blue), the
//! target formation in force (rings), the graph's edges between the agents'
//! current positions (lines) and one `affine_swarm.Event` per event heard. Pure:
//! given a [`Layout`] and a [`Frame`] it returns JSON bytes, so the tests check
//! them without a socket.
//!
//! Why this exists: the web page draws the same things from the same frames; this
//! file is the translation into Foxglove's schemas, kept apart from the server and
//! the loop that paces it (`mod.rs`).

use foxglove_live::scene::{
    self, Color, LinePrimitive, Pose, SceneEntity, SceneEntityDeletion, SceneUpdate,
    SpherePrimitive, Time, Vector3,
};
use foxglove_live::{schemas, ChannelId, Server};

use crate::web::layout::Layout;
use crate::web::live::EventSeen;
use crate::web::state::Frame;

/// The frame every scene entity is drawn in (the plane of the formation).
pub const FRAME_ID: &str = "formation";

pub const POSITIONS: &str = "/swarm/positions";
pub const TARGETS: &str = "/swarm/targets";
pub const EDGES: &str = "/swarm/edges";
pub const EVENTS: &str = "/swarm/events";

const LEADER: Color = Color::rgba(1.0, 0.55, 0.1, 1.0);
const FOLLOWER: Color = Color::rgba(0.2, 0.45, 1.0, 1.0);
const TARGET: Color = Color::rgba(0.2, 0.8, 0.3, 0.35);
const EDGE: Color = Color::rgba(0.6, 0.6, 0.6, 0.8);

/// The advertised channels.
#[derive(Debug, Clone, Copy)]
pub struct Channels {
    pub positions: ChannelId,
    pub targets: ChannelId,
    pub edges: ChannelId,
    pub events: ChannelId,
}

impl Channels {
    pub fn advertise(server: &Server) -> Channels {
        let scene = schemas::scene_update();
        Channels {
            positions: server.advertise_schema(POSITIONS, &scene),
            targets: server.advertise_schema(TARGETS, &scene),
            edges: server.advertise_schema(EDGES, &scene),
            events: server.advertise_schema(EVENTS, &schemas::event()),
        }
    }
}

/// The diameter of an agent's sphere: 4 % of the nominal formation's extent.
pub fn sphere_size(layout: &Layout) -> f64 {
    let extent = |c: usize| {
        let (lo, hi) = layout
            .nominal
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[c]), hi.max(p[c]))
            });
        if hi > lo {
            hi - lo
        } else {
            0.0
        }
    };
    let size = 0.04 * extent(0).max(extent(1));
    if size.is_finite() && size > 0.0 {
        size
    } else {
        0.1
    }
}

fn point(p: [f64; 2]) -> Vector3 {
    Vector3::from_slice(&p)
}

/// The agents' positions shown (`None`: not heard yet), 0-based.
fn positions(frame: &Frame) -> Vec<Option<[f64; 2]>> {
    frame
        .x
        .iter()
        .zip(&frame.y)
        .map(|(x, y)| Some([(*x)?, (*y)?]))
        .collect()
}

fn entity(id: String, time: Time) -> SceneEntity {
    SceneEntity {
        timestamp: time,
        frame_id: FRAME_ID.into(),
        id,
        ..SceneEntity::default()
    }
}

/// Every agent heard so far as a sphere `agent-<id>`, with its id and event count
/// as a label and its figures as metadata.
pub fn positions_message(layout: &Layout, frame: &Frame, time: Time) -> Vec<u8> {
    let size = sphere_size(layout);
    let entities = positions(frame)
        .into_iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let p = point(p?);
            let leader = layout.leader.get(i).copied().unwrap_or(false);
            let color = if leader { LEADER } else { FOLLOWER };
            let events = frame.events.get(i).copied().unwrap_or(0);
            let mut e = entity(format!("agent-{}", i + 1), time);
            e.spheres = vec![SpherePrimitive {
                pose: Pose::at(p),
                size: Vector3::splat(size),
                color,
            }];
            e.texts = vec![scene::TextPrimitive {
                pose: Pose::at(Vector3 { z: size, ..p }),
                billboard: true,
                font_size: 12.0,
                scale_invariant: true,
                color,
                text: format!("{} ({events})", i + 1),
            }];
            e.metadata = vec![
                kv("role", if leader { "leader" } else { "follower" }),
                kv("events", &events.to_string()),
                kv(
                    "alive",
                    &frame.alive.get(i).copied().unwrap_or(false).to_string(),
                ),
            ];
            Some(e)
        })
        .collect();
    scene::to_json(&SceneUpdate {
        deletions: Vec::new(),
        entities,
    })
}

fn kv(key: &str, value: &str) -> scene::KeyValuePair {
    scene::KeyValuePair {
        key: key.into(),
        value: value.into(),
    }
}

/// The target formation of segment `segment` (its scenario's Γaᵢ + b) as faint
/// spheres, one entity `targets` (replacing the previous segment's).
pub fn targets_message(layout: &Layout, segment: usize, time: Time) -> Vec<u8> {
    let size = sphere_size(layout) * 1.6;
    let mut e = entity("targets".into(), time);
    if let Some(seg) = layout.segments.get(segment) {
        e.spheres = seg
            .targets
            .iter()
            .map(|&t| SpherePrimitive {
                pose: Pose::at(point(t)),
                size: Vector3::splat(size),
                color: TARGET,
            })
            .collect();
        e.metadata = vec![kv("scenario", &seg.scenario)];
    }
    scene::to_json(&SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: time,
            kind: 1,
            id: String::new(),
        }],
        entities: vec![e],
    })
}

/// The graph's edges between the agents' current positions (those heard), one
/// entity `edges` of line segments.
pub fn edges_message(layout: &Layout, frame: &Frame, time: Time) -> Vec<u8> {
    let at = positions(frame);
    let pos = |id: usize| at.get(id.wrapping_sub(1)).copied().flatten().map(point);
    let pairs: Vec<(Vector3, Vector3)> = layout
        .edges
        .iter()
        .filter_map(|&[a, b]| Some((pos(a)?, pos(b)?)))
        .collect();
    let mut e = entity("edges".into(), time);
    e.lines = vec![LinePrimitive::segments(&pairs, 1.5, EDGE)];
    scene::to_json(&SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    })
}

/// One event: its agent, instant, run time (instant × dt) and running count.
pub fn event_message(layout: &Layout, event: &EventSeen, time: Time) -> Vec<u8> {
    scene::to_json(&scene::Event {
        timestamp: time,
        agent: event.agent as u32,
        instant: event.instant,
        time: event.instant as f64 * layout.dt,
        events: event.events,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use serde_json::Value;

    use super::*;
    use crate::web::state::WebState;

    fn state() -> WebState {
        crate::web::state::tests::state("nominal")
    }

    fn json(bytes: &[u8]) -> Value {
        serde_json::from_slice(bytes).unwrap()
    }

    #[test]
    fn positions_edges_targets_and_events_fit_what_foxglove_reads() {
        let mut s = state();
        s.on_sample(1, 3, false, 1, &[1.0, 2.0, 0.0], 0.0);
        s.on_sample(2, 3, false, 4, &[3.0, 5.0, 0.0], 0.0);
        let frame = s.frame(0.0, 0, 33);
        let layout = Arc::clone(&s.layout);
        let t = Time::from_ns(1_500_000_000);

        let p = json(&positions_message(&layout, &frame, t));
        let entities = p["entities"].as_array().unwrap();
        assert_eq!(entities.len(), 2, "only the agents heard");
        assert_eq!(entities[1]["id"], "agent-2");
        assert_eq!(entities[1]["frame_id"], FRAME_ID);
        assert_eq!(entities[1]["spheres"][0]["pose"]["position"]["y"], 5.0);
        assert_eq!(entities[1]["texts"][0]["text"], "2 (4)");
        assert_eq!(entities[0]["timestamp"]["sec"], 1);

        let e = json(&edges_message(&layout, &frame, t));
        let points = e["entities"][0]["lines"][0]["points"].as_array().unwrap();
        let joined = layout
            .edges
            .iter()
            .filter(|[a, b]| *a <= 2 && *b <= 2)
            .count();
        assert_eq!(points.len(), 2 * joined);

        let g = json(&targets_message(&layout, 0, t));
        assert_eq!(
            g["entities"][0]["spheres"].as_array().unwrap().len(),
            layout.n
        );
        assert_eq!(g["entities"][0]["metadata"][0]["value"], "nominal");

        let seen = EventSeen {
            agent: 2,
            instant: 40,
            events: 4,
        };
        let v = json(&event_message(&layout, &seen, t));
        assert_eq!(
            (v["agent"].as_u64(), v["events"].as_u64()),
            (Some(2), Some(4))
        );
        assert!((v["time"].as_f64().unwrap() - 40.0 * layout.dt).abs() < 1e-12);
    }
}
