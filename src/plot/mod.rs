//! SVG figures drawn with plotters: line charts, overlaid histograms, heat
//! maps with a colour bar, arena drawings (walls, regions, paths) and box
//! plots.
//!
//! Every figure is plain data (no pedirl types), so any command can draw
//! one. Text is written as SVG `<text>` elements: plotters is built without
//! its `ttf` feature, so it only estimates label sizes and the viewer picks
//! the font; no system font library is needed.

mod arena;
mod boxplot;
mod error;
mod heatmap;
mod histogram;
mod legend;
mod line;
mod style;

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

pub use arena::{Arena, ArenaPlot, PathGroup, Region, Segment};
pub use boxplot::{BoxPanel, BoxPlot};
pub use error::PlotError;
pub use heatmap::{Grid, HeatMap};
pub use histogram::{Histogram, Sample};
pub use line::{LineChart, Series, VerticalMarker};
pub use style::{FigureStyle, Labels};

use crate::store::atomic::write_bytes_atomically;

/// A figure that can be rendered into an SVG document.
pub trait Figure {
    /// Renders the figure into a complete SVG document.
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError>;

    /// Renders the figure and writes it to `path` atomically.
    fn write_svg(&self, path: &Path, style: &FigureStyle) -> Result<(), PlotError> {
        let svg = self.to_svg(style)?;
        write_bytes_atomically(path, svg.as_bytes())
            .map_err(|source| PlotError::Io { path: path.to_path_buf(), source })
    }
}

/// The chart type every figure draws on: metres or plain numbers on both
/// axes.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Renders an SVG document of `width` x `height` on a white background,
/// with `draw` filling it in.
fn render<F>(title: &str, width: u32, height: u32, draw: F) -> Result<String, PlotError>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
{
    let err = PlotError::draw(title);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        draw(&root)?;
        root.present().map_err(&err)?;
    }
    Ok(svg)
}

/// Which ticks an axis gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Ticks {
    /// plotters' choice (round decimal numbers).
    #[default]
    Decimal,
    /// Whole numbers only (iterations, indices, episodes).
    Integer,
}

/// Most tick labels on an axis.
const MAX_TICKS: usize = 10;

/// A whole number as a tick label.
fn integer_label(v: &f64) -> String {
    format!("{v:.0}")
}

/// A chart over `xs` x `ys` in `area`, captioned with the labels' title,
/// its axes described (and a grid drawn when `grid`), with `x_ticks` on
/// the x axis.
fn axes<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    labels: &Labels,
    style: &FigureStyle,
    (xs, ys): (Span, Span),
    grid: bool,
    x_ticks: Ticks,
) -> Result<Chart<'a, 'b>, PlotError> {
    let err = PlotError::draw(&labels.title);
    let mut chart = ChartBuilder::on(area)
        .caption(labels.title.as_str(), style.title_font())
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area)
        .build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)
        .map_err(&err)?;
    {
        let mut mesh = chart.configure_mesh();
        if !grid {
            mesh.disable_mesh();
        }
        if x_ticks == Ticks::Integer {
            // plotters steps by 1, 2 or 5 times a power of ten; asking for
            // no more labels than there are whole numbers in the range
            // makes the step at least 1, so every tick is a whole number.
            let whole = (xs.1.floor() - xs.0.ceil() + 1.0).max(1.0) as usize;
            mesh.x_labels(whole.min(MAX_TICKS)).x_label_formatter(&integer_label);
        }
        mesh.x_desc(labels.x.as_str())
            .y_desc(labels.y.as_str())
            .label_style(style.label_font())
            .draw()
            .map_err(&err)?;
    }
    Ok(chart)
}

/// An interval `(low, high)` on one axis.
type Span = (f64, f64);

/// The smallest and largest of `values`, widened when they coincide so an
/// axis never has zero length. `None` for no values.
fn bounds<I: IntoIterator<Item = f64>>(values: I) -> Option<Span> {
    let (lo, hi) = values.into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return None;
    }
    if hi - lo > 0.0 {
        Some((lo, hi))
    } else {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.5 };
        Some((lo - half, hi + half))
    }
}

/// `(lo, hi)` widened by `fraction` of its length on both sides.
fn padded((lo, hi): Span, fraction: f64) -> Span {
    let pad = (hi - lo) * fraction;
    (lo - pad, hi + pad)
}

/// Reading SVG output back in unit tests.
#[cfg(test)]
mod test_svg {
    /// The trimmed contents of every `<text>` element; panics on bad XML.
    pub fn svg_texts(svg: &str) -> Vec<String> {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .map(|t| t.trim().to_string())
            .collect()
    }

    /// Number of elements named `tag`; panics on bad XML.
    pub fn svg_count(svg: &str, tag: &str) -> usize {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants().filter(|n| n.has_tag_name(tag)).count()
    }
}
