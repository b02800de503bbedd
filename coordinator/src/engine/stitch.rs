//! A restarted agent's trace made whole again: the pieces its incarnations wrote
//! (`trace/agent-<id>.before-restart-<k>.csv`, one per dead process, and the last
//! one's own file) merged into `trace/agent-<id>.csv`, so that `trace.csv`, the
//! convergence verdict, the figures and the recording are made as for an
//! undisturbed run.
//!
//! The rule, in time order and with no instant twice: a piece's rows are kept up to
//! (not including) the first instant of the next piece that has one (a replacement
//! re-runs the instants from where it resumed, and its rows are the true ones); a
//! row cut short by the kill (no newline, or too few columns) is dropped. The
//! instants of the trace's grid (every `trace_every`-th) an agent has no row for —
//! the rows its dead process still held in its write buffer, and the time until its
//! replacement resumed — hold its last row before them, with 0 events; they are
//! counted and said. An agent killed before its first row (instant 0) never
//! advanced, and its replacement started from the initial state: its first row
//! holds back to instant 0. The pieces are kept beside the whole, the last one renamed
//! `agent-<id>.after-restart-<k>.csv`.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// What stitching one agent's trace did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Stitched {
    /// Rows kept from the pieces.
    pub rows: u64,
    /// Grid instants filled with the last row before them, as (first, last) ranges.
    pub held: Vec<(u64, u64)>,
    /// Rows dropped: re-run by a later incarnation, or cut short by the kill.
    pub dropped: u64,
}

impl Stitched {
    pub fn held_rows(&self, every: u64) -> u64 {
        self.held
            .iter()
            .map(|&(a, b)| (b - a) / every.max(1) + 1)
            .sum()
    }
}

/// One piece as read: its header (none if it has none), then (instant, line) of its
/// complete rows in file order.
type Piece = (Option<String>, Vec<(u64, String)>);

/// The complete rows of one piece.
fn read_piece(path: &Path, dropped: &mut u64) -> Result<Piece> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        // A process killed before its first write left nothing.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((None, Vec::new())),
        Err(e) => return Err(e).with_context(|| format!("opening {}", path.display())),
    };
    let mut rd = BufReader::new(file);
    let mut header = String::new();
    rd.read_line(&mut header)
        .with_context(|| format!("reading {}", path.display()))?;
    if !header.ends_with('\n') {
        return Ok((None, Vec::new()));
    }
    let header = header.trim_end().to_owned();
    let width = header.split(',').count();
    let mut rows = Vec::new();
    let mut line = String::new();
    loop {
        line.clear();
        let got = rd
            .read_line(&mut line)
            .with_context(|| format!("reading {}", path.display()))?;
        if got == 0 {
            break;
        }
        let k = line.split(',').next().and_then(|k| k.parse::<u64>().ok());
        match k {
            Some(k) if line.ends_with('\n') && line.trim_end().split(',').count() == width => {
                rows.push((k, line.trim_end().to_owned()));
            }
            _ => *dropped += 1,
        }
    }
    Ok((Some(header), rows))
}

/// `line` with its instant and time set to `k` and its events (the last column) 0.
fn held_row(line: &str, k: u64, dt: f64) -> String {
    let mut cols: Vec<&str> = line.split(',').collect();
    let (k_s, t_s) = (k.to_string(), (k as f64 * dt).to_string());
    cols[0] = &k_s;
    cols[1] = &t_s;
    if let Some(last) = cols.last_mut() {
        *last = "0";
    }
    cols.join(",")
}

