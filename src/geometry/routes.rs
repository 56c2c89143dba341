//! Route tests: which way did a trajectory go?
//!
//! A route is a list of gates (line segments). A trajectory takes the route
//! when its polyline crosses every gate, in order. This is how the corridor
//! route of the default maze is told from the outside shortcut.

use serde::{Deserialize, Serialize};

use super::Point;

/// A route as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// Name used in reports, e.g. "corridor".
    pub name: String,
    /// Gates as pairs of end points, crossed in this order.
    pub gates: Vec<[Point; 2]>,
}

/// One gate: a segment a trajectory must cross.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// First end.
    pub a: Point,
    /// Second end.
    pub b: Point,
}

/// A named sequence of gates.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// Name used in reports.
    pub name: String,
    /// Gates in crossing order.
    pub gates: Vec<Gate>,
}

impl Route {
    /// Builds a route from its file form.
    pub fn from_spec(spec: &RouteSpec) -> Self {
        Self { name: spec.name.clone(), gates: spec.gates.iter().map(|[a, b]| Gate { a: *a, b: *b }).collect() }
    }

    /// True when the polyline through `path` crosses all gates in order.
    pub fn taken_by(&self, path: &[Point]) -> bool {
        let mut next_gate = 0;
        for w in path.windows(2) {
            // One path segment may cross several consecutive gates, but
            // only in order along the segment.
            let mut along = f64::NEG_INFINITY;
            while let Some(t) = self.gates.get(next_gate).and_then(|g| g.crossing(w[0], w[1])) {
                if t < along {
                    break;
                }
                along = t;
                next_gate += 1;
            }
            if next_gate == self.gates.len() {
                return true;
            }
        }
        self.gates.is_empty()
    }
}

impl Gate {
    /// True when the segment `p`-`q` intersects the gate (touching counts).
    pub fn crossed_by(&self, p: Point, q: Point) -> bool {
        segments_intersect(self.a, self.b, p, q)
    }

    /// Where along `p`-`q` (0 at p, 1 at q) the segment meets the gate.
    fn crossing(&self, p: Point, q: Point) -> Option<f64> {
        if !self.crossed_by(p, q) {
            return None;
        }
        let d = [q[0] - p[0], q[1] - p[1]];
        let e = [self.b[0] - self.a[0], self.b[1] - self.a[1]];
        let denom = d[0] * e[1] - d[1] * e[0];
        if denom == 0.0 {
            // Collinear overlap: count it at the segment's start.
            return Some(0.0);
        }
        Some(((self.a[0] - p[0]) * e[1] - (self.a[1] - p[1]) * e[0]) / denom)
    }
}

/// Name of the first route in `routes` taken by `path`, if any.
pub fn classify<'a>(routes: &'a [Route], path: &[Point]) -> Option<&'a str> {
    routes.iter().find(|r| r.taken_by(path)).map(|r| r.name.as_str())
}

fn orientation(a: Point, b: Point, c: Point) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    p[0] >= a[0].min(b[0]) && p[0] <= a[0].max(b[0]) && p[1] >= a[1].min(b[1]) && p[1] <= a[1].max(b[1])
}

fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o1 = orientation(a, b, c);
    let o2 = orientation(a, b, d);
    let o3 = orientation(c, d, a);
    let o4 = orientation(c, d, b);
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c))
        || (o2 == 0.0 && on_segment(a, b, d))
        || (o3 == 0.0 && on_segment(c, d, a))
        || (o4 == 0.0 && on_segment(c, d, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> Route {
        Route::from_spec(&RouteSpec {
            name: "corridor".into(),
            gates: vec![[[4.0, 4.0], [4.0, 5.6]], [[10.0, 4.0], [10.0, 5.6]]],
        })
    }

    #[test]
    fn path_through_both_gates_takes_the_route() {
        let path = [[1.0, 2.0], [4.5, 4.8], [9.5, 4.8], [12.0, 2.0]];
        assert!(corridor().taken_by(&path));
    }

    #[test]
    fn path_below_the_gates_does_not() {
        let path = [[1.0, 2.0], [12.0, 2.0]];
        assert!(!corridor().taken_by(&path));
    }

    #[test]
    fn gates_crossed_in_the_wrong_order_do_not_count() {
        let path = [[12.0, 4.8], [1.0, 4.8]];
        assert!(!corridor().taken_by(&path));
    }

    #[test]
    fn classify_returns_first_matching_route() {
        let routes = [corridor()];
        assert_eq!(classify(&routes, &[[3.0, 4.8], [11.0, 4.8]]), Some("corridor"));
        assert_eq!(classify(&routes, &[[3.0, 2.0], [11.0, 2.0]]), None);
    }
}
