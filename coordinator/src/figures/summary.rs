//! `out/summary.md`: one page for a whole run. Per scenario, the events of every agent
//! beside the paper's count (Tables 2 and 3) and the rate, the final errors, and
//! links to the figures relative to `out`.

use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use anyhow::{Context, Result};
use design::config::{Role, Scheme, Swarm};
use report::Report;

use super::extract::paper_table;

/// One scenario of a run, as `write_summary` lists it.
#[derive(Debug, Clone)]
pub struct SummaryEntry {
    pub report: Report,
    /// Paths as returned by `write_scenario_figures`.
    pub figures: Vec<PathBuf>,
}

/// Writes `out/summary.md`; returns its path.
pub fn write_summary(out: &Path, swarm: &Swarm, entries: &[SummaryEntry]) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join("summary.md");
    let text = render(out, swarm, entries);
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// The text of `summary.md`.
pub fn render(out: &Path, swarm: &Swarm, entries: &[SummaryEntry]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# affine-swarm results: {}\n", md(&swarm.name));
    if let Some(d) = &swarm.description {
        let _ = writeln!(s, "{}\n", md(d));
    }
    let leaders = swarm.roles.iter().filter(|r| **r == Role::Leader).count();
    let scheme = match swarm.scheme {
        Scheme::State => "state-based (protocol (2)–(3), triggers (6.1)–(6.2))",
        Scheme::Output => "output-based (observer protocol (40), triggers (42.1)–(42.2))",
    };
    let _ = writeln!(
        s,
        "{} agents ({} leaders, {} followers), {} scheme, step {} s. The paper's event \
         counts are from its {}.\n",
        swarm.n,
        leaders,
        swarm.n - leaders,
        scheme,
        swarm.dt,
        paper_table(swarm.scheme)
    );
    if entries.is_empty() {
        let _ = writeln!(s, "No scenario was run.");
    }
    for e in entries {
        section(&mut s, out, e);
    }
    s
}

fn section(s: &mut String, out: &Path, e: &SummaryEntry) {
    let r = &e.report;
    let _ = writeln!(s, "## {}\n", md(&r.scenario));
    let _ = writeln!(
        s,
        "{} run, {} scheme: {} instants of {} s ({} s).\n",
        md(&r.mode),
        md(&r.scheme),
        r.steps,
        r.dt,
        r.duration_s
    );
    let wire = r.agents.iter().any(|a| a.wire.is_some());
    let paper = r.agents.iter().any(|a| a.paper_events.is_some());
    let _ = writeln!(
        s,
        "| agent | role | events |{} paper | rate % |",
        if wire { " on wire |" } else { "" }
    );
    let _ = writeln!(
        s,
        "|---:|:---|---:|{}---:|---:|",
        if wire { "---:|" } else { "" }
    );
    for a in &r.agents {
        let role = match a.role {
            Role::Leader => "leader",
            Role::Follower => "follower",
        };
        let w = match (&a.wire, wire) {
            (Some(w), true) => format!(" {} |", w.events_counted),
            (None, true) => " – |".to_owned(),
            _ => String::new(),
        };
        let p = a
            .paper_events
            .map_or_else(|| "–".to_owned(), |p| p.to_string());
        let _ = writeln!(
            s,
            "| {} | {} | {} |{} {} | {} |",
            a.id,
            role,
            a.events,
            w,
            p,
            pct(a.event_rate)
        );
    }
    let total = r.total_events();
    let slots = r.steps as f64 * r.agents.len() as f64;
    let total_rate = if slots > 0.0 {
        total as f64 / slots
    } else {
        f64::NAN
    };
    let paper_total = if paper {
        let sum: u64 = r
            .agents
            .iter()
            .filter_map(|a| a.paper_events)
            .map(u64::from)
            .sum();
        format!("**{sum}**")
    } else {
        "–".to_owned()
    };
    let wire_total = if wire {
        let sum: u64 = r
            .agents
            .iter()
            .filter_map(|a| a.wire.as_ref())
            .map(|w| w.events_counted)
            .sum();
        format!(" **{sum}** |")
    } else {
        String::new()
    };
    let _ = writeln!(
        s,
        "| **all** | | **{}** |{} {} | {} |\n",
        total,
        wire_total,
        paper_total,
        pct(total_rate)
    );
    let _ = writeln!(
        s,
        "Final errors (t = {} s): leaders max ‖pᵢ − p*ᵢ‖ = {}, followers max ‖pᵢ − (Γaᵢ + b)‖ = {}, \
         stress max ‖ξᵢ‖ = {} (initially {} and {}).\n",
        r.duration_s,
        sci(r.final_leader_error),
        sci(r.final_follower_error),
        sci(r.final_stress_error),
        sci(r.initial_error.leader),
        sci(r.initial_error.follower),
    );
    network_table(s, r);
    if let Some(l) = &r.linear_plant {
        let guard: u64 = r
            .agents
            .iter()
            .filter_map(|a| a.figure("guard_steps"))
            .sum::<f64>() as u64;
        let slots = (r.steps * r.agents.len()).max(1);
        let _ = writeln!(
            s,
            "Plant: {}. The singularity guard (|v̄ᵢ| below the minimum speed) was active on \
             {guard} of {slots} agent-steps ({} %). The same run on the linear plant (1) ends at \
             leaders {}, followers {}, stress {}, with {} events.\n",
            r.plant,
            pct(guard as f64 / slots as f64),
            sci(l.final_leader_error),
            sci(l.final_follower_error),
            sci(l.final_stress_error),
            l.events
        );
    }
    let links = figure_links(out, &e.figures);
    if !links.is_empty() {
        let _ = writeln!(s, "Figures: {}\n", links.join(" · "));
    }
    for stem in ["trajectories", "errors", super::vehicles::VEHICLE_FIGURE] {
        if let Some(png) = e
            .figures
            .iter()
            .find(|p| p.file_stem().is_some_and(|s| s == stem) && ext_is(p, "png"))
        {
            let _ = writeln!(
                s,
                "![{} {}]({})\n",
                md(&r.scenario),
                stem,
                relative(out, png)
            );
        }
    }
}