/// Merges `pieces` (oldest first) into `out`, on the grid of every `every`-th
/// instant from 0.
pub fn stitch_pieces(pieces: &[PathBuf], every: u64, dt: f64, out: &Path) -> Result<Stitched> {
    let every = every.max(1);
    let mut st = Stitched::default();
    let mut parts = Vec::with_capacity(pieces.len());
    let mut header: Option<String> = None;
    for p in pieces {
        let (h, rows) = read_piece(p, &mut st.dropped)?;
        match (&header, h) {
            (None, Some(h)) => header = Some(h),
            (Some(a), Some(b)) if *a != b => {
                bail!(
                    "{}: its columns differ from the earlier pieces'",
                    p.display()
                )
            }
            _ => {}
        }
        parts.push(rows);
    }
    let Some(header) = header else {
        bail!("no piece has a header");
    };
    let tmp = out.with_extension("csv.tmp");
    // A piece that cannot be stitched leaves no half-written file behind.
    if let Err(e) = write_stitched(&parts, &header, every, dt, &tmp, &mut st) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, out).with_context(|| format!("writing {}", out.display()))?;
    Ok(st)
}

/// Writes the stitched rows of `parts` under `header` into `tmp`.
fn write_stitched(
    parts: &[Vec<(u64, String)>],
    header: &str,
    every: u64,
    dt: f64,
    tmp: &Path,
    st: &mut Stitched,
) -> Result<()> {
    let file = std::fs::File::create(tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{header}")?;
    let mut last: Option<(u64, String)> = None;
    for (j, rows) in parts.iter().enumerate() {
        let cut = parts[j + 1..]
            .iter()
            .find_map(|r| r.first().map(|(k, _)| *k))
            .unwrap_or(u64::MAX);
        for (k, line) in rows {
            if *k >= cut || last.as_ref().is_some_and(|(lk, _)| k <= lk) {
                st.dropped += 1;
                continue;
            }
            match &last {
                None if *k != 0 => {
                    // No row before this one: the first incarnation died before its
                    // first row (instant 0), so it never advanced and its replacement
                    // started from the initial state; this row holds back to 0.
                    let mut h = 0;
                    while h < *k {
                        writeln!(w, "{}", held_row(line, h, dt))?;
                        h += every;
                    }
                    st.held.push((0, h - every));
                }
                Some((lk, held)) => {
                    let first = (lk / every + 1) * every;
                    let mut h = first;
                    while h < *k {
                        writeln!(w, "{}", held_row(held, h, dt))?;
                        h += every;
                    }
                    if first < *k {
                        st.held.push((first, h - every));
                    }
                }
                None => {}
            }
            writeln!(w, "{line}")?;
            st.rows += 1;
            last = Some((*k, line.clone()));
        }
    }
    w.flush()
        .with_context(|| format!("writing {}", tmp.display()))?;
    drop(w);
    Ok(())
}

/// Stitches agent `id`'s trace under `trace_dir` after `restarts` restarts: the last
/// incarnation's file becomes `agent-<id>.after-restart-<restarts>.csv`, the whole
/// `agent-<id>.csv`.
pub fn stitch_agent(
    trace_dir: &Path,
    id: usize,
    restarts: u32,
    every: u64,
    dt: f64,
) -> Result<Stitched> {
    let whole = trace_dir.join(format!("agent-{id}.csv"));
    let last = trace_dir.join(format!("agent-{id}.after-restart-{restarts}.csv"));
    if whole.exists() {
        std::fs::rename(&whole, &last)
            .with_context(|| format!("renaming {} to {}", whole.display(), last.display()))?;
    }
    let mut pieces: Vec<PathBuf> = (1..=restarts)
        .map(|k| trace_dir.join(format!("agent-{id}.before-restart-{k}.csv")))
        .collect();
    pieces.push(last.clone());
    stitch_pieces(&pieces, every, dt, &whole).with_context(|| {
        // The last incarnation's file goes back where it was.
        if !whole.exists() && last.exists() {
            let _ = std::fs::rename(&last, &whole);
        }
        format!("stitching agent {id}'s trace in {}", trace_dir.display())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "k,t,p0,events\n";

    fn write(dir: &Path, name: &str, body: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p
    }

    #[test]
    fn pieces_in_time_order_with_the_gap_held() {
        let dir = tempfile::tempdir().unwrap();
        // Every 2nd instant; the first process died after instant 6 with 8 and 10
        // lost in its buffer and a row cut short; its replacement resumed at 11
        // (first row 12) and re-ran nothing; the second died, the third resumed at 13
        // re-running instant 14.
        let a = write(
            dir.path(),
            "a",
            &format!("{HEADER}0,0,1.0,0\n2,0.2,1.1,1\n4,0.4,1.2,0\n6,0.6,1.3,2\n8,0.8,1."),
        );
        let b = write(
            dir.path(),
            "b",
            &format!("{HEADER}12,1.2,2.0,1\n14,1.4,2.1,0\n"),
        );
        let c = write(
            dir.path(),
            "c",
            &format!("{HEADER}14,1.4,3.0,1\n16,1.6,3.1,0\n17,1.7,3.2,0\n"),
        );
        let empty = write(dir.path(), "e", "");
        let out = dir.path().join("whole.csv");
        let st = stitch_pieces(&[a, b, empty, c], 2, 0.5, &out).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let ks: Vec<&str> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect();
        assert_eq!(ks, ["0", "2", "4", "6", "8", "10", "12", "14", "16", "17"]);
        assert!(
            text.contains("\n8,4,1.3,0\n10,5,1.3,0\n12,1.2,2.0,1\n"),
            "{text}"
        );
        assert!(text.contains("\n14,1.4,3.0,1\n"), "{text}");
        assert_eq!(st.held, [(8, 10)]);
        assert_eq!(st.held_rows(2), 2);
        assert_eq!((st.rows, st.dropped), (8, 2));
        assert!(text.starts_with(HEADER));
    }

    #[test]
    fn an_agent_on_disk_keeps_its_pieces() {
        let dir = tempfile::tempdir().unwrap();
        write(
            dir.path(),
            "agent-3.before-restart-1.csv",
            &format!("{HEADER}0,0,1,0\n1,0.1,1,0\n"),
        );
        write(dir.path(), "agent-3.csv", &format!("{HEADER}3,0.3,2,1\n"));
        let st = stitch_agent(dir.path(), 3, 1, 1, 0.1).unwrap();
        assert_eq!(st.held, [(2, 2)]);
        assert!(dir.path().join("agent-3.after-restart-1.csv").exists());
        let text = std::fs::read_to_string(dir.path().join("agent-3.csv")).unwrap();
        assert_eq!(text.lines().count(), 5);
        // Different columns: an error, not a bad trace.
        write(
            dir.path(),
            "agent-4.before-restart-1.csv",
            "k,t,x,events\n0,0,1,0\n",
        );
        write(dir.path(), "agent-4.csv", &format!("{HEADER}3,0.3,2,1\n"));
        assert!(stitch_agent(dir.path(), 4, 1, 1, 0.1).is_err());
        assert!(
            !dir.path().join("agent-4.csv.tmp").exists(),
            "a failed stitch leaves no temporary file"
        );
        // Killed before its first row (an empty piece, or none): the replacement's
        // first row holds back to instant 0, with 0 events.
        write(dir.path(), "agent-5.before-restart-1.csv", HEADER);
        write(
            dir.path(),
            "agent-5.csv",
            &format!("{HEADER}3,0.3,2,1\n4,0.4,3,2\n"),
        );
        let st = stitch_agent(dir.path(), 5, 1, 1, 0.1).unwrap();
        assert_eq!(st.held, [(0, 2)]);
        let text = std::fs::read_to_string(dir.path().join("agent-5.csv")).unwrap();
        assert_eq!(
            text,
            format!("{HEADER}0,0,2,0\n1,0.1,2,0\n2,0.2,2,0\n3,0.3,2,1\n4,0.4,3,2\n")
        );
        write(dir.path(), "agent-6.csv", &format!("{HEADER}0,0,1,0\n"));
        assert!(
            stitch_agent(dir.path(), 6, 1, 1, 0.1).is_ok(),
            "no piece before"
        );
    }
}
