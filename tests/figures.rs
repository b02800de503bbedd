//! The figures and `summary.md` of a run: every figure is written as a PNG of the
//! right size that is not blank (decoded here, colours counted) and as an SVG with
//! its axis labels; the summary lists the events beside the paper's counts; odd
//! data (no traces, NaN, no events) still gives figures.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use control::trace::AgentTrace;
use coordinator::figures::{write_scenario_figures, write_summary, SummaryEntry, FIGURES};
use coordinator::in_process::simulate_plan;
use design::config::Swarm;

fn config(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .join("configs")
        .join(name)
}

/// A decoded PNG, as RGB pixels.
struct Image {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

fn read_png(bytes: &[u8]) -> Result<Image, String> {
    let mut decoder = png::Decoder::new(bytes);
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => return Err(format!("colour type {other:?}")),
    };
    let rgb = buf[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok(Image {
        width: info.width as usize,
        height: info.height as usize,
        rgb,
    })
}

// ---------------------------------------------------------------------------

const LEADER_RED: [u8; 3] = [214, 39, 40];
const FOLLOWER_BLUE: [u8; 3] = [31, 119, 180];

/// Checks one PNG: signature, 1200×800, > 10 KB, many colours, ink in every quarter.
fn check_png(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 10_000,
        "{}: only {} bytes",
        path.display(),
        bytes.len()
    );
    let img = read_png(&bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!((img.width, img.height), (1200, 800), "{}", path.display());
    let colours: HashSet<[u8; 3]> = img.rgb.iter().copied().collect();
    assert!(
        colours.len() >= 8,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    // Something is drawn in each quarter of the figure (no blank half, no empty axes).
    for (qx, qy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let mut ink = 0usize;
        let mut all = 0usize;
        for y in qy * 400..(qy + 1) * 400 {
            for x in qx * 600..(qx + 1) * 600 {
                all += 1;
                if img.rgb[y * 1200 + x] != [255, 255, 255] {
                    ink += 1;
                }
            }
        }
        let frac = ink as f64 / all as f64;
        assert!(
            frac > 0.005,
            "{}: quarter ({qx}, {qy}) is blank ({frac:.4})",
            path.display()
        );
    }
    img
}

fn has_colour(img: &Image, c: [u8; 3]) -> bool {
    img.rgb.iter().filter(|p| **p == c).count() > 20
}

/// Checks one SVG: XML-ish, > 5 KB, holds every text of `texts`.
fn check_svg(path: &Path, texts: &[&str]) {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        s.len() > 5_000,
        "{}: only {} bytes",
        path.display(),
        s.len()
    );
    let head = s.trim_start();
    assert!(
        head.starts_with("<svg") || head.starts_with("<?xml"),
        "{}: not an SVG",
        path.display()
    );
    assert!(
        s.trim_end().ends_with("</svg>"),
        "{}: no </svg>",
        path.display()
    );
    assert!(
        s.contains("width=\"1200\"") && s.contains("height=\"800\""),
        "{}: size",
        path.display()
    );
    for t in texts {
        assert!(s.contains(t), "{}: no text {t:?}", path.display());
    }
}

/// Simulates the `nominal` scenario of `cfg`, writes its figures and the summary,
/// and checks them all.
fn nominal_case(cfg: &str, observer: bool) {
    let swarm = Swarm::load(&config(cfg)).expect("config");
    let plan = swarm.plans("nominal").expect("plan").remove(0);
    let sim = simulate_plan(&swarm, &plan).expect("simulate");
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().join(&plan.name);

    let started = Instant::now();
    let figures =
        write_scenario_figures(&dir, &swarm, &plan, &sim.report, &sim.traces).expect("figures");
    let took = started.elapsed();
    eprintln!(
        "{cfg}: {} figure files in {:.2} s",
        figures.len(),
        took.as_secs_f64()
    );

    // Every stem as PNG and SVG, in `dir`, nothing else.
    assert_eq!(figures.len(), 2 * FIGURES.len());
    for stem in FIGURES {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{stem}.{ext}"));
            assert!(figures.contains(&p), "{} not returned", p.display());
            assert!(p.is_file(), "{} not written", p.display());
        }
    }

