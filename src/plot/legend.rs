//! Legends drawn in a strip below the plot, never over the data: entries
//! flow left to right and wrap into rows.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{FigureStyle, PlotError};

/// Length of a legend's line sample, pixels.
const SAMPLE: i32 = 20;
/// Gap between a sample and its text, and between entries, pixels.
const GAP: i32 = 8;
/// Extra gap after an entry's text, pixels.
const ENTRY_GAP: i32 = 18;
/// Estimated width of one character as a share of the font size (the
/// viewer picks the font, so this is an estimate on the wide side).
const CHAR_WIDTH: f64 = 0.6;
/// Radius of a disc sample, pixels.
const DISC_RADIUS: i32 = 6;
/// Half height of a bar sample, pixels.
const BAR_HALF_HEIGHT: i32 = 5;

/// How a legend entry's sample looks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Swatch {
    /// A line of this colour and width.
    Line(RGBAColor, u32),
    /// A dashed line of this colour.
    Dashed(RGBAColor),
    /// A filled disc with an outline.
    Disc(RGBAColor, RGBColor),
    /// A filled bar with an outline.
    Bar(RGBAColor, RGBColor),
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Entry {
    /// Text.
    pub name: String,
    /// Sample.
    pub swatch: Swatch,
}

impl Entry {
    pub(super) fn new(name: impl Into<String>, swatch: Swatch) -> Self {
        Entry { name: name.into(), swatch }
    }
}

fn row_height(style: &FigureStyle) -> i32 {
    style.label_size as i32 + GAP
}

fn entry_width(entry: &Entry, style: &FigureStyle) -> i32 {
    let text = (entry.name.chars().count() as f64 * CHAR_WIDTH * f64::from(style.label_size)).ceil() as i32;
    SAMPLE + GAP + text + ENTRY_GAP
}

/// Top-left corner of every entry when the strip is `width` pixels wide.
fn layout(entries: &[Entry], style: &FigureStyle, width: u32) -> Vec<(i32, i32)> {
    let margin = style.margin as i32;
    let usable = (width as i32 - 2 * margin).max(1);
    let (mut x, mut y) = (0, 0);
    entries
        .iter()
        .map(|e| {
            let w = entry_width(e, style);
            if x > 0 && x + w > usable {
                x = 0;
                y += row_height(style);
            }
            let at = (margin + x, y + GAP / 2);
            x += w;
            at
        })
        .collect()
}

/// Height of the strip the legend of `entries` needs in a figure `width`
/// pixels wide (0 without entries).
pub(super) fn height(entries: &[Entry], style: &FigureStyle, width: u32) -> u32 {
    match layout(entries, style, width).last() {
        None => 0,
        Some(&(_, y)) => (y + row_height(style) + GAP) as u32,
    }
}

/// Splits `root` into the plot area (returned) and the legend strip below
/// it, and draws the legend of `entries` in the strip.
pub(super) fn below<'a>(
    root: &DrawingArea<SVGBackend<'a>, Shift>,
    entries: &[Entry],
    style: &FigureStyle,
    figure: &str,
) -> Result<DrawingArea<SVGBackend<'a>, Shift>, PlotError> {
    let (width, total) = root.dim_in_pixel();
    let strip = height(entries, style, width);
    let (plot, legend) = root.split_vertically(total.saturating_sub(strip));
    let err = PlotError::draw(figure);
    let font = style.label_font().into_font().color(&BLACK);
    let middle = row_height(style) / 2 - GAP / 2;
    for (entry, (x, y)) in entries.iter().zip(layout(entries, style, width)) {
        let cy = y + middle;
        match entry.swatch {
            Swatch::Line(colour, w) => {
                legend.draw(&PathElement::new(vec![(x, cy), (x + SAMPLE, cy)], colour.stroke_width(w))).map_err(&err)?
            }
            Swatch::Dashed(colour) => legend
                .draw(&DashedPathElement::new(vec![(x, cy), (x + SAMPLE, cy)], 4, 3, colour.stroke_width(2)))
                .map_err(&err)?,
            Swatch::Disc(fill, outline) => {
                let c = (x + SAMPLE / 2, cy);
                legend.draw(&Circle::new(c, DISC_RADIUS, fill.filled())).map_err(&err)?;
                legend.draw(&Circle::new(c, DISC_RADIUS, outline.stroke_width(1))).map_err(&err)?;
            }
            Swatch::Bar(fill, outline) => {
                let corners = [(x, cy - BAR_HALF_HEIGHT), (x + SAMPLE, cy + BAR_HALF_HEIGHT)];
                legend.draw(&Rectangle::new(corners, fill.filled())).map_err(&err)?;
                legend.draw(&Rectangle::new(corners, outline.stroke_width(1))).map_err(&err)?;
            }
        }
        let text_y = cy - style.label_size as i32 / 2;
        legend.draw(&Text::new(entry.name.clone(), (x + SAMPLE + GAP, text_y), font.clone())).map_err(&err)?;
    }
    Ok(plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_wrap_into_rows_and_the_strip_grows() {
        let style = FigureStyle::default();
        let entry = |n: &str| Entry::new(n, Swatch::Line(BLACK.to_rgba(), 2));
        assert_eq!(height(&[], &style, 800), 0);
        let one = height(&[entry("a")], &style, 800);
        assert!(one > 0);
        let long = "x".repeat(40);
        let many: Vec<Entry> = (0..5).map(|_| entry(&long)).collect();
        let corners = layout(&many, &style, 800);
        assert!(corners.iter().map(|c| c.1).max() > corners.iter().map(|c| c.1).min(), "{corners:?}");
        assert!(height(&many, &style, 800) > one);
    }
}
