//! Walkable areas as JuPedSim users write them: a polygon with holes (or
//! several), as WKT, whose boundary is the free floor's edge, the face of
//! the walls. pedirl's walls are capsules around centre lines, so
//!
//! - [`walls_from_wkt`] offsets every ring outwards, away from the floor,
//!   by half the wall thickness: the walls' faces then lie on the rings
//!   (exactly along edges and at the floor's convex corners; at its
//!   reflex corners, e.g. the tip of a thin wall, a capsule is round where
//!   the polygon is square, by at most half the thickness);
//! - [`walkable_area`] gives the floor back: the region bounded by the
//!   walls' solid (capsules with their round ends drawn as
//!   [`ARC_SEGMENTS`]-gon arcs) that holds a given point.

use geo::{
    Area, BooleanOps, BoundingRect, Contains, Coord, LineString, MapCoords, MultiPolygon, Orient, Polygon, Rect,
    Validation,
};
use thiserror::Error;
use wkt::{ToWkt, TryFromWkt};

use super::{Point, Wall};

/// Segments of each half circle of a capsule end in [`walkable_area`]:
/// the inscribed 16-gon arc lies within 0.0003 m of a 0.1 m wall's round
/// end.
pub const ARC_SEGMENTS: usize = 16;

/// Points of a ring closer than this are one point, metres (the offset of
/// a notch exactly one wall thick collapses its two sides onto one line).
pub const SAME_POINT: f64 = 1e-9;

/// Why a walkable area could not be read or built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WalkableError {
    /// The text is not WKT.
    #[error("not WKT: {0}")]
    Parse(String),
    /// WKT of another geometry type.
    #[error("expected a POLYGON or MULTIPOLYGON (the walkable area), got {0}")]
    NotAPolygon(String),
    /// The polygon is not valid (self-intersecting rings, holes outside the
    /// exterior, ...).
    #[error("the walkable area is not a valid polygon: {0}")]
    Invalid(String),
    /// A ring has fewer than three distinct corners.
    #[error("{ring} has fewer than 3 distinct corners")]
    DegenerateRing {
        /// Which ring, e.g. "polygon 1, exterior ring".
        ring: String,
    },
    /// The wall thickness is not finite and positive.
    #[error("wall thickness must be finite and positive, got {0}")]
    Thickness(f64),
    /// No walls to bound an area.
    #[error("there are no walls to bound a walkable area")]
    NoWalls,
    /// The point that picks the area is inside a wall or outside them all.
    #[error("({}, {}) lies in no region bounded by the walls", .0[0], .0[1])]
    NotInside(Point),
}

/// The walls (closed centre-line polylines, first point repeated last)
/// whose faces are the rings of the walkable area `wkt`, `thickness`
/// metres thick; one polyline per ring, exterior rings first.
pub fn walls_from_wkt(wkt: &str, thickness: f64) -> Result<Vec<Vec<Point>>, WalkableError> {
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(WalkableError::Thickness(thickness));
    }
    let area = parse_walkable_area(wkt)?;
    // Counter-clockwise exteriors and clockwise holes: the floor is on the
    // left of every ring, the wall on its right.
    let area = area.orient(geo::orient::Direction::Default);
    let mut walls = Vec::new();
    for (p, polygon) in area.iter().enumerate() {
        let rings = std::iter::once(("exterior ring".to_string(), polygon.exterior()))
            .chain(polygon.interiors().iter().enumerate().map(|(h, r)| (format!("hole {}", h + 1), r)));
        for (name, ring) in rings {
            let name = format!("polygon {}, {name}", p + 1);
            walls.push(offset_ring(ring, thickness / 2.0).ok_or(WalkableError::DegenerateRing { ring: name })?);
        }
    }
    Ok(walls)
}

/// Reads WKT text as a valid (multi)polygon.
pub fn parse_walkable_area(wkt: &str) -> Result<MultiPolygon<f64>, WalkableError> {
    let geometry =
        geo::Geometry::<f64>::try_from_wkt_str(wkt.trim()).map_err(|e| WalkableError::Parse(e.to_string()))?;
    let area = match geometry {
        geo::Geometry::Polygon(p) => MultiPolygon::new(vec![p]),
        geo::Geometry::MultiPolygon(m) => m,
        other => {
            let name = format!("{other:?}");
            return Err(WalkableError::NotAPolygon(name.split('(').next().unwrap_or_default().to_uppercase()));
        }
    };
    if let Err(e) = area.check_validation() {
        return Err(WalkableError::Invalid(e.to_string()));
    }
    Ok(area)
}