    for stem in FIGURES {
        let img = check_png(&dir.join(format!("{stem}.png")));
        if stem == "trajectories" || stem == "events" || stem == "event-counts" {
            assert!(has_colour(&img, LEADER_RED), "{stem}.png: no leader colour");
            assert!(
                has_colour(&img, FOLLOWER_BLUE),
                "{stem}.png: no follower colour"
            );
        }
    }
    let mut error_texts = vec!["time (s)", "leaders", "‖pᵢ − p*ᵢ‖"];
    if observer {
        error_texts.extend(["observer errors", "‖δᵢ‖", "‖ηᵢ‖"]);
    } else {
        error_texts.push("‖ξᵢ‖");
    }
    check_svg(&dir.join("errors.svg"), &error_texts);
    check_svg(
        &dir.join("trajectories.svg"),
        &[
            "x (m)",
            "y (m)",
            "x–y plane",
            "nominal formation",
            "target = nominal formation",
            "agent 1 (leader)",
        ],
    );
    if !observer {
        check_svg(
            &dir.join("trajectories.svg"),
            &["z (m)", "x–z plane", "y–z plane"],
        );
    }
    check_svg(
        &dir.join("events.svg"),
        &[
            "time (s)",
            "agent",
            "1 leader",
            &format!("{}", sim.report.agents[0].events),
        ],
    );
    check_svg(
        &dir.join("adaptive.svg"),
        &["time (s)", "γᵢ", "φᵢ", "ϕᵢ", "dᵢ"],
    );
    check_svg(
        &dir.join("event-counts.svg"),
        &["events (count)", "agent", "paper (Table", "event rate (%)"],
    );

    // summary.md: the table beside the paper's counts, the errors, working links.
    let summary = write_summary(
        out.path(),
        &swarm,
        &[SummaryEntry {
            report: sim.report.clone(),
            figures: figures.clone(),
        }],
    )
    .expect("summary");
    assert_eq!(summary, out.path().join("summary.md"));
    let md = std::fs::read_to_string(&summary).expect("read summary");
    assert!(md.starts_with("# "), "no title:\n{md}");
    assert!(md.contains("## nominal"), "no section:\n{md}");
    assert!(
        md.contains("| agent | role | events | paper | rate % |"),
        "no table header:\n{md}"
    );
    let paper = swarm.scenarios[plan.segments[0].scenario]
        .paper_events
        .clone()
        .expect("paper counts");
    for (a, p) in sim.report.agents.iter().zip(&paper) {
        let role = if a.id <= swarm.leaders().count() {
            "leader"
        } else {
            "follower"
        };
        let row = format!(
            "| {} | {} | {} | {} | {:.1} |",
            a.id,
            role,
            a.events,
            p,
            100.0 * a.event_rate
        );
        assert!(md.contains(&row), "no row {row:?}:\n{md}");
    }
    assert!(
        md.contains(&format!("{:.2e}", sim.report.final_leader_error)),
        "no final error:\n{md}"
    );
    for stem in FIGURES {
        let link = format!("[{stem}](nominal/{stem}.png)");
        assert!(md.contains(&link), "no link {link}:\n{md}");
    }
    // Every link target exists relative to `out`.
    for target in md.split("](").skip(1).filter_map(|s| s.split(')').next()) {
        assert!(out.path().join(target).is_file(), "dangling link {target}");
    }
    assert!(took.as_secs_f64() < 20.0, "figures took {took:?}");

    keep(cfg, figures.iter().chain([&summary]));
}

/// With `FIGURES_KEEP` set, copies `files` to `$TMPDIR/affine-swarm-figures/<name>/`
/// to be looked at.
fn keep<'a>(name: &str, files: impl IntoIterator<Item = &'a PathBuf>) {
    if std::env::var_os("FIGURES_KEEP").is_none() {
        return;
    }
    let dir = std::env::temp_dir().join("affine-swarm-figures").join(name);
    let _ = std::fs::create_dir_all(&dir);
    for f in files {
        if let Some(n) = f.file_name() {
            let _ = std::fs::copy(f, dir.join(n));
        }
    }
    eprintln!("kept in {}", dir.display());
}

#[test]
fn case1_state_nominal_figures() {
    nominal_case("case1-state.toml", false);
}

#[test]
fn case2_output_nominal_figures() {
    nominal_case("case2-output.toml", true);
}

