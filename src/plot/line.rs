//! Line charts with several named series.

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::legend::{self, Entry, Swatch};
use super::{axes, bounds, padded, render, Figure, FigureStyle, Labels, PlotError, Ticks};

/// Fraction of the data range left blank around a line chart's data.
const LINE_PAD: f64 = 0.05;
/// Length of a vertical marker's dashes and the gaps between them, pixels.
const DASH: u32 = 6;

/// One named line: `(x, y)` points drawn in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points in drawing order.
    pub points: Vec<[f64; 2]>,
}

impl Series {
    /// A series from a name and its points.
    pub fn new(name: impl Into<String>, points: Vec<[f64; 2]>) -> Self {
        Series { name: name.into(), points }
    }
}

/// A dashed vertical line across the chart at `x` (the best iteration,
/// say), with a legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalMarker {
    /// Where, in x units.
    pub x: f64,
    /// Legend entry.
    pub name: String,
}

/// Several series on shared axes, with a legend below the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title and axis descriptions.
    pub labels: Labels,
    /// The lines, coloured by position in the style's palette.
    pub series: Vec<Series>,
    /// Draw a dot at every point as well as the line.
    pub markers: bool,
    /// Whole-number ticks on the x axis (iterations, indices, episodes).
    pub integer_x: bool,
    /// Dashed vertical lines, drawn in the wall colour.
    pub vertical_markers: Vec<VerticalMarker>,
}

impl LineChart {
    /// A chart without point markers, vertical markers or integer ticks.
    pub fn new(labels: Labels, series: Vec<Series>) -> Self {
        LineChart { labels, series, markers: false, integer_x: false, vertical_markers: Vec::new() }
    }
}

impl Figure for LineChart {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.labels.title.as_str();
        for s in &self.series {
            if s.points.iter().flatten().any(|v| !v.is_finite()) {
                return Err(PlotError::non_finite(title, &s.name));
            }
        }
        if let Some(m) = self.vertical_markers.iter().find(|m| !m.x.is_finite()) {
            return Err(PlotError::non_finite(title, &m.name));
        }
        let points = || self.series.iter().flat_map(|s| s.points.iter());
        let marker_xs = self.vertical_markers.iter().map(|m| m.x);
        let (Some(xs), Some(ys)) = (bounds(points().map(|p| p[0]).chain(marker_xs)), bounds(points().map(|p| p[1])))
        else {
            return Err(PlotError::empty(title, "no points in any series"));
        };
        let (xs, ys) = (padded(xs, LINE_PAD), padded(ys, LINE_PAD));
        let mut entries: Vec<Entry> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| Entry::new(s.name.as_str(), Swatch::Line(style.colour(i).to_rgba(), style.line_width)))
            .collect();
        entries.extend(
            self.vertical_markers
                .iter()
                .map(|m| Entry::new(m.name.as_str(), Swatch::Dashed(style.wall_colour.to_rgba()))),
        );
        let height = style.height + legend::height(&entries, style, style.width);
        let err = PlotError::draw(title);
        let x_ticks = if self.integer_x { Ticks::Integer } else { Ticks::Decimal };
        render(title, style.width, height, |root| {
            let plot = legend::below(root, &entries, style, title)?;
            let mut chart = axes(&plot, &self.labels, style, (xs, ys), true, x_ticks)?;
            for m in &self.vertical_markers {
                let line = style.wall_colour.stroke_width(style.line_width);
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        vec![(m.x, ys.0), (m.x, ys.1)],
                        DASH,
                        DASH,
                        line,
                    )))
                    .map_err(&err)?;
            }
            for (i, s) in self.series.iter().enumerate() {
                let line = style.colour(i).stroke_width(style.line_width);
                chart.draw_series(LineSeries::new(s.points.iter().map(|p| (p[0], p[1])), line)).map_err(&err)?;
                if self.markers {
                    let dot = style.colour(i).filled();
                    let radius = style.line_width * 2;
                    chart.draw_series(s.points.iter().map(|p| Circle::new((p[0], p[1]), radius, dot))).map_err(&err)?;
                }
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_svg::{svg_count, svg_texts};
    use super::*;

    #[test]
    fn draws_one_polyline_per_series_and_a_legend() {
        let chart = LineChart::new(
            Labels::new("curves", "iteration", "value"),
            vec![
                Series::new("alpha", vec![[0.0, 1.0], [1.0, 2.0], [2.0, 1.5]]),
                Series::new("beta", vec![[0.0, 0.5], [2.0, 0.25]]),
            ],
        );
        let svg = chart.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        for label in ["alpha", "beta", "curves", "iteration", "value"] {
            assert!(texts.iter().any(|t| t == label), "{label} in {texts:?}");
        }
        assert!(svg_count(&svg, "polyline") >= 2);
    }

    #[test]
    fn integer_ticks_and_a_vertical_marker() {
        let mut chart = LineChart::new(
            Labels::new("iterations", "iteration", "value"),
            // y far from x, so that every small number is an x tick.
            vec![Series::new("s", vec![[0.0, 100.0], [1.0, 200.0], [2.0, 150.0]])],
        );
        chart.integer_x = true;
        chart.vertical_markers.push(VerticalMarker { x: 1.0, name: "best iteration 1".into() });
        let svg = chart.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        assert!(texts.iter().any(|t| t == "best iteration 1"), "{texts:?}");
        // The tick labels of the x axis: 0, 1, 2 and nothing in between.
        for tick in ["0", "1", "2"] {
            assert!(texts.iter().any(|t| t == tick), "{tick} in {texts:?}");
        }
        let x_ticks: Vec<&String> = texts.iter().filter(|t| t.parse::<f64>().is_ok_and(|v| v < 50.0)).collect();
        assert!(x_ticks.iter().all(|t| t.parse::<i64>().is_ok()), "{x_ticks:?}");
    }

    #[test]
    fn rejects_nan_and_empty_input() {
        let labels = Labels::new("bad", "x", "y");
        let nan = LineChart::new(labels.clone(), vec![Series::new("s", vec![[0.0, f64::NAN]])]);
        assert!(matches!(nan.to_svg(&FigureStyle::default()), Err(PlotError::NonFinite { .. })));
        let empty = LineChart::new(labels, vec![Series::new("s", vec![])]);
        assert!(matches!(empty.to_svg(&FigureStyle::default()), Err(PlotError::Empty { .. })));
    }
}
