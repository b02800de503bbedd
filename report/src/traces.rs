//! Traces read back from CSV: one agent's file into an in-memory series (decimated
//! as asked), and the agents' files merged into the swarm's `trace.csv`, one row at a
//! time.
//!
//! Why this exists: the agent process and the in-process reference write their CSV
//! by hand (`control::trace`, no CSV library in the agent); the coordinator reads it
//! back for the figures, the convergence verdict and the merged trace, here.

use std::io::{Read, Write};

use control::trace::{AgentTrace, TraceMeta};

/// Why a trace could not be read or merged.
#[derive(Debug, thiserror::Error)]
pub enum TraceReadError {
    #[error("trace CSV: {0}")]
    Csv(#[from] csv::Error),
    #[error("trace CSV: {0}")]
    Format(String),
}

/// Reads an agent CSV (as written by `control::trace::AgentCsv`),
/// keeping every `keep_every`-th row and the last one; the event flag of a kept
/// row says whether any event happened since the previous kept row.
pub fn read_csv<R: Read>(
    meta: &TraceMeta,
    keep_every: usize,
    r: R,
) -> Result<AgentTrace, TraceReadError> {
    let keep_every = keep_every.max(1);
    let mut t = AgentTrace::new(meta);
    let mut rd = csv::Reader::from_reader(r);
    let expected = 2 + meta.columns("").len();
    let mut pending = false;
    let mut last: Option<Vec<f64>> = None;
    let mut kept_last = true;
    for (line, rec) in rd.records().enumerate() {
        let rec = rec?;
        if rec.len() != expected {
            return Err(TraceReadError::Format(format!(
                "row {line}: {} columns, expected {expected}",
                rec.len()
            )));
        }
        let vals: Result<Vec<f64>, _> = rec.iter().map(str::parse::<f64>).collect();
        let vals = vals.map_err(|e| TraceReadError::Format(format!("row {line}: {e}")))?;
        pending |= vals[expected - 1] > 0.0;
        kept_last = line % keep_every == 0;
        if kept_last {
            t.push_values(&vals, pending);
            pending = false;
        }
        last = Some(vals);
    }
    if let (false, Some(vals)) = (kept_last, last) {
        t.push_values(&vals, pending);
    }
    Ok(t)
}

/// Merges agent CSVs (same instants, ids ascending) into one swarm CSV, one row at a
/// time: memory does not grow with the run's length.
pub fn merge_agent_csvs<R: Read, W: Write>(
    parts: Vec<(TraceMeta, R)>,
    w: W,
) -> Result<(), TraceReadError> {
    let mut wr = csv::Writer::from_writer(w);
    let mut header = vec!["k".to_owned(), "t".to_owned()];
    let mut readers = Vec::with_capacity(parts.len());
    for (meta, r) in parts {
        header.extend(meta.columns(&format!("a{}.", meta.id)));
        let width = 2 + meta.columns("").len();
        readers.push((meta.id, width, csv::Reader::from_reader(r)));
    }
    wr.write_record(&header)?;
    let mut records: Vec<csv::StringRecord> = vec![csv::StringRecord::new(); readers.len()];
    let mut out = Vec::new();
    'rows: for line in 0.. {
        out.clear();
        for (j, (id, width, rd)) in readers.iter_mut().enumerate() {
            if !rd.read_record(&mut records[j])? {
                if j == 0 {
                    break 'rows;
                }
                return Err(TraceReadError::Format(format!(
                    "agent {id}'s trace ends at row {line}, before the first agent's"
                )));
            }
            let rec = &records[j];
            if rec.len() != *width {
                return Err(TraceReadError::Format(format!(
                    "agent {id}'s trace, row {line}: {} columns, expected {width}",
                    rec.len()
                )));
            }
            if j == 0 {
                out.push(rec[0].to_owned());
                out.push(rec[1].to_owned());
            } else if rec[0] != records[0][0] {
                return Err(TraceReadError::Format(format!(
                    "agent {id}'s trace, row {line}: instant {} where the first agent's is {}",
                    &rec[0], &records[0][0]
                )));
            }
            out.extend(rec.iter().skip(2).map(str::to_owned));
        }
        wr.write_record(&out)?;
    }
    wr.flush().map_err(csv::Error::from)?;
    Ok(())
}