/// No traces, NaN and infinite values, zero events, no paper counts: figures still
/// come out, of the right size, and nothing panics.
#[test]
fn odd_data_still_gives_figures() {
    let swarm = Swarm::load(&config("case2-output.toml")).expect("config");
    let mut plan = swarm.plans("nominal").expect("plan").remove(0);
    plan.steps = 40;
    let sim = simulate_plan(&swarm, &plan).expect("simulate");
    let out = tempfile::tempdir().expect("tempdir");

    // No traces at all, no events, no paper counts.
    let mut report = sim.report.clone();
    for a in &mut report.agents {
        a.events = 0;
        a.event_rate = 0.0;
        a.paper_events = None;
    }
    let empty = out.path().join("empty");
    let figs = write_scenario_figures(&empty, &swarm, &plan, &report, &[]).expect("empty traces");
    keep("empty", &figs);
    for f in figs
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let img = read_png(&std::fs::read(f).unwrap()).unwrap();
        assert_eq!((img.width, img.height), (1200, 800));
    }

    // NaN, infinities, zeros, and traces of different lengths.
    let mut traces: Vec<AgentTrace> = sim.traces.clone();
    for (i, t) in traces.iter_mut().enumerate() {
        let d = t.d;
        for v in t.p.iter_mut().skip(5 * d).take(d) {
            *v = f64::NAN;
        }
        if i == 1 {
            t.p.iter_mut().for_each(|v| *v = 0.0);
            t.z.iter_mut().for_each(|v| *v = 0.0);
        }
        if i == 2 {
            t.p.truncate(3 * d);
            t.event.truncate(7);
        }
        if let Some(a) = t.adaptive.get_mut(3) {
            *a = f64::INFINITY;
        }
        t.event.iter_mut().for_each(|e| *e = false);
    }
    let odd = out.path().join("odd");
    let figs = write_scenario_figures(&odd, &swarm, &plan, &report, &traces).expect("odd traces");
    assert_eq!(figs.len(), 2 * FIGURES.len());
    for f in &figs {
        assert!(f.is_file(), "{} missing", f.display());
    }
    keep("odd", &figs);

    let summary = write_summary(
        out.path(),
        &swarm,
        &[SummaryEntry {
            report,
            figures: figs,
        }],
    )
    .expect("summary");
    let md = std::fs::read_to_string(summary).unwrap();
    assert!(md.contains("| 1 | leader | 0 | – | 0.0 |"), "{md}");
    assert!(md.contains("[trajectories](odd/trajectories.png)"), "{md}");
}

/// A maneuver (targets switching mid-run): the switches are marked, the target is
/// the last scenario's, and the summary has no paper counts to show.
#[test]
fn maneuver_figures_mark_the_switches() {
    let swarm = Swarm::load(&config("case1-state.toml")).expect("config");
    let plan = swarm.plans("tour").expect("plan").remove(0);
    assert!(plan.segments.len() > 1);
    let sim = simulate_plan(&swarm, &plan).expect("simulate");
    let out = tempfile::tempdir().expect("tempdir");
    let dir = out.path().join(&plan.name);
    let figures =
        write_scenario_figures(&dir, &swarm, &plan, &sim.report, &sim.traces).expect("figures");
    for stem in FIGURES {
        check_png(&dir.join(format!("{stem}.png")));
    }
    check_svg(&dir.join("errors.svg"), &["target switch", "time (s)"]);
    check_svg(
        &dir.join("trajectories.svg"),
        &["target: scale-up", "nominal formation"],
    );
    let md = std::fs::read_to_string(
        write_summary(
            out.path(),
            &swarm,
            &[SummaryEntry {
                report: sim.report.clone(),
                figures: figures.clone(),
            }],
        )
        .expect("summary"),
    )
    .unwrap();
    assert!(md.contains("## tour"), "{md}");
    assert!(
        md.contains(&format!(
            "| 1 | leader | {} | – |",
            sim.report.agents[0].events
        )),
        "{md}"
    );
    keep("tour", &figures);
}

/// The checks above can fail: a flat white PNG of the right size decodes, and is
/// rejected as blank.
#[test]
fn a_blank_png_is_rejected() {
    let (w, h) = (1200u32, 800u32);
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().expect("PNG header");
        writer
            .write_image_data(&vec![255u8; (3 * w * h) as usize])
            .expect("PNG data");
    }
    let img = read_png(&png_bytes).expect("decodes");
    assert_eq!((img.width, img.height), (w as usize, h as usize));
    assert!(img.rgb.iter().all(|p| *p == [255, 255, 255]));
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("blank.png");
    std::fs::write(&path, &png_bytes).unwrap();
    let caught = std::panic::catch_unwind(|| {
        check_png(&path);
    });
    assert!(caught.is_err(), "a blank PNG passed the checks");
}
