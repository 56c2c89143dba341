//! Arena drawings: walls as the capsules the physics uses, regions as
//! discs, and many paths coloured by group.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use plotters::prelude::*;

use super::legend::{self, Entry, Swatch};
use super::{axes, bounds, padded, render, Chart, Figure, FigureStyle, Labels, PlotError, Span, Ticks};

/// Fraction of the arena's extent left blank around it.
const ARENA_PAD: f64 = 0.03;
/// Vertices of the polygon that stands for a disc.
const DISC_VERTICES: usize = 48;
/// Vertices of the polygon that stands for a wall's round end.
const CAP_VERTICES: usize = 12;
/// Opacity of a region's fill.
const REGION_OPACITY: f64 = 0.35;

/// A wall: the segment from `a` to `b` swept by a disc of diameter
/// `width` (a capsule, as the physics and the sensor treat walls).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end point.
    pub a: [f64; 2],
    /// Second end point.
    pub b: [f64; 2],
    /// Thickness, metres (the centre line is drawn one pixel wide as well,
    /// so a wall of no thickness stays visible).
    pub width: f64,
}

impl Segment {
    /// The outline of the capsule: a half circle around `b`, then one
    /// around `a`, joined by the two sides.
    fn capsule(&self) -> Vec<(f64, f64)> {
        let r = self.width / 2.0;
        let (dx, dy) = (self.b[0] - self.a[0], self.b[1] - self.a[1]);
        let along = if dx == 0.0 && dy == 0.0 { 0.0 } else { dy.atan2(dx) };
        let cap = |centre: [f64; 2], from: f64| {
            (0..=CAP_VERTICES).map(move |k| {
                let t = from + PI * k as f64 / CAP_VERTICES as f64;
                (centre[0] + r * t.cos(), centre[1] + r * t.sin())
            })
        };
        cap(self.b, along - FRAC_PI_2).chain(cap(self.a, along + FRAC_PI_2)).collect()
    }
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
    /// Line width, pixels (`None`: the style's line width).
    pub line_width: Option<u32>,
}

impl PathGroup {
    /// A group from a name and its paths, drawn at the style's line width.
    pub fn new(name: impl Into<String>, paths: Vec<Vec<[f64; 2]>>) -> Self {
        PathGroup { name: name.into(), paths, line_width: None }
    }

    /// The same group drawn `pixels` wide.
    pub fn with_line_width(mut self, pixels: u32) -> Self {
        self.line_width = Some(pixels);
        self
    }
}

/// An arena with path groups drawn on it. Groups are listed in legend
/// order and drawn in reverse, so the **first group is on top** (the
/// reference the others are compared with stays visible). The legend sits
/// below the plot, never over the arena.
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

/// The legend entries of the arena's regions.
pub(super) fn region_entries(arena: &Arena, style: &FigureStyle) -> Vec<Entry> {
    (arena.regions.iter().enumerate())
        .map(|(i, r)| {
            let colour = style.region_colour(i);
            Entry::new(r.name.as_str(), Swatch::Disc(colour.mix(REGION_OPACITY), colour))
        })
        .collect()
}

