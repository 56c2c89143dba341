//! Line charts with several named series.

use plotters::prelude::*;

use super::{axes, bounds, legend, padded, render, Figure, FigureStyle, Labels, PlotError};

/// Fraction of the data range left blank around a line chart's data.
const LINE_PAD: f64 = 0.05;
/// Length of a legend's line sample, pixels.
pub(super) const LEGEND_SAMPLE: i32 = 20;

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

/// Several series on shared axes, with a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title and axis descriptions.
    pub labels: Labels,
    /// The lines, coloured by position in the style's palette.
    pub series: Vec<Series>,
    /// Draw a dot at every point as well as the line.
    pub markers: bool,
}

impl LineChart {
    /// A chart without point markers.
    pub fn new(labels: Labels, series: Vec<Series>) -> Self {
        LineChart { labels, series, markers: false }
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
        let points = || self.series.iter().flat_map(|s| s.points.iter());
        let (Some(xs), Some(ys)) = (bounds(points().map(|p| p[0])), bounds(points().map(|p| p[1]))) else {
            return Err(PlotError::empty(title, "no points in any series"));
        };
        let (xs, ys) = (padded(xs, LINE_PAD), padded(ys, LINE_PAD));
        let err = PlotError::draw(title);
        render(title, style.width, style.height, |root| {
            let mut chart = axes(root, &self.labels, style, (xs, ys), true)?;
            for (i, s) in self.series.iter().enumerate() {
                let line = style.colour(i).stroke_width(style.line_width);
                chart
                    .draw_series(LineSeries::new(s.points.iter().map(|p| (p[0], p[1])), line))
                    .map_err(&err)?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], line));
                if self.markers {
                    let dot = style.colour(i).filled();
                    let radius = style.line_width * 2;
                    chart.draw_series(s.points.iter().map(|p| Circle::new((p[0], p[1]), radius, dot))).map_err(&err)?;
                }
            }
            legend(&mut chart, style, title)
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
    fn rejects_nan_and_empty_input() {
        let labels = Labels::new("bad", "x", "y");
        let nan = LineChart::new(labels.clone(), vec![Series::new("s", vec![[0.0, f64::NAN]])]);
        assert!(matches!(nan.to_svg(&FigureStyle::default()), Err(PlotError::NonFinite { .. })));
        let empty = LineChart::new(labels, vec![Series::new("s", vec![])]);
        assert!(matches!(empty.to_svg(&FigureStyle::default()), Err(PlotError::Empty { .. })));
    }
}
