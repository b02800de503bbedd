//! The look shared by every figure: the embedded font, the figure size, text sizes,
//! the per-agent palette (warm hues for leaders, cool hues for followers) and the
//! markers that tell the roles apart.

use std::sync::OnceLock;

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::model::AgentKey;

/// The font family every figure uses; registered from the embedded DejaVu Sans, and
/// written as `sans-serif` into the SVGs so that any viewer has a font for it.
pub const FONT: &str = "sans-serif";

/// Size of every figure in pixels (PNG) and user units (SVG).
pub const SIZE: (u32, u32) = (1200, 800);

/// Text sizes in pixels, chosen to stay readable when a 1200-px figure is shrunk to
/// a 9-cm column.
pub const TITLE: u32 = 30;
pub const PANEL_TITLE: u32 = 25;
pub const LABEL: u32 = 27;
pub const TICK: u32 = 24;
pub const LEGEND: u32 = 22;
pub const NOTE: u32 = 19;

/// Height of the figure title band.
pub const TITLE_BAND: u32 = 50;

/// Stroke width of data lines.
pub const LINE: u32 = 2;

/// Lower bound of every log-scale axis; zeros and negative values are drawn there.
pub const LOG_FLOOR: f64 = 1e-12;

/// Registers the embedded font once per process.
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let fonts: [(FontStyle, &'static [u8]); 4] = [
                (FontStyle::Normal, dejavu::sans::regular()),
                (FontStyle::Bold, dejavu::sans::bold()),
                (FontStyle::Italic, dejavu::sans::oblique()),
                (FontStyle::Oblique, dejavu::sans::oblique()),
            ];
            for (style, bytes) in fonts {
                plotters::style::register_font(FONT, style, bytes).map_err(|_| {
                    format!("the embedded DejaVu Sans ({}) is invalid", style.as_str())
                })?;
            }
            Ok(())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// A text style of the figure font.
pub fn text(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

/// A bold text style of the figure font.
pub fn bold(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(&BLACK)
}

/// A text style anchored at `h`, `v`.
pub fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

/// Grey of the light grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);
/// Grey of the nominal formation.
pub const NOMINAL: RGBColor = RGBColor(150, 150, 150);
/// Colour of the target formation.
pub const TARGET: RGBColor = RGBColor(20, 20, 20);
/// Colour of the target switches of a maneuver.
pub const SWITCH: RGBColor = RGBColor(120, 120, 120);
/// Colour of the paper's bars.
pub const PAPER: RGBColor = RGBColor(170, 170, 170);

const WARM: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(160, 20, 90),
];

const COOL: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(57, 59, 121),
    RGBColor(0, 128, 110),
    RGBColor(107, 174, 214),
    RGBColor(116, 196, 118),
];

/// Representative colour of each role (bars, legends).
pub const LEADER_COLOUR: RGBColor = WARM[0];
pub const FOLLOWER_COLOUR: RGBColor = COOL[0];

/// The colour of agent `key`: its rank among the agents of its role picks a hue of
/// that role's family; past the family's size the hues repeat a little darker.
pub fn agent_colour(agents: &[AgentKey], index: usize) -> RGBColor {
    let Some(key) = agents.get(index) else {
        return RGBColor(0, 0, 0);
    };
    let rank = agents[..index]
        .iter()
        .filter(|a| a.leader == key.leader)
        .count();
    let family: &[RGBColor] = if key.leader { &WARM } else { &COOL };
    let base = family[rank % family.len()];
    let round = (rank / family.len()) as u32;
    if round == 0 {
        base
    } else {
        let f = 0.8f64.powi(round.min(4) as i32);
        let c = |v: u8| (f64::from(v) * f) as u8;
        RGBColor(c(base.0), c(base.1), c(base.2))
    }
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Circle,
    Square,
    Triangle,
    Diamond,
}

/// The end-of-trajectory marker of a role.
pub fn role_shape(leader: bool) -> Shape {
    if leader {
        Shape::Triangle
    } else {
        Shape::Square
    }
}

/// A marker of `shape` with half-size `r` pixels centred on `at` (any coordinate).
pub fn marker<'a, DB, C>(
    at: C,
    shape: Shape,
    r: i32,
    colour: RGBColor,
    filled: bool,
) -> DynElement<'a, DB, C>
where
    DB: DrawingBackend + 'a,
    C: Clone + 'a,
{
    let style = if filled {
        colour.filled()
    } else {
        colour.stroke_width(2)
    };
    match shape {
        Shape::Circle => (EmptyElement::at(at) + Circle::new((0, 0), r, style)).into_dyn(),
        Shape::Square => {
            (EmptyElement::at(at) + Rectangle::new([(-r, -r), (r, r)], style)).into_dyn()
        }
        Shape::Triangle => {
            let h = r + r / 3;
            let pts = vec![(0, -h), (h, r), (-h, r), (0, -h)];
            if filled {
                (EmptyElement::at(at) + Polygon::new(pts, style)).into_dyn()
            } else {
                (EmptyElement::at(at) + PathElement::new(pts, style)).into_dyn()
            }
        }
        Shape::Diamond => {
            let h = r + r / 3;
            let pts = vec![(0, -h), (h, 0), (0, h), (-h, 0), (0, -h)];
            if filled {
                (EmptyElement::at(at) + Polygon::new(pts, style)).into_dyn()
            } else {
                (EmptyElement::at(at) + PathElement::new(pts, style)).into_dyn()
            }
        }
    }
}

/// Formats a number for an axis: integers without decimals, otherwise as few
/// decimals as the tick step needs.
pub fn tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let r = v.round();
    if (v - r).abs() < 1e-9 * v.abs().max(1.0) {
        if r == 0.0 {
            return "0".to_owned();
        }
        return format!("{r:.0}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_owned()
}

/// `10ᵏ` with superscript digits, the label of a decade on a log axis.
pub fn decade(k: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        let d = c.to_digit(10).unwrap_or(0) as usize;
        s.push(SUP[d]);
    }
    s
}
