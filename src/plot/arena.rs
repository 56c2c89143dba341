//! Arena drawings: walls as thick segments, regions as discs, and many
//! paths coloured by group.

use plotters::prelude::*;

use super::line::LEGEND_SAMPLE;
use super::{axes, bounds, legend, padded, render, Chart, Figure, FigureStyle, Labels, PlotError, Span};

/// Fraction of the arena's extent left blank around it.
const ARENA_PAD: f64 = 0.03;
/// Vertices of the polygon that stands for a disc.
const DISC_VERTICES: usize = 48;
/// Opacity of a region's fill.
const REGION_OPACITY: f64 = 0.35;

/// A wall: the segment from `a` to `b`, `width` metres thick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end point.
    pub a: [f64; 2],
    /// Second end point.
    pub b: [f64; 2],
    /// Thickness, metres (drawn at least one pixel wide).
    pub width: f64,
}

/// A named disc on the floor (start region, goal region, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Legend entry.
    pub name: String,
    /// Centre.
    pub center: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
}

/// The fixed parts of a floor plan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Arena {
    /// Walls.
    pub walls: Vec<Segment>,
    /// Regions, coloured by position in the style's region palette.
    pub regions: Vec<Region>,
}

impl Arena {
    /// Every wall end point and the bounding points of every region.
    fn extent_points(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        let walls = self.walls.iter().flat_map(|w| [w.a, w.b]);
        let regions = self.regions.iter().flat_map(|r| {
            let [x, y] = r.center;
            [[x - r.radius, y - r.radius], [x + r.radius, y + r.radius]]
        });
        walls.chain(regions)
    }

    /// Checks that every coordinate is finite.
    fn check(&self, figure: &str) -> Result<(), PlotError> {
        if self.walls.iter().any(|w| !(w.a.iter().chain(&w.b).all(|v| v.is_finite()) && w.width.is_finite())) {
            return Err(PlotError::non_finite(figure, "walls"));
        }
        if let Some(r) = self.regions.iter().find(|r| !(r.center.iter().all(|v| v.is_finite()) && r.radius.is_finite()))
        {
            return Err(PlotError::non_finite(figure, &r.name));
        }
        Ok(())
    }
}

/// A named group of paths drawn in one colour (real traces, a policy's
/// episodes, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct PathGroup {
    /// Legend entry.
    pub name: String,
    /// Polylines, one per walk.
    pub paths: Vec<Vec<[f64; 2]>>,
}

impl PathGroup {
    /// A group from a name and its paths.
    pub fn new(name: impl Into<String>, paths: Vec<Vec<[f64; 2]>>) -> Self {
        PathGroup { name: name.into(), paths }
    }
}

/// An arena with path groups drawn on top, later groups over earlier ones.
#[derive(Debug, Clone, PartialEq)]
pub struct ArenaPlot {
    /// Title and axis descriptions.
    pub labels: Labels,
    /// Walls and regions.
    pub arena: Arena,
    /// Paths, coloured by position in the style's palette.
    pub groups: Vec<PathGroup>,
}

/// x and y ranges covering `points`, padded.
pub(super) fn metre_ranges(figure: &str, points: &[[f64; 2]]) -> Result<(Span, Span), PlotError> {
    let xs = bounds(points.iter().map(|p| p[0]));
    let ys = bounds(points.iter().map(|p| p[1]));
    match (xs, ys) {
        (Some(xs), Some(ys)) => Ok((padded(xs, ARENA_PAD), padded(ys, ARENA_PAD))),
        _ => Err(PlotError::empty(figure, "no walls, regions or paths")),
    }
}

/// Draws walls and regions (with legend entries for the regions).
pub(super) fn draw_arena(
    chart: &mut Chart<'_, '_>,
    arena: &Arena,
    style: &FigureStyle,
    figure: &str,
) -> Result<(), PlotError> {
    let err = PlotError::draw(figure);
    let (x_pixels, _) = chart.plotting_area().get_pixel_range();
    let x_range = chart.x_range();
    let pixels_per_metre = f64::from(x_pixels.end - x_pixels.start) / (x_range.end - x_range.start);
    for wall in &arena.walls {
        // Rounded to whole pixels: SVG stroke widths are integers here.
        let width = (wall.width * pixels_per_metre).round().max(1.0) as u32;
        let stroke = style.wall_colour.stroke_width(width);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(wall.a[0], wall.a[1]), (wall.b[0], wall.b[1])],
                stroke,
            )))
            .map_err(&err)?;
    }
    for (i, region) in arena.regions.iter().enumerate() {
        let fill = style.region_colour(i).mix(REGION_OPACITY).filled();
        let outline = style.region_colour(i).stroke_width(1);
        let ring: Vec<(f64, f64)> = (0..DISC_VERTICES)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / DISC_VERTICES as f64;
                (region.center[0] + region.radius * a.cos(), region.center[1] + region.radius * a.sin())
            })
            .collect();
        let mut closed = ring.clone();
        closed.push(ring[0]);
        chart
            .draw_series(std::iter::once(Polygon::new(ring, fill)))
            .map_err(&err)?
            .label(region.name.as_str())
            .legend(move |(x, y)| Circle::new((x + LEGEND_SAMPLE / 2, y), 5, fill));
        chart.draw_series(std::iter::once(PathElement::new(closed, outline))).map_err(&err)?;
    }
    Ok(())
}

