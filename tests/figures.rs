//! The figures and `summary.md` of a run: every figure is written as a PNG of the
//! right size that is not blank (decoded here, colours counted) and as an SVG with
//! its axis labels; the summary lists the events beside the paper's counts; odd
//! data (no traces, NaN, no events) still gives figures.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use common::config::Swarm;
use common::trace::AgentTrace;
use coordinator::figures::{write_scenario_figures, write_summary, SummaryEntry, FIGURES};
use coordinator::simulate::simulate_plan;

fn config(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .join("configs")
        .join(name)
}

// ---------------------------------------------------------------------------
// A small PNG reader (zlib inflate + scanline filters), enough for 8-bit RGB(A).

struct Bits<'a> {
    data: &'a [u8],
    pos: usize,
    buf: u64,
    cnt: u32,
}

impl Bits<'_> {
    fn need(&mut self, n: u32) -> Result<u32, String> {
        while self.cnt < n {
            let b = *self.data.get(self.pos).ok_or("inflate: out of data")?;
            self.pos += 1;
            self.buf |= u64::from(b) << self.cnt;
            self.cnt += 8;
        }
        let v = (self.buf & ((1u64 << n) - 1)) as u32;
        self.buf >>= n;
        self.cnt -= n;
        Ok(v)
    }
}

struct Huffman {
    count: [u16; 16],
    symbol: Vec<u16>,
}

impl Huffman {
    fn new(lengths: &[u8]) -> Huffman {
        let mut count = [0u16; 16];
        for &l in lengths {
            count[l as usize] += 1;
        }
        count[0] = 0;
        let mut offs = [0u16; 16];
        for l in 1..16 {
            offs[l] = offs[l - 1] + count[l - 1];
        }
        let mut symbol = vec![0u16; lengths.len()];
        for (s, &l) in lengths.iter().enumerate() {
            if l != 0 {
                symbol[offs[l as usize] as usize] = s as u16;
                offs[l as usize] += 1;
            }
        }
        Huffman { count, symbol }
    }

    fn decode(&self, bits: &mut Bits) -> Result<u16, String> {
        let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
        for len in 1..16 {
            code |= bits.need(1)? as i32;
            let count = i32::from(self.count[len]);
            if code - count < first {
                return Ok(self.symbol[(index + (code - first)) as usize]);
            }
            index += count;
            first += count;
            first <<= 1;
            code <<= 1;
        }
        Err("inflate: bad code".into())
    }
}

const LBASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131,
    163, 195, 227, 258,
];
const LEXT: [u32; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];
const DBASE: [u32; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537,
    2049, 3073, 4097, 6145, 8193, 12289, 16385, 24577,
];
const DEXT: [u32; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13,
    13,
];

fn inflate(zlib: &[u8]) -> Result<Vec<u8>, String> {
    let mut bits = Bits {
        data: zlib.get(2..).ok_or("zlib: short")?,
        pos: 0,
        buf: 0,
        cnt: 0,
    };
    let mut out = Vec::new();
    loop {
        let last = bits.need(1)?;
        match bits.need(2)? {
            0 => {
                bits.buf = 0;
                bits.cnt = 0;
                let d = bits.data;
                let p = bits.pos;
                let len = u16::from_le_bytes([d[p], d[p + 1]]) as usize;
                out.extend_from_slice(d.get(p + 4..p + 4 + len).ok_or("stored: short")?);
                bits.pos = p + 4 + len;
            }
            t @ (1 | 2) => {
                let (lit, dist) = if t == 1 {
                    let mut l = [0u8; 288];
                    for (i, v) in l.iter_mut().enumerate() {
                        *v = match i {
                            0..=143 => 8,
                            144..=255 => 9,
                            256..=279 => 7,
                            _ => 8,
                        };
                    }
                    (Huffman::new(&l), Huffman::new(&[5u8; 30]))
                } else {
                    let nlen = bits.need(5)? as usize + 257;
                    let ndist = bits.need(5)? as usize + 1;
                    let ncode = bits.need(4)? as usize + 4;
                    const ORDER: [usize; 19] = [
                        16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15,
                    ];
                    let mut cl = [0u8; 19];
                    for &o in ORDER.iter().take(ncode) {
                        cl[o] = bits.need(3)? as u8;
                    }
                    let ch = Huffman::new(&cl);
                    let mut lengths = Vec::with_capacity(nlen + ndist);
                    while lengths.len() < nlen + ndist {
                        let sym = ch.decode(&mut bits)?;
                        match sym {
                            0..=15 => lengths.push(sym as u8),
                            16 => {
                                let prev = *lengths.last().ok_or("repeat without length")?;
                                let n = 3 + bits.need(2)? as usize;
                                lengths.resize(lengths.len() + n, prev);
                            }
                            17 => {
                                let n = 3 + bits.need(3)? as usize;
                                lengths.resize(lengths.len() + n, 0);
                            }
                            _ => {
                                let n = 11 + bits.need(7)? as usize;
                                lengths.resize(lengths.len() + n, 0);
                            }
                        }
                    }
                    (
                        Huffman::new(&lengths[..nlen]),
                        Huffman::new(&lengths[nlen..nlen + ndist]),
                    )
                };
                loop {
                    let sym = lit.decode(&mut bits)? as usize;
                    if sym < 256 {
                        out.push(sym as u8);
                    } else if sym == 256 {
                        break;
                    } else {
                        let s = sym - 257;
                        let len = *LBASE.get(s).ok_or("bad length")? as usize
                            + bits.need(LEXT[s])? as usize;
                        let ds = dist.decode(&mut bits)? as usize;
                        let d = *DBASE.get(ds).ok_or("bad distance")? as usize
                            + bits.need(DEXT[ds])? as usize;
                        if d > out.len() {
                            return Err("distance too far".into());
                        }
                        let start = out.len() - d;
                        for k in 0..len {
                            out.push(out[start + k]);
                        }
                    }
                }
            }
            _ => return Err("inflate: bad block type".into()),
        }
        if last == 1 {
            return Ok(out);
        }
    }
}

