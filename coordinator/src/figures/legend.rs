//! Legends drawn outside the plots, in an area of their own, measured with the real
//! font so that they are never clipped: a column layout (wrapping into more columns,
//! or a smaller font, when the entries do not fit) and a one-line flow layout.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::de;
use super::style::{self, Shape, LEGEND};

/// How an entry is pictured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A line, dashed or solid.
    Line {
        colour: RGBColor,
        width: u32,
        dashed: bool,
    },
    /// A marker alone.
    Mark {
        shape: Shape,
        colour: RGBColor,
        filled: bool,
    },
    /// A line with a marker on it.
    LineMark {
        colour: RGBColor,
        shape: Shape,
        filled: bool,
        dashed: bool,
    },
    /// A filled box (bars).
    Bar { colour: RGBColor },
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub label: String,
    pub swatch: Swatch,
}

impl Entry {
    pub fn new(label: impl Into<String>, swatch: Swatch) -> Entry {
        Entry {
            label: label.into(),
            swatch,
        }
    }
}

const SWATCH_W: i32 = 44;
const GAP: i32 = 10;
const PAD: i32 = 12;

fn row_height(font: u32) -> i32 {
    (f64::from(font) * 1.45).round() as i32
}

fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    font: u32,
) -> Result<i32> {
    let (w, _) = area.estimate_text_size(s, &style::text(font)).map_err(de)?;
    Ok(w as i32)
}

/// Draws `entries` (under an optional bold `heading`) in columns from the top-left
/// of `area`, framed. Picks the largest font ≤ `LEGEND` whose columns fit.
pub fn column<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    heading: Option<&str>,
    entries: &[Entry],
) -> Result<()> {
    if entries.is_empty() && heading.is_none() {
        return Ok(());
    }
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let mut chosen = None;
    for font in (11..=LEGEND).rev() {
        let rh = row_height(font);
        let head_h = if heading.is_some() { rh } else { 0 };
        let per_col = ((ah - 2 * PAD - head_h) / rh).max(1) as usize;
        let cols = entries.len().div_ceil(per_col).max(1);
        let mut widest = 0;
        for e in entries {
            widest = widest.max(text_width(area, &e.label, font)?);
        }
        let col_w = SWATCH_W + GAP + widest + 2 * GAP;
        let head_w = match heading {
            Some(h) => text_width(area, h, font)? + 2 * GAP,
            None => 0,
        };
        let total_w = (cols as i32 * col_w).max(head_w) + 2 * PAD - 2 * GAP;
        chosen = Some((font, rh, head_h, per_col, cols, col_w, total_w));
        if total_w <= aw {
            break;
        }
    }
    let Some((font, rh, head_h, per_col, cols, col_w, total_w)) = chosen else {
        return Ok(());
    };
    let rows = entries.len().min(per_col) as i32;
    let total_h = head_h + rows * rh + 2 * PAD - (rh - font as i32) / 2;
    let (x0, y0) = (2, 2);
    area.draw(&Rectangle::new(
        [
            (x0, y0),
            (x0 + total_w.min(aw - 4), y0 + total_h.min(ah - 4)),
        ],
        RGBColor(190, 190, 190).stroke_width(1),
    ))
    .map_err(de)?;
    let _ = cols;
    let mut y = y0 + PAD;
    if let Some(h) = heading {
        area.draw_text(
            h,
            &style::anchored(style::bold(font), HPos::Left, VPos::Center),
            (x0 + PAD, y + font as i32 / 2),
        )
        .map_err(de)?;
        y += head_h;
    }
    for (k, e) in entries.iter().enumerate() {
        let col = (k / per_col) as i32;
        let row = (k % per_col) as i32;
        let x = x0 + PAD + col * col_w;
        let cy = y + row * rh + font as i32 / 2;
        entry(area, e, x, cy, font)?;
    }
    Ok(())
}

/// Draws `entries` left to right on one line (wrapping if needed), centred in `area`.
pub fn flow<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry]) -> Result<()> {
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let font = LEGEND;
    let rh = row_height(font);
    let mut widths = Vec::with_capacity(entries.len());
    for e in entries {
        widths.push(SWATCH_W + GAP + text_width(area, &e.label, font)? + 3 * GAP);
    }
    // Break into lines that fit.
    let mut lines: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0;
    for (k, w) in widths.iter().enumerate() {
        if used + w > aw - 2 * PAD && !lines.last().is_some_and(|l| l.is_empty()) {
            lines.push(Vec::new());
            used = 0;
        }
        if let Some(l) = lines.last_mut() {
            l.push(k);
        }
        used += w;
    }
    let total_h = lines.len() as i32 * rh;
    let mut y = ((ah - total_h) / 2).max(0) + rh / 2;
    for line in lines {
        let lw: i32 = line.iter().map(|&k| widths[k]).sum();
        let mut x = ((aw - lw) / 2).max(PAD);
        for k in line {
            entry(area, &entries[k], x, y, font)?;
            x += widths[k];
        }
        y += rh;
    }
    Ok(())
}

/// Draws one entry with its swatch's left edge at `x`, vertically centred on `cy`.
fn entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    e: &Entry,
    x: i32,
    cy: i32,
    font: u32,
) -> Result<()> {
    let mid = x + SWATCH_W / 2;
    let line = |colour: RGBColor, width: u32, dashed: bool| -> Result<()> {
        if dashed {
            let mut sx = x;
            while sx < x + SWATCH_W {
                let ex = (sx + 8).min(x + SWATCH_W);
                area.draw(&PathElement::new(
                    vec![(sx, cy), (ex, cy)],
                    colour.stroke_width(width),
                ))
                .map_err(de)?;
                sx += 13;
            }
            Ok(())
        } else {
            area.draw(&PathElement::new(
                vec![(x, cy), (x + SWATCH_W, cy)],
                colour.stroke_width(width),
            ))
            .map_err(de)
        }
    };
    match e.swatch {
        Swatch::Line {
            colour,
            width,
            dashed,
        } => line(colour, width, dashed)?,
        Swatch::Mark {
            shape,
            colour,
            filled,
        } => area
            .draw(&style::marker::<DB, _>((mid, cy), shape, 7, colour, filled))
            .map_err(de)?,
        Swatch::LineMark {
            colour,
            shape,
            filled,
            dashed,
        } => {
            line(colour, style::LINE + 1, dashed)?;
            area.draw(&style::marker::<DB, _>((mid, cy), shape, 6, colour, filled))
                .map_err(de)?;
        }
        Swatch::Bar { colour } => area
            .draw(&Rectangle::new(
                [
                    (x + 6, cy - font as i32 / 2),
                    (x + SWATCH_W - 6, cy + font as i32 / 2),
                ],
                colour.filled(),
            ))
            .map_err(de)?,
    }
    area.draw_text(
        &e.label,
        &style::anchored(style::text(font), HPos::Left, VPos::Center),
        (x + SWATCH_W + GAP, cy),
    )
    .map_err(de)
}
