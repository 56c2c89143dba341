//! Box plots: the distributions of a few samples side by side, in one or
//! more panels (one per measured quantity), used by the study report and
//! the sweep aggregate alike.

use plotters::prelude::*;

use super::legend::{self, Entry, Swatch};
use super::{bounds, padded, render, Figure, FigureStyle, PlotError, Sample};

/// Whiskers reach the most extreme value within this many interquartile
/// ranges of the box (Tukey's rule); values beyond are drawn as dots.
const WHISKER_IQR: f64 = 1.5;
/// Half the width of a box, in category units (categories are 1 apart).
const BOX_HALF_WIDTH: f64 = 0.3;
/// Fraction of the values' range left blank above and below.
const BOX_PAD: f64 = 0.08;
/// Radius of an outlier dot, pixels.
const OUTLIER_RADIUS: u32 = 3;

/// One panel: the samples of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPanel {
    /// Caption of the panel (the quantity).
    pub title: String,
    /// y-axis description (the unit).
    pub y: String,
    /// One sample per group; sample `i` of every panel belongs to group
    /// `i` (its colour and legend entry come from the first panel).
    pub samples: Vec<Sample>,
}

/// Panels of box plots in rows of `columns` under one title, with a legend of the
/// groups below them. Each box spans the quartiles (linear interpolation),
/// the bar inside is the median, the whiskers reach the most extreme
/// values within 1.5 interquartile ranges of the box, and the values
/// beyond are drawn as dots. Under each box: the number of values.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPlot {
    /// Caption above all panels.
    pub title: String,
    /// The panels, left to right, row by row.
    pub panels: Vec<BoxPanel>,
    /// Panels per row (at least 1; more than there are panels is one row).
    pub columns: usize,
}

/// Quartiles, whiskers and outliers of one sample.
#[derive(Debug, Clone, PartialEq)]
struct BoxStats {
    q1: f64,
    median: f64,
    q3: f64,
    low_whisker: f64,
    high_whisker: f64,
    outliers: Vec<f64>,
}