/// What the channel model lost and delayed, per receiving agent.
fn network_table(s: &mut String, r: &report::Report) {
    let Some(line) = report::network_line(r) else {
        return;
    };
    let _ = writeln!(s, "Channel model: {}.\n", md(&line));
    let _ = writeln!(
        s,
        "| agent | samples held | lost | delayed | superseded | in flight |\n|---:|---:|---:|---:|---:|---:|"
    );
    for a in &r.agents {
        if let Some(n) = &a.network {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                a.id, n.delivered, n.dropped, n.delayed, n.superseded, n.in_flight
            );
        }
    }
    let _ = writeln!(s);
}

fn ext_is(p: &Path, ext: &str) -> bool {
    p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// `[stem](dir/stem.png) ([svg](dir/stem.svg))` per figure, in the order given.
fn figure_links(out: &Path, figures: &[PathBuf]) -> Vec<String> {
    let mut links = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    for f in figures {
        let Some(stem) = f.file_stem().map(|s| s.to_string_lossy().into_owned()) else {
            continue;
        };
        if seen.contains(&stem) {
            continue;
        }
        seen.push(stem.clone());
        let same = |ext: &str| {
            figures.iter().find(|p| {
                p.file_stem().is_some_and(|s| s.to_string_lossy() == stem) && ext_is(p, ext)
            })
        };
        let mut link = match same("png") {
            Some(png) => format!("[{}]({})", md(&stem), relative(out, png)),
            None => format!("[{}]({})", md(&stem), relative(out, f)),
        };
        if let Some(svg) = same("svg") {
            if same("png").is_some() {
                let _ = write!(link, " ([svg]({}))", relative(out, svg));
            }
        }
        links.push(link);
    }
    links
}

/// `path` relative to `out`, with `/` separators and URL-safe characters.
pub fn relative(out: &Path, path: &Path) -> String {
    let rel = path
        .strip_prefix(out)
        .map(Path::to_path_buf)
        .ok()
        .or_else(|| {
            let (o, p) = (out.canonicalize().ok()?, path.canonicalize().ok()?);
            p.strip_prefix(&o).map(Path::to_path_buf).ok()
        })
        .unwrap_or_else(|| path.to_path_buf());
    let parts: Vec<String> = rel
        .components()
        .filter_map(|c| match c {
            Component::Normal(s) => Some(encode(&s.to_string_lossy())),
            Component::ParentDir => Some("..".to_owned()),
            Component::RootDir => Some(String::new()),
            _ => None,
        })
        .collect();
    parts.join("/")
}

/// Percent-encodes what would break a markdown link target.
fn encode(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            ' ' => o.push_str("%20"),
            '(' => o.push_str("%28"),
            ')' => o.push_str("%29"),
            '<' => o.push_str("%3C"),
            '>' => o.push_str("%3E"),
            '|' => o.push_str("%7C"),
            _ => o.push(c),
        }
    }
    o
}

/// Escapes the characters that would break a table or a heading.
fn md(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn pct(rate: f64) -> String {
    if rate.is_finite() {
        format!("{:.1}", 100.0 * rate)
    } else {
        "–".to_owned()
    }
}

fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2e}")
    } else {
        v.to_string()
    }
}
