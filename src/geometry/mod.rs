//! Plain geometric primitives a scenario is made of, in metres, and the
//! named routes (ordered gates) that classify a walked path, and walkable
//! areas as WKT polygons.

pub mod path_field;
pub mod routes;
pub mod walkable;

pub use routes::{Gate, Route, RouteSpec};

use serde::{Deserialize, Serialize};

/// A point or vector on the floor, metres.
pub type Point = [f64; 2];

/// One straight piece of wall: the segment from `a` to `b`, `thickness`
/// metres thick (the solid is the segment swept by a disc of radius
/// `thickness / 2`, i.e. a capsule).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// First end point.
    pub a: Point,
    /// Second end point.
    pub b: Point,
    /// Full thickness, metres.
    pub thickness: f64,
}

impl Wall {
    /// Length of the centre line, metres.
    pub fn length(&self) -> f64 {
        (self.b[0] - self.a[0]).hypot(self.b[1] - self.a[1])
    }

    /// Distance from `p` to the wall's solid surface (negative inside).
    pub fn surface_distance(&self, p: Point) -> f64 {
        segment_distance(self.a, self.b, p) - self.thickness / 2.0
    }
}

/// A disc on the floor (goal regions, start regions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Disc {
    /// Centre, metres.
    pub center: Point,
    /// Radius, metres.
    pub radius: f64,
}

impl Disc {
    /// True when `p` lies inside or on the disc.
    pub fn contains(&self, p: Point) -> bool {
        (p[0] - self.center[0]).hypot(p[1] - self.center[1]) <= self.radius
    }
}

/// Direction (radians) and distance (metres) of `to` seen from `from`.
pub fn bearing(from: Point, to: Point) -> (f64, f64) {
    let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
    (dy.atan2(dx), dx.hypot(dy))
}

/// The bounding box of the walls' centre lines, `[x_min, y_min, x_max,
/// y_max]` (infinite and empty without walls).
pub fn walls_extent(walls: &[Wall]) -> [f64; 4] {
    walls.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |e, w| {
        [
            e[0].min(w.a[0]).min(w.b[0]),
            e[1].min(w.a[1]).min(w.b[1]),
            e[2].max(w.a[0]).max(w.b[0]),
            e[3].max(w.a[1]).max(w.b[1]),
        ]
    })
}

/// Shortest distance between the segments `a`-`b` and `c`-`d` (0 when they
/// cross).
pub fn segments_distance(a: Point, b: Point, c: Point, d: Point) -> f64 {
    let cross = |o: Point, p: Point, q: Point| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let (d1, d2, d3, d4) = (cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return 0.0;
    }
    segment_distance(a, b, c)
        .min(segment_distance(a, b, d))
        .min(segment_distance(c, d, a))
        .min(segment_distance(c, d, b))
}

/// Distance from point `p` to the segment `a`-`b`.
pub fn segment_distance(a: Point, b: Point, p: Point) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 { ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (ap[0] - t * ab[0]).hypot(ap[1] - t * ab[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_that_cross_are_at_distance_zero() {
        assert_eq!(segments_distance([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]), 0.0);
        assert!((segments_distance([0.0, 0.0], [2.0, 0.0], [0.5, 1.0], [1.5, 1.0]) - 1.0).abs() < 1e-12);
        assert!((segments_distance([0.0, 0.0], [1.0, 0.0], [2.0, -1.0], [2.0, 1.0]) - 1.0).abs() < 1e-12);
    }
}
