//! Heat maps of a value over a rectangular grid, with a colour bar and an
//! optional arena drawn on top.

use plotters::prelude::*;

use super::arena::{draw_arena, metre_ranges, region_entries, Arena};
use super::legend;
use super::{axes, bounds, render, Figure, FigureStyle, Labels, PlotError, Ticks};

/// Values on a regular grid of cells covering a rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Left and right edge of the grid.
    pub x_range: (f64, f64),
    /// Bottom and top edge of the grid.
    pub y_range: (f64, f64),
    /// Cells along x.
    pub columns: usize,
    /// Cells along y.
    pub rows: usize,
    /// Row-major values, row 0 at the bottom; NaN marks a cell without a
    /// value (inside a wall, say), drawn in the style's missing colour.
    pub values: Vec<f64>,
}

impl Grid {
    /// Evaluates `f` at every cell centre.
    pub fn sample<F: FnMut([f64; 2]) -> f64>(
        x_range: (f64, f64),
        y_range: (f64, f64),
        columns: usize,
        rows: usize,
        mut f: F,
    ) -> Self {
        let dx = (x_range.1 - x_range.0) / columns as f64;
        let dy = (y_range.1 - y_range.0) / rows as f64;
        let mut values = Vec::with_capacity(columns * rows);
        for r in 0..rows {
            for c in 0..columns {
                values.push(f([x_range.0 + (c as f64 + 0.5) * dx, y_range.0 + (r as f64 + 0.5) * dy]));
            }
        }
        Grid { x_range, y_range, columns, rows, values }
    }

    /// The rectangle of cell `(column, row)`.
    fn cell(&self, column: usize, row: usize) -> [(f64, f64); 2] {
        let dx = (self.x_range.1 - self.x_range.0) / self.columns as f64;
        let dy = (self.y_range.1 - self.y_range.0) / self.rows as f64;
        let x0 = self.x_range.0 + column as f64 * dx;
        let y0 = self.y_range.0 + row as f64 * dy;
        [(x0, y0), (x0 + dx, y0 + dy)]
    }
}

/// A heat map: one coloured rectangle per grid cell (viridis), a colour bar
/// on the right, and an arena's walls and regions on top.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Title and axis descriptions.
    pub labels: Labels,
    /// The values.
    pub grid: Grid,
    /// Caption of the colour bar (what the colours mean).
    pub colour_bar: String,
    /// Walls and regions drawn over the cells (may be empty).
    pub arena: Arena,
}

impl Figure for HeatMap {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.labels.title.as_str();
        let g = &self.grid;
        if g.values.len() != g.columns * g.rows {
            return Err(PlotError::GridShape {
                figure: title.to_string(),
                columns: g.columns,
                rows: g.rows,
                expected: g.columns * g.rows,
                got: g.values.len(),
            });
        }
        if ![g.x_range.0, g.x_range.1, g.y_range.0, g.y_range.1].iter().all(|v| v.is_finite()) {
            return Err(PlotError::non_finite(title, "grid extent"));
        }
        let Some((lo, hi)) = bounds(g.values.iter().copied().filter(|v| v.is_finite())) else {
            return Err(PlotError::empty(title, "no finite grid value"));
        };
        let corners = [[g.x_range.0, g.y_range.0], [g.x_range.1, g.y_range.1]];
        let (xs, ys) = metre_ranges(title, &corners)?;
        let entries = region_entries(&self.arena, style);
        let height = style.aspect_height(xs.1 - xs.0, ys.1 - ys.0, style.colour_bar_width)
            + legend::height(&entries, style, style.width);
        let err = PlotError::draw(title);
        render(title, style.width, height, |root| {
            let plot = legend::below(root, &entries, style, title)?;
            let split = style.width.saturating_sub(style.colour_bar_width);
            let (main, bar) = plot.split_horizontally(split);
            let mut chart = axes(&main, &self.labels, style, (xs, ys), false, Ticks::Decimal)?;
            let cells = (0..g.rows).flat_map(|r| (0..g.columns).map(move |c| (c, r)));
            chart
                .draw_series(cells.map(|(c, r)| {
                    let v = g.values[r * g.columns + c];
                    let colour = if v.is_finite() {
                        // f32 is plenty for choosing a colour.
                        ViridisRGB.get_color_normalized(v as f32, lo as f32, hi as f32)
                    } else {
                        style.missing_colour
                    };
                    Rectangle::new(g.cell(c, r), colour.filled())
                }))
                .map_err(&err)?;
            draw_arena(&mut chart, &self.arena, style, title)?;

            let mut scale = ChartBuilder::on(&bar)
                .caption(self.colour_bar.as_str(), style.label_font())
                .margin(style.margin)
                .x_label_area_size(style.x_label_area)
                .right_y_label_area_size(style.y_label_area)
                .build_cartesian_2d(0.0..1.0, lo..hi)
                .map_err(&err)?;
            scale.configure_mesh().disable_mesh().x_labels(0).label_style(style.label_font()).draw().map_err(&err)?;
            let steps = style.colour_bar_steps.max(1);
            let step = (hi - lo) / steps as f64;
            scale
                .draw_series((0..steps).map(|k| {
                    let v0 = lo + k as f64 * step;
                    let colour = ViridisRGB.get_color_normalized((v0 + step / 2.0) as f32, lo as f32, hi as f32);
                    Rectangle::new([(0.0, v0), (1.0, v0 + step)], colour.filled())
                }))
                .map_err(&err)?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_svg::{svg_count, svg_texts};
    use super::*;

    #[test]
    fn one_rectangle_per_cell_and_a_colour_bar() {
        let grid = Grid::sample((0.0, 4.0), (0.0, 2.0), 4, 2, |p| if p[0] < 1.0 { f64::NAN } else { p[0] + p[1] });
        assert_eq!(grid.values.len(), 8);
        assert!(grid.values[0].is_nan());
        assert_eq!(grid.values[1], 1.5 + 0.5);
        let style = FigureStyle::default();
        let map = HeatMap {
            labels: Labels::new("field", "x (m)", "y (m)"),
            grid,
            colour_bar: "value".into(),
            arena: Arena::default(),
        };
        let svg = map.to_svg(&style).unwrap();
        let texts = svg_texts(&svg);
        assert!(texts.iter().any(|t| t == "value") && texts.iter().any(|t| t == "field"));
        // 8 cells, the colour bar's steps, the background and plot frames.
        assert!(svg_count(&svg, "rect") >= 8 + style.colour_bar_steps);
        let grey =
            format!("#{:02X}{:02X}{:02X}", style.missing_colour.0, style.missing_colour.1, style.missing_colour.2);
        assert!(svg.contains(&grey), "a NaN cell is drawn in the missing colour");
    }

    #[test]
    fn a_grid_of_the_wrong_size_is_refused() {
        let map = HeatMap {
            labels: Labels::new("field", "x", "y"),
            grid: Grid { x_range: (0.0, 1.0), y_range: (0.0, 1.0), columns: 2, rows: 2, values: vec![1.0; 3] },
            colour_bar: String::new(),
            arena: Arena::default(),
        };
        assert!(matches!(map.to_svg(&FigureStyle::default()), Err(PlotError::GridShape { expected: 4, got: 3, .. })));
    }
}