impl Figure for ArenaPlot {
    fn to_svg(&self, style: &FigureStyle) -> Result<String, PlotError> {
        let title = self.labels.title.as_str();
        self.arena.check(title)?;
        for g in &self.groups {
            if g.paths.iter().flatten().flatten().any(|v| !v.is_finite()) {
                return Err(PlotError::non_finite(title, &g.name));
            }
        }
        let path_points = self.groups.iter().flat_map(|g| g.paths.iter().flatten().copied());
        let points: Vec<[f64; 2]> = self.arena.extent_points().chain(path_points).collect();
        let (xs, ys) = metre_ranges(title, &points)?;
        let height = style.aspect_height(xs.1 - xs.0, ys.1 - ys.0, 0);
        let err = PlotError::draw(title);
        render(title, style.width, height, |root| {
            let mut chart = axes(root, &self.labels, style, (xs, ys), false)?;
            draw_arena(&mut chart, &self.arena, style, title)?;
            for (i, group) in self.groups.iter().enumerate() {
                let line = style.colour(i).mix(style.path_opacity).stroke_width(style.line_width);
                let legend_line = style.colour(i).stroke_width(style.line_width);
                for (k, path) in group.paths.iter().enumerate() {
                    let drawn =
                        chart.draw_series(LineSeries::new(path.iter().map(|p| (p[0], p[1])), line)).map_err(&err)?;
                    // One legend entry per group, however many paths it has.
                    if k == 0 {
                        drawn
                            .label(group.name.as_str())
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], legend_line));
                    }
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

    fn arena() -> Arena {
        Arena {
            walls: vec![
                Segment { a: [0.0, 0.0], b: [10.0, 0.0], width: 0.2 },
                Segment { a: [0.0, 5.0], b: [10.0, 5.0], width: 0.2 },
            ],
            regions: vec![
                Region { name: "start".into(), center: [1.0, 2.5], radius: 0.5 },
                Region { name: "goal".into(), center: [9.0, 2.5], radius: 0.5 },
            ],
        }
    }

    #[test]
    fn draws_walls_regions_and_one_legend_entry_per_group() {
        let plot = ArenaPlot {
            labels: Labels::new("paths", "x (m)", "y (m)"),
            arena: arena(),
            groups: vec![
                PathGroup::new("real", vec![vec![[1.0, 2.5], [9.0, 2.5]], vec![[1.0, 2.0], [9.0, 3.0]]]),
                PathGroup::new("learned", vec![vec![[1.0, 3.0], [5.0, 4.0], [9.0, 2.0]]]),
            ],
        };
        let svg = plot.to_svg(&FigureStyle::default()).unwrap();
        let texts = svg_texts(&svg);
        for name in ["start", "goal", "real", "learned", "paths"] {
            assert_eq!(texts.iter().filter(|t| *t == name).count(), 1, "{name} in {texts:?}");
        }
        assert_eq!(svg_count(&svg, "polygon"), 2);
    }

    #[test]
    fn aspect_ratio_follows_the_arena() {
        let style = FigureStyle::default();
        assert!(style.aspect_height(10.0, 5.0, 0) < style.aspect_height(10.0, 10.0, 0));
    }

    #[test]
    fn rejects_a_nan_path() {
        let plot = ArenaPlot {
            labels: Labels::new("paths", "x", "y"),
            arena: arena(),
            groups: vec![PathGroup::new("bad", vec![vec![[f64::NAN, 0.0]]])],
        };
        match plot.to_svg(&FigureStyle::default()) {
            Err(PlotError::NonFinite { series, .. }) => assert_eq!(series, "bad"),
            other => panic!("{other:?}"),
        }
    }
}
