//! Box plots: per named group of values, the box from the first to the
//! third quartile, the median, whiskers to the smallest and largest value
//! and every value as a dot (sweeps have a handful of seeds per group, so
//! the dots say more than outlier rules would). Several panels, each with
//! its own y axis, share one figure.

use plotters::prelude::*;

use super::{bounds, padded, render, Figure, FigureStyle, Labels, PlotError};

/// Fraction of the value range left blank above and below the data.
const BOX_PAD: f64 = 0.08;
/// Width of a box in units of the group spacing.
const BOX_WIDTH: f64 = 0.6;
/// Dot radius as a multiple of the line width.
const DOT_SCALE: u32 = 2;

/// One named group of values (one box).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxGroup {
    /// Label under the box.
    pub name: String,
    /// The values.
    pub values: Vec<f64>,
}

impl BoxGroup {
    /// A group from its label and values.
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        BoxGroup { name: name.into(), values }
    }
}

/// One panel: a box per group on a shared y axis.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPanel {
    /// Title and axis descriptions.
    pub labels: Labels,
    /// The boxes, left to right.
    pub groups: Vec<BoxGroup>,
}

/// Panels of box plots in a grid of `columns` columns, under one title.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPlot {
    /// Caption of the whole figure.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<BoxPanel>,
    /// Panels per row.
    pub columns: usize,
}

/// The `q`-quantile of sorted `values` (linear between order statistics).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let at = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (at - lo as f64)
}

impl Figure for BoxPlot {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.title.as_str();
        for panel in &self.panels {
            for g in &panel.groups {
                if g.values.iter().any(|v| !v.is_finite()) {
                    return Err(PlotError::non_finite(&panel.labels.title, &g.name));
                }
            }
        }
        let drawn: Vec<&BoxPanel> =
            self.panels.iter().filter(|p| p.groups.iter().any(|g| !g.values.is_empty())).collect();
        if drawn.is_empty() {
            return Err(PlotError::empty(title, "no values in any panel"));
        }
        let columns = self.columns.clamp(1, drawn.len());
        let rows = drawn.len().div_ceil(columns);
        let panel_height = style.height * 3 / 5;
        let height = style.title_size * 2 + panel_height * rows as u32;
        let width = style.width.max(style.width / 2 * columns as u32);
        let err = PlotError::draw(title);
        render(title, width, height, |root| {
            let body = root.titled(title, style.title_font()).map_err(&err)?;
            let areas = body.split_evenly((rows, columns));
            for (panel, area) in drawn.iter().zip(areas.iter()) {
                draw_panel(panel, area, style)?;
            }
            Ok(())
        })
    }
}

fn draw_panel(
    panel: &BoxPanel,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    style: &FigureStyle,
) -> Result<(), PlotError> {
    let err = PlotError::draw(&panel.labels.title);
    let values = || panel.groups.iter().flat_map(|g| g.values.iter().copied());
    let ys = padded(bounds(values()).unwrap_or((0.0, 1.0)), BOX_PAD);
    let n = panel.groups.len();
    let names: Vec<&str> = panel.groups.iter().map(|g| g.name.as_str()).collect();
    let label_of = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
            names[i as usize].to_string()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(panel.labels.title.as_str(), style.label_font())
        .margin(style.margin)
        .x_label_area_size(style.x_label_area)
        .y_label_area_size(style.y_label_area)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), ys.0..ys.1)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&label_of)
        .x_desc(panel.labels.x.as_str())
        .y_desc(panel.labels.y.as_str())
        .label_style(style.label_font())
        .draw()
        .map_err(&err)?;
    for (i, g) in panel.groups.iter().enumerate() {
        if g.values.is_empty() {
            continue;
        }
        let mut sorted = g.values.clone();
        sorted.sort_by(f64::total_cmp);
        let (min, q1, median, q3, max) = (
            sorted[0],
            quantile(&sorted, 0.25),
            quantile(&sorted, 0.5),
            quantile(&sorted, 0.75),
            sorted[sorted.len() - 1],
        );
        let x = i as f64;
        let half = BOX_WIDTH / 2.0;
        let colour = style.colour(i);
        let line = colour.stroke_width(style.line_width);
        chart
            .draw_series([Rectangle::new([(x - half, q1), (x + half, q3)], colour.mix(style.bar_opacity).filled())])
            .map_err(&err)?;
        chart.draw_series([Rectangle::new([(x - half, q1), (x + half, q3)], line)]).map_err(&err)?;
        let segments = [
            vec![(x - half, median), (x + half, median)],
            vec![(x, q3), (x, max)],
            vec![(x, min), (x, q1)],
            vec![(x - half / 2.0, max), (x + half / 2.0, max)],
            vec![(x - half / 2.0, min), (x + half / 2.0, min)],
        ];
        chart
            .draw_series(segments.into_iter().map(|s| PathElement::new(s, BLACK.stroke_width(style.line_width))))
            .map_err(&err)?;
        let dot = BLACK.filled();
        chart
            .draw_series(sorted.iter().map(|&v| Circle::new((x, v), style.line_width * DOT_SCALE, dot)))
            .map_err(&err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_svg::{svg_count, svg_texts};
    use super::*;

    fn panel(title: &str, groups: Vec<BoxGroup>) -> BoxPanel {
        BoxPanel { labels: Labels::new(title, "setting", "value"), groups }
    }

    #[test]
    fn draws_a_box_and_a_dot_per_value_with_the_group_labels() {
        let plot = BoxPlot {
            title: "bo-050".into(),
            panels: vec![
                panel("success", vec![BoxGroup::new("default", vec![1.0, 0.5, 0.75])]),
                panel("length ratio", vec![BoxGroup::new("a", vec![1.0, 1.1]), BoxGroup::new("b", vec![0.9])]),
            ],
            columns: 2,
        };
        let svg = plot.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        for label in ["bo-050", "success", "length ratio", "default", "a", "b"] {
            assert!(texts.iter().any(|t| t == label), "{label} in {texts:?}");
        }
        assert_eq!(svg_count(&svg, "circle"), 6, "one dot per value");
    }

    #[test]
    fn quartiles_interpolate() {
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.25), 2.0);
        assert_eq!(quantile(&[1.0, 2.0], 0.5), 1.5);
        assert_eq!(quantile(&[7.0], 0.75), 7.0);
    }

    #[test]
    fn rejects_nan_and_empty_input() {
        let nan = BoxPlot {
            title: "t".into(),
            panels: vec![panel("p", vec![BoxGroup::new("g", vec![f64::NAN])])],
            columns: 1,
        };
        assert!(matches!(nan.to_svg(&FigureStyle::default()), Err(PlotError::NonFinite { .. })));
        let empty =
            BoxPlot { title: "t".into(), panels: vec![panel("p", vec![BoxGroup::new("g", vec![])])], columns: 1 };
        assert!(matches!(empty.to_svg(&FigureStyle::default()), Err(PlotError::Empty { .. })));
    }
}
