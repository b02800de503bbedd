//! `cargo run --release --example mcap_figure -p record -- FILE.mcap OUT.png`: a
//! recording's decoded channels read back with the mcap crate's reader and drawn —
//! every agent's track from `/swarm/positions` (leaders red, followers blue), the
//! graph's edges of the last `/swarm/edges` (grey) and the last target formation of
//! `/swarm/targets` (green rings).
//!
//! Why this exists: it shows what a viewer (Foxglove's 3D panel) gets from the file,
//! without a viewer, and it is the README's picture of a recording.

use std::collections::BTreeMap;

use plotters::prelude::*;
use record::read::McapFile;
use serde_json::Value;

/// The (x, y) of every sphere of a SceneUpdate, with its entity's id.
fn spheres(msg: &Value) -> Vec<(String, (f64, f64), [f64; 3])> {
    let mut out = Vec::new();
    for e in msg["entities"].as_array().into_iter().flatten() {
        let id = e["id"].as_str().unwrap_or_default().to_owned();
        for s in e["spheres"].as_array().into_iter().flatten() {
            let p = &s["pose"]["position"];
            let c = &s["color"];
            out.push((
                id.clone(),
                (
                    p["x"].as_f64().unwrap_or(0.0),
                    p["y"].as_f64().unwrap_or(0.0),
                ),
                [
                    c["r"].as_f64().unwrap_or(0.0),
                    c["g"].as_f64().unwrap_or(0.0),
                    c["b"].as_f64().unwrap_or(0.0),
                ],
            ));
        }
    }
    out
}

/// The segments of the line lists of a SceneUpdate.
fn segments(msg: &Value) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    for e in msg["entities"].as_array().into_iter().flatten() {
        for l in e["lines"].as_array().into_iter().flatten() {
            let pts: Vec<(f64, f64)> = l["points"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|p| {
                    (
                        p["x"].as_f64().unwrap_or(0.0),
                        p["y"].as_f64().unwrap_or(0.0),
                    )
                })
                .collect();
            out.extend(pts.chunks_exact(2).map(|s| (s[0], s[1])));
        }
    }
    out
}

/// One agent's positions in order, and its colour.
type Track = (Vec<(f64, f64)>, [f64; 3]);

/// Whatever went wrong, said.
type Failure = Box<dyn std::error::Error>;

fn main() -> Result<(), Failure> {
    let args: Vec<String> = std::env::args().collect();
    let [_, file, png] = args.as_slice() else {
        return Err("usage: mcap_figure FILE.mcap OUT.png".into());
    };
    let mcap = McapFile::open(file)?;
    let mut tracks: BTreeMap<String, Track> = BTreeMap::new();
    for m in mcap.messages("/swarm/positions")? {
        for (id, p, c) in spheres(&m.json()?) {
            let t = tracks.entry(id).or_insert((Vec::new(), c));
            t.0.push(p);
        }
    }
    let last = |topic: &str| -> Result<Option<Value>, Failure> {
        Ok(match mcap.messages(topic)?.last() {
            Some(m) => Some(m.json()?),
            None => None,
        })
    };
    let targets = last("/swarm/targets")?
        .map(|m| spheres(&m))
        .unwrap_or_default();
    let edges = last("/swarm/edges")?
        .map(|m| segments(&m))
        .unwrap_or_default();
    if tracks.is_empty() {
        return Err(format!("{file}: no /swarm/positions messages").into());
    }

    let all = tracks
        .values()
        .flat_map(|t| t.0.iter().copied())
        .chain(targets.iter().map(|t| t.1));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    // Equal scales on both axes, 5 % margins.
    let span = (x1 - x0).max(y1 - y0).max(1e-9) * 1.1;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let root = BitMapBackend::new(png, (900, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root).margin(20).build_cartesian_2d(
        cx - span / 2.0..cx + span / 2.0,
        cy - span / 2.0..cy + span / 2.0,
    )?;
    let rgb = |c: [f64; 3]| {
        RGBColor(
            (c[0] * 255.0) as u8,
            (c[1] * 255.0) as u8,
            (c[2] * 255.0) as u8,
        )
    };
    for (a, b) in &edges {
        chart.draw_series(LineSeries::new([*a, *b], RGBColor(190, 190, 190)))?;
    }
    for (track, color) in tracks.values() {
        chart.draw_series(LineSeries::new(
            track.iter().copied(),
            rgb(*color).stroke_width(2),
        ))?;
        if let Some(end) = track.last() {
            chart.draw_series([Circle::new(*end, 5, rgb(*color).filled())])?;
        }
    }
    for (_, p, _) in &targets {
        chart.draw_series([Circle::new(*p, 9, RGBColor(40, 160, 60).stroke_width(2))])?;
    }
    root.present()?;
    println!(
        "{png}: {} tracks, {} edges, {} targets from {file}",
        tracks.len(),
        edges.len(),
        targets.len()
    );
    Ok(())
}