/// The `q` quantile of sorted `v` (not empty), interpolating linearly
/// between order statistics (NumPy's default).
fn quantile(v: &[f64], q: f64) -> f64 {
    let at = q * (v.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (at - lo as f64)
}

impl BoxStats {
    /// `None` for an empty sample.
    fn of(values: &[f64]) -> Option<Self> {
        let mut v = values.to_vec();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let (q1, median, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
        let reach = WHISKER_IQR * (q3 - q1);
        let inside = || v.iter().copied().filter(|&x| x >= q1 - reach && x <= q3 + reach);
        Some(BoxStats {
            q1,
            median,
            q3,
            low_whisker: inside().fold(q1, f64::min),
            high_whisker: inside().fold(q3, f64::max),
            outliers: v.iter().copied().filter(|&x| x < q1 - reach || x > q3 + reach).collect(),
        })
    }
}

impl Figure for BoxPlot {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.title.as_str();
        for s in self.panels.iter().flat_map(|p| &p.samples) {
            if s.values.iter().any(|v| !v.is_finite()) {
                return Err(PlotError::non_finite(title, &s.name));
            }
        }
        let Some(first) = self.panels.first() else {
            return Err(PlotError::empty(title, "no panels"));
        };
        let entries: Vec<Entry> = (first.samples.iter().enumerate())
            .map(|(i, s)| {
                Entry::new(s.name.as_str(), Swatch::Bar(style.colour(i).mix(style.bar_opacity), style.colour(i)))
            })
            .collect();
        let columns = self.columns.clamp(1, self.panels.len());
        let rows = self.panels.len().div_ceil(columns);
        // Rows after the first get 3/5 of a figure's height each.
        let rows_height = style.height + style.height * 3 / 5 * (rows as u32 - 1);
        let height = rows_height + legend::height(&entries, style, style.width);
        let err = PlotError::draw(title);
        render(title, style.width, height, |root| {
            let plot = legend::below(root, &entries, style, title)?;
            let plot = plot.titled(title, style.title_font()).map_err(&err)?;
            let areas = plot.split_evenly((rows, columns));
            for (panel, area) in self.panels.iter().zip(&areas) {
                draw_panel(panel, area, style, title)?;
            }
            Ok(())
        })
    }
}

fn draw_panel(
    panel: &BoxPanel,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    style: &FigureStyle,
    figure: &str,
) -> Result<(), PlotError> {
    let err = PlotError::draw(figure);
    let groups = panel.samples.len().max(1);
    let ys = bounds(panel.samples.iter().flat_map(|s| s.values.iter().copied())).unwrap_or((0.0, 1.0));
    let ys = padded(ys, BOX_PAD);
    let counts: Vec<usize> = panel.samples.iter().map(|s| s.values.len()).collect();
    let count_label = |x: &f64| {
        // Ticks sit on whole numbers, one per group.
        let i = x.round();
        if i >= 0.0 {
            counts.get(i as usize).map_or(String::new(), |n| format!("n = {n}"))
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title.as_str(), style.label_font())
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area)
        .build_cartesian_2d(-0.5..(groups as f64 - 0.5), ys.0..ys.1)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        // Only the major lines: the boxes are the data.
        .light_line_style(TRANSPARENT)
        .x_labels(groups)
        .x_label_formatter(&count_label)
        .y_desc(panel.y.as_str())
        .label_style(style.label_font())
        .draw()
        .map_err(&err)?;
    for (i, sample) in panel.samples.iter().enumerate() {
        let Some(b) = BoxStats::of(&sample.values) else { continue };
        let colour = style.colour(i);
        let edge = colour.stroke_width(style.line_width);
        let x = i as f64;
        let (left, right) = (x - BOX_HALF_WIDTH, x + BOX_HALF_WIDTH);
        let corners = [(left, b.q1), (right, b.q3)];
        chart
            .draw_series([
                Rectangle::new(corners, colour.mix(style.bar_opacity).filled()),
                Rectangle::new(corners, edge),
            ])
            .map_err(&err)?;
        let cap = BOX_HALF_WIDTH / 2.0;
        let lines = [
            vec![(left, b.median), (right, b.median)],
            vec![(x, b.q3), (x, b.high_whisker)],
            vec![(x, b.q1), (x, b.low_whisker)],
            vec![(x - cap, b.high_whisker), (x + cap, b.high_whisker)],
            vec![(x - cap, b.low_whisker), (x + cap, b.low_whisker)],
        ];
        chart.draw_series(lines.into_iter().map(|l| PathElement::new(l, edge))).map_err(&err)?;
        chart
            .draw_series(b.outliers.iter().map(|&v| Circle::new((x, v), OUTLIER_RADIUS, colour.stroke_width(1))))
            .map_err(&err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_svg::svg_texts;
    use super::*;

    #[test]
    fn quartiles_whiskers_and_outliers() {
        let b = BoxStats::of(&[5.0, 1.0, 2.0, 3.0, 4.0, 100.0]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (2.25, 3.5, 4.75));
        assert_eq!((b.low_whisker, b.high_whisker), (1.0, 5.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert_eq!(BoxStats::of(&[]), None);
        let one = BoxStats::of(&[2.0]).unwrap();
        assert_eq!((one.q1, one.median, one.q3, one.low_whisker, one.high_whisker), (2.0, 2.0, 2.0, 2.0, 2.0));
    }

    #[test]
    fn one_box_per_sample_and_panel_with_counts_and_a_legend() {
        let panel = |title: &str| BoxPanel {
            title: title.into(),
            y: "m".into(),
            samples: vec![Sample::new("a", vec![1.0, 2.0, 3.0]), Sample::new("b", vec![])],
        };
        let plot = BoxPlot { title: "distributions".into(), panels: vec![panel("length"), panel("time")], columns: 2 };
        let svg = plot.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        for t in ["distributions", "length", "time", "a", "b"] {
            assert_eq!(texts.iter().filter(|x| *x == t).count(), 1, "{t} in {texts:?}");
        }
        assert_eq!(texts.iter().filter(|t| *t == "n = 3").count(), 2, "{texts:?}");
        assert_eq!(texts.iter().filter(|t| *t == "n = 0").count(), 2, "{texts:?}");
        let bad = BoxPlot {
            title: "bad".into(),
            panels: vec![BoxPanel {
                title: "x".into(),
                y: String::new(),
                samples: vec![Sample::new("s", vec![f64::NAN])],
            }],
            columns: 1,
        };
        assert!(matches!(bad.to_svg(&FigureStyle::default()), Err(PlotError::NonFinite { .. })));
    }
}
