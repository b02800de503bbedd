//! Drawing one figure twice, to `<stem>.png` and `<stem>.svg`, from the same code:
//! every figure implements [`Figure`] over any plotters backend.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::style::{self, SIZE, TITLE, TITLE_BAND};

/// A figure that can draw itself on any backend.
pub trait Figure {
    /// File stem (`trajectories`).
    fn stem(&self) -> &'static str;
    /// Draws the whole figure on `root` (already white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Turns a plotters error (whose type depends on the backend) into an `anyhow` one.
pub fn de<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e}")
}

/// Writes `fig` as `dir/<stem>.png` and `dir/<stem>.svg`; returns both paths.
pub fn render<F: Figure>(dir: &Path, fig: &F) -> Result<Vec<PathBuf>> {
    style::ensure_font()?;
    let png = dir.join(format!("{}.png", fig.stem()));
    {
        let root = BitMapBackend::new(&png, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        fig.draw(&root)
            .with_context(|| format!("drawing {}", png.display()))?;
        root.present()
            .map_err(de)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    let svg = dir.join(format!("{}.svg", fig.stem()));
    {
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        fig.draw(&root)
            .with_context(|| format!("drawing {}", svg.display()))?;
        root.present()
            .map_err(de)
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    Ok(vec![png, svg])
}

/// Draws the figure title in a band at the top of `root`; returns the rest.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    let (band, rest) = root.split_vertically(TITLE_BAND);
    let (w, h) = band.dim_in_pixel();
    band.draw_text(
        title,
        &style::anchored(style::bold(TITLE), HPos::Center, VPos::Center),
        (w as i32 / 2, h as i32 / 2 + 4),
    )
    .map_err(de)?;
    Ok(rest)
}

/// Draws a centred note (e.g. `no data`) in `area`.
pub fn note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    area.draw_text(
        text,
        &style::anchored(
            style::text(style::LABEL).color(&RGBColor(110, 110, 110)),
            HPos::Center,
            VPos::Center,
        ),
        (w as i32 / 2, h as i32 / 2),
    )
    .map_err(de)
}

/// Splits `area` into a grid of `rows`×`cols` cells (row-major), like
/// `split_evenly` but tolerant of zero rows or columns; the last row is `extra`
/// pixels taller than the others (room for the time axis label under it).
pub fn grid<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    rows: usize,
    cols: usize,
    extra: u32,
) -> Vec<DrawingArea<DB, Shift>> {
    let (rows, cols) = (rows.max(1), cols.max(1));
    let (_, h) = area.dim_in_pixel();
    let extra = extra.min(h / 2);
    let row_h = (h - extra) / rows as u32;
    let breaks: Vec<i32> = (1..rows).map(|r| (r as u32 * row_h) as i32).collect();
    area.split_by_breakpoints::<i32, i32, _, _>([] as [i32; 0], breaks)
        .into_iter()
        .flat_map(|row| row.split_evenly((1, cols)))
        .collect()
}