/// `ring` (floor on its left) moved `half` metres to its right, corners
/// mitred, as a closed polyline; `None` with fewer than 3 corners.
fn offset_ring(ring: &LineString<f64>, half: f64) -> Option<Vec<Point>> {
    let mut corners: Vec<Point> = Vec::new();
    for c in ring.coords() {
        let p = [c.x, c.y];
        if corners.last().is_none_or(|&q| !same(p, q)) {
            corners.push(p);
        }
    }
    while corners.len() > 1 && same(corners[0], corners[corners.len() - 1]) {
        corners.pop();
    }
    let n = corners.len();
    if n < 3 {
        return None;
    }
    // The right-hand unit normal of the edge from corner i to i + 1.
    let normal = |i: usize| {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        [dy / len, -dx / len]
    };
    let mut out: Vec<Point> = Vec::with_capacity(n + 1);
    for (i, corner) in corners.iter().enumerate() {
        let (n1, n2) = (normal((i + n - 1) % n), normal(i));
        // The mitre: the point `half` from both offset edges. A valid
        // polygon never turns straight back (1 + n1.n2 = 0).
        let k = half / (1.0 + n1[0] * n2[0] + n1[1] * n2[1]);
        let p = [corner[0] + k * (n1[0] + n2[0]), corner[1] + k * (n1[1] + n2[1])];
        if out.last().is_none_or(|&q| !same(p, q)) {
            out.push(p);
        }
    }
    if out.len() > 1 && same(out[0], out[out.len() - 1]) {
        out.pop();
    }
    let first = *out.first()?;
    out.push(first);
    Some(out)
}

fn same(a: Point, b: Point) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= SAME_POINT
}

/// The solid of one wall: its capsule, round ends as [`ARC_SEGMENTS`]-gon
/// arcs, counter-clockwise.
fn capsule(wall: &Wall) -> Polygon<f64> {
    let h = wall.thickness / 2.0;
    let (dx, dy) = (wall.b[0] - wall.a[0], wall.b[1] - wall.a[1]);
    let angle = if dx == 0.0 && dy == 0.0 { 0.0 } else { dy.atan2(dx) };
    let mut coords = Vec::with_capacity(2 * ARC_SEGMENTS + 3);
    // Around b from the right side to the left, then around a back.
    for (centre, start) in
        [(wall.b, angle - std::f64::consts::FRAC_PI_2), (wall.a, angle + std::f64::consts::FRAC_PI_2)]
    {
        for k in 0..=ARC_SEGMENTS {
            let t = start + std::f64::consts::PI * k as f64 / ARC_SEGMENTS as f64;
            coords.push(Coord { x: centre[0] + h * t.cos(), y: centre[1] + h * t.sin() });
        }
    }
    Polygon::new(LineString::new(coords), Vec::new())
}

/// The floor bounded by `walls` that holds `inside`: the part of the
/// walls' bounding box outside every wall's capsule that contains it, a
/// polygon whose holes are free-standing obstacles.
pub fn walkable_area(walls: &[Wall], inside: Point) -> Result<Polygon<f64>, WalkableError> {
    if walls.is_empty() {
        return Err(WalkableError::NoWalls);
    }
    let solids: Vec<Polygon<f64>> = walls.iter().map(capsule).collect();
    let solid = geo::unary_union(&solids);
    let bounds = solid.bounding_rect().ok_or(WalkableError::NoWalls)?;
    let frame = Rect::new(bounds.min(), bounds.max()).to_polygon();
    let free = frame.difference(&solid);
    let point = geo::Point::new(inside[0], inside[1]);
    let area = free.into_iter().find(|p| p.contains(&point)).ok_or(WalkableError::NotInside(inside))?;
    // The boolean operations compute on an integer grid, leaving
    // nanometre noise (0.14999999403953623); micrometres are exact enough
    // for a floor plan and read well.
    let round = |v: f64| (v * STEPS_PER_METRE).round() / STEPS_PER_METRE;
    Ok(area.map_coords(|c| Coord { x: round(c.x), y: round(c.y) }))
}

/// [`walkable_area`]'s corners are rounded to 1 / this many metres (a
/// micrometre); dividing by the exact 1e6 keeps 0.15 as 0.15.
pub const STEPS_PER_METRE: f64 = 1e6;

/// `area` as WKT text.
pub fn to_wkt(area: &Polygon<f64>) -> String {
    area.wkt_string()
}

/// Area of `area`, square metres.
pub fn area_of(area: &Polygon<f64>) -> f64 {
    area.unsigned_area()
}

/// `[xmin, ymin, xmax, ymax]` of `area`.
pub fn bounds_of(area: &Polygon<f64>) -> [f64; 4] {
    area.bounding_rect().map_or([0.0; 4], |r| [r.min().x, r.min().y, r.max().x, r.max().y])
}