/// Draws walls (capsules) and regions (discs).
pub(super) fn draw_arena(
    chart: &mut Chart<'_, '_>,
    arena: &Arena,
    style: &FigureStyle,
    figure: &str,
) -> Result<(), PlotError> {
    let err = PlotError::draw(figure);
    for wall in &arena.walls {
        chart.draw_series(std::iter::once(Polygon::new(wall.capsule(), style.wall_colour.filled()))).map_err(&err)?;
        let centre = vec![(wall.a[0], wall.a[1]), (wall.b[0], wall.b[1])];
        chart
            .draw_series(std::iter::once(PathElement::new(centre, style.wall_colour.stroke_width(1))))
            .map_err(&err)?;
    }
    for (i, region) in arena.regions.iter().enumerate() {
        let fill = style.region_colour(i).mix(REGION_OPACITY).filled();
        let outline = style.region_colour(i).stroke_width(1);
        let ring: Vec<(f64, f64)> = (0..DISC_VERTICES)
            .map(|k| {
                let a = TAU * k as f64 / DISC_VERTICES as f64;
                (region.center[0] + region.radius * a.cos(), region.center[1] + region.radius * a.sin())
            })
            .collect();
        let mut closed = ring.clone();
        closed.push(ring[0]);
        chart.draw_series(std::iter::once(Polygon::new(ring, fill))).map_err(&err)?;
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
        let width = |g: &PathGroup| g.line_width.unwrap_or(style.line_width);
        let mut entries: Vec<Entry> = (self.groups.iter().enumerate())
            .map(|(i, g)| Entry::new(g.name.as_str(), Swatch::Line(style.colour(i).to_rgba(), width(g).max(2))))
            .collect();
        entries.extend(region_entries(&self.arena, style));
        let height = style.aspect_height(xs.1 - xs.0, ys.1 - ys.0, 0) + legend::height(&entries, style, style.width);
        let err = PlotError::draw(title);
        render(title, style.width, height, |root| {
            let plot = legend::below(root, &entries, style, title)?;
            let mut chart = axes(&plot, &self.labels, style, (xs, ys), false, Ticks::Decimal)?;
            draw_arena(&mut chart, &self.arena, style, title)?;
            for (i, group) in self.groups.iter().enumerate().rev() {
                let line = style.colour(i).mix(style.path_opacity).stroke_width(width(group));
                for path in &group.paths {
                    chart.draw_series(LineSeries::new(path.iter().map(|p| (p[0], p[1])), line)).map_err(&err)?;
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
        // Two walls (capsules) and two regions.
        assert_eq!(svg_count(&svg, "polygon"), 4);
    }

    #[test]
    fn a_wall_is_a_capsule_as_wide_as_the_wall_with_round_ends() {
        let wall = Segment { a: [0.0, 0.0], b: [2.0, 0.0], width: 0.4 };
        let outline = wall.capsule();
        // Every outline point is half the width from the segment.
        for &(x, y) in &outline {
            let nearest = x.clamp(0.0, 2.0);
            assert!(((x - nearest).hypot(y) - 0.2).abs() < 1e-12, "({x}, {y})");
        }
        let xs = outline.iter().map(|p| p.0);
        assert!((xs.clone().fold(f64::INFINITY, f64::min) + 0.2).abs() < 1e-12, "round end beyond a");
        assert!((xs.fold(f64::NEG_INFINITY, f64::max) - 2.2).abs() < 1e-12, "round end beyond b");
    }

    #[test]
    fn the_first_group_is_drawn_last_and_the_legend_is_below_the_plot() {
        let plot = ArenaPlot {
            labels: Labels::new("paths", "x (m)", "y (m)"),
            arena: arena(),
            groups: vec![
                PathGroup::new("reference", vec![vec![[1.0, 2.5], [9.0, 2.5]]]),
                PathGroup::new("learned", vec![vec![[1.0, 3.0], [9.0, 2.0]]]).with_line_width(1),
            ],
        };
        let style = FigureStyle::default();
        let svg = plot.to_svg(&style).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let lines: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("polyline")).collect();
        let reference = format!("#{:02X}{:02X}{:02X}", style.palette[0].0, style.palette[0].1, style.palette[0].2);
        let last = lines.last().unwrap();
        assert_eq!(last.attribute("stroke"), Some(reference.as_str()), "the reference is on top");
        assert_eq!(lines[lines.len() - 2].attribute("stroke-width"), Some("1"));
        let y_of = |text: &str| {
            doc.descendants()
                .find(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some(text))
                .and_then(|n| n.attribute("y")?.parse::<f64>().ok())
                .unwrap()
        };
        for entry in ["reference", "learned", "start", "goal"] {
            assert!(y_of(entry) > y_of("x (m)"), "{entry} below the x axis description");
        }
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