struct Image {
    width: usize,
    height: usize,
    /// RGB per pixel.
    rgb: Vec<[u8; 3]>,
}

fn read_png(bytes: &[u8]) -> Result<Image, String> {
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return Err("no PNG signature".into());
    }
    let mut pos = 8;
    let (mut width, mut height, mut channels) = (0usize, 0usize, 0usize);
    let mut idat = Vec::new();
    while pos + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[pos..pos + 4].try_into().unwrap()) as usize;
        let kind = &bytes[pos + 4..pos + 8];
        let data = bytes
            .get(pos + 8..pos + 8 + len)
            .ok_or("chunk past the end")?;
        match kind {
            b"IHDR" => {
                width = u32::from_be_bytes(data[0..4].try_into().unwrap()) as usize;
                height = u32::from_be_bytes(data[4..8].try_into().unwrap()) as usize;
                if data[8] != 8 {
                    return Err(format!("bit depth {}", data[8]));
                }
                channels = match data[9] {
                    2 => 3,
                    6 => 4,
                    c => return Err(format!("colour type {c}")),
                };
            }
            b"IDAT" => idat.extend_from_slice(data),
            b"IEND" => break,
            _ => {}
        }
        pos += 12 + len;
    }
    if width == 0 || idat.is_empty() {
        return Err("no IHDR or IDAT".into());
    }
    let raw = inflate(&idat)?;
    let stride = width * channels;
    if raw.len() < height * (stride + 1) {
        return Err(format!(
            "{} bytes of pixels, expected {}",
            raw.len(),
            height * (stride + 1)
        ));
    }
    let mut img = vec![0u8; height * stride];
    for y in 0..height {
        let filter = raw[y * (stride + 1)];
        let line = &raw[y * (stride + 1) + 1..(y + 1) * (stride + 1)];
        for x in 0..stride {
            let a = if x >= channels {
                img[y * stride + x - channels]
            } else {
                0
            };
            let b = if y > 0 { img[(y - 1) * stride + x] } else { 0 };
            let c = if y > 0 && x >= channels {
                img[(y - 1) * stride + x - channels]
            } else {
                0
            };
            let v = line[x];
            img[y * stride + x] = match filter {
                0 => v,
                1 => v.wrapping_add(a),
                2 => v.wrapping_add(b),
                3 => v.wrapping_add(((u16::from(a) + u16::from(b)) / 2) as u8),
                4 => {
                    let p = i16::from(a) + i16::from(b) - i16::from(c);
                    let (pa, pb, pc) = (
                        (p - i16::from(a)).abs(),
                        (p - i16::from(b)).abs(),
                        (p - i16::from(c)).abs(),
                    );
                    let pred = if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    };
                    v.wrapping_add(pred)
                }
                f => return Err(format!("filter {f}")),
            };
        }
    }
    let rgb = img
        .chunks_exact(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok(Image { width, height, rgb })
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

/// The checks above can fail: a flat white PNG of the right size (written here with
/// stored deflate blocks) decodes, and is rejected as blank.
#[test]
fn a_blank_png_is_rejected() {
    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xFFFF_FFFFu32;
        for &b in data {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    }
    let (w, h) = (1200usize, 800usize);
    let mut raw = Vec::with_capacity(h * (3 * w + 1));
    for _ in 0..h {
        raw.push(0);
        raw.extend(std::iter::repeat_n(255u8, 3 * w));
    }
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65_535).collect();
    for (k, b) in blocks.iter().enumerate() {
        z.push(u8::from(k + 1 == blocks.len()));
        z.extend_from_slice(&(b.len() as u16).to_le_bytes());
        z.extend_from_slice(&(!(b.len() as u16)).to_le_bytes());
        z.extend_from_slice(b);
    }
    z.extend_from_slice(&[0, 0, 0, 0]); // Adler-32, not checked by the reader.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&(w as u32).to_be_bytes());
    ihdr.extend_from_slice(&(h as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    chunk(&mut png, b"IDAT", &z);
    chunk(&mut png, b"IEND", &[]);

    let img = read_png(&png).expect("decodes");
    assert_eq!((img.width, img.height), (w, h));
    assert!(img.rgb.iter().all(|p| *p == [255, 255, 255]));
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("blank.png");
    std::fs::write(&path, &png).unwrap();
    let caught = std::panic::catch_unwind(|| {
        check_png(&path);
    });
    assert!(caught.is_err(), "a blank PNG passed the checks");
}
