//! The way to the goal along the free floor: for a disc-shaped body among
//! capsule walls, the length and direction of the shortest walkable path
//! from a point to a goal disc.
//!
//! Where the body can walk straight to the goal centre (the segment keeps
//! the body clear of every wall), the path is that segment, exactly. Behind
//! a wall, a distance field on a grid answers: the fast marching method
//! over the free cells, read back by bilinear interpolation, its downhill
//! gradient giving the direction.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use thiserror::Error;

use super::{segments_distance, walls_extent, Disc, Point, Wall};

/// Why a path field cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PathFieldError {
    /// No free cell lies inside the goal disc.
    #[error("no free floor inside the goal disc (centre {center:?}, radius {radius} m) for a body of radius {body} m")]
    GoalBlocked {
        /// Goal centre.
        center: Point,
        /// Goal radius.
        radius: f64,
        /// Body radius.
        body: f64,
    },
    /// The cell size is not a positive length.
    #[error("the path field's cell must be a positive length, got {0}")]
    BadCell(f64),
}

/// Length and direction of the shortest walkable path to the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathToGoal {
    /// Path length to the goal centre, metres.
    pub distance: f64,
    /// Direction of the path's first leg, radians in (-pi, pi].
    pub direction: f64,
}

/// Shortest walkable paths to one goal for one body size.
#[derive(Debug, Clone, PartialEq)]
pub struct PathField {
    walls: Vec<Wall>,
    goal: Disc,
    body_radius: f64,
    origin: Point,
    cell: f64,
    columns: usize,
    rows: usize,
    // Path length from each cell centre, metres; infinite where the body
    // does not fit or the goal cannot be reached.
    distance: Vec<f64>,
}

impl PathField {
    /// The field of `goal` for a body of `body_radius` among `walls`, on a
    /// grid of `cell` metres over the walls' extent.
    pub fn build(walls: &[Wall], goal: Disc, body_radius: f64, cell: f64) -> Result<Self, PathFieldError> {
        if !(cell.is_finite() && cell > 0.0) {
            return Err(PathFieldError::BadCell(cell));
        }
        let [x0, y0, x1, y1] = walls_extent(walls);
        let min = [x0.min(goal.center[0] - goal.radius), y0.min(goal.center[1] - goal.radius)];
        let max = [x1.max(goal.center[0] + goal.radius), y1.max(goal.center[1] + goal.radius)];
        let origin = [min[0] - cell, min[1] - cell];
        let columns = ((max[0] - origin[0]) / cell).ceil() as usize + 2;
        let rows = ((max[1] - origin[1]) / cell).ceil() as usize + 2;
        let mut field = Self {
            walls: walls.to_vec(),
            goal,
            body_radius,
            origin,
            cell,
            columns,
            rows,
            distance: vec![f64::INFINITY; columns * rows],
        };
        // A cell is free when the body fits at its centre, within half a
        // cell (so a gap exactly one body wide stays open on the grid).
        let free: Vec<bool> =
            (0..columns * rows).map(|i| field.surface_distance(field.centre(i)) >= body_radius - cell / 2.0).collect();
        // The cells whose centres lie in the goal, and the one holding its
        // centre (a goal smaller than a cell holds no cell centre).
        let centre_cell = field.cell_of(goal.center);
        let goal_cells: Vec<usize> = (0..columns * rows)
            .filter(|&i| free[i] && (goal.contains(field.centre(i)) || Some(i) == centre_cell))
            .collect();
        if goal_cells.is_empty() {
            return Err(PathFieldError::GoalBlocked { center: goal.center, radius: goal.radius, body: body_radius });
        }
        field.march(&free, &goal_cells);
        Ok(field)
    }

    /// The fast marching method (first-order upwind, Sethian 1996): the
    /// arrival time of a front leaving the goal centre at unit speed over
    /// the free cells, a smooth solution of |grad D| = 1 without the
    /// preferred directions of a graph search on the grid.
    fn march(&mut self, free: &[bool], goal_cells: &[usize]) {
        let mut known = vec![false; self.distance.len()];
        let mut front = BinaryHeap::new();
        for &i in goal_cells {
            let c = self.centre(i);
            let d = (c[0] - self.goal.center[0]).hypot(c[1] - self.goal.center[1]);
            self.distance[i] = d;
            front.push(Reverse(Arrival(d, i)));
        }
        while let Some(Reverse(Arrival(d, i))) = front.pop() {
            if known[i] || d > self.distance[i] {
                continue;
            }
            known[i] = true;
            let (column, row) = ((i % self.columns) as i32, (i / self.columns) as i32);
            for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let Some(j) = self.index(column + dc, row + dr) else { continue };
                if known[j] || !free[j] {
                    continue;
                }
                let update = self.upwind(j, &known);
                if update < self.distance[j] {
                    self.distance[j] = update;
                    front.push(Reverse(Arrival(update, j)));
                }
            }
        }
    }

    /// The upwind solution at cell `i` from its known neighbours.
    fn upwind(&self, i: usize, known: &[bool]) -> f64 {
        let (column, row) = ((i % self.columns) as i32, (i / self.columns) as i32);
        let smallest = |a: (i32, i32), b: (i32, i32)| {
            [a, b]
                .into_iter()
                .filter_map(|(c, r)| self.index(c, r))
                .filter(|&j| known[j])
                .map(|j| self.distance[j])
                .fold(f64::INFINITY, f64::min)
        };
        let a = smallest((column - 1, row), (column + 1, row));
        let b = smallest((column, row - 1), (column, row + 1));
        let h = self.cell;
        if (a - b).abs() < h {
            (a + b + (2.0 * h * h - (a - b) * (a - b)).sqrt()) / 2.0
        } else {
            a.min(b) + h
        }
    }

    /// The shortest walkable path from `p` to the goal centre: the straight
    /// segment where it keeps the body clear of the walls, else read from
    /// the field. None where the field holds no path (walled off).
    pub fn path_from(&self, p: Point) -> Option<PathToGoal> {
        let to_goal = [self.goal.center[0] - p[0], self.goal.center[1] - p[1]];
        if self.is_clear_line(p, self.goal.center) {
            return Some(PathToGoal {
                distance: to_goal[0].hypot(to_goal[1]),
                direction: to_goal[1].atan2(to_goal[0]),
            });
        }
        self.read_field(p)
    }

    /// Whether a body moving from `a` to `b` stays clear of every wall.
    fn is_clear_line(&self, a: Point, b: Point) -> bool {
        self.walls.iter().all(|w| segments_distance(a, b, w.a, w.b) >= w.thickness / 2.0 + self.body_radius)
    }

    /// Bilinear interpolation of the field at `p`, its downhill gradient
    /// the direction. A corner the body does not fit at takes the value of
    /// its free neighbours among the corners, so the gradient has no part
    /// across the wall and runs along it.
    fn read_field(&self, p: Point) -> Option<PathToGoal> {
        let u = (p[0] - self.origin[0]) / self.cell - 0.5;
        let v = (p[1] - self.origin[1]) / self.cell - 0.5;
        let (c, r) = (u.floor() as i32, v.floor() as i32);
        let (fu, fv) = (u - f64::from(c), v - f64::from(r));
        // Corners in the order (0,0), (1,0), (0,1), (1,1).
        let corners = [(c, r), (c + 1, r), (c, r + 1), (c + 1, r + 1)]
            .map(|(cc, rr)| self.index(cc, rr).map_or(f64::INFINITY, |i| self.distance[i]));
        if corners.iter().all(|d| !d.is_finite()) {
            return self.nearest_free(p);
        }
        // Edge neighbours of each corner, then the diagonal one.
        const NEIGHBOURS: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [3, 0, 1], [2, 1, 0]];
        let filled: [f64; 4] = std::array::from_fn(|k| {
            if corners[k].is_finite() {
                return corners[k];
            }
            let [first, second, diagonal] = NEIGHBOURS[k];
            let edges: Vec<f64> = [corners[first], corners[second]].into_iter().filter(|d| d.is_finite()).collect();
            if edges.is_empty() {
                corners[diagonal]
            } else {
                edges.iter().sum::<f64>() / edges.len() as f64
            }
        });
        let [d00, d10, d01, d11] = filled;
        let distance = d00 * (1.0 - fu) * (1.0 - fv) + d10 * fu * (1.0 - fv) + d01 * (1.0 - fu) * fv + d11 * fu * fv;
        let gx = ((d10 - d00) * (1.0 - fv) + (d11 - d01) * fv) / self.cell;
        let gy = ((d01 - d00) * (1.0 - fu) + (d11 - d10) * fu) / self.cell;
        if gx == 0.0 && gy == 0.0 {
            return self.nearest_free(p);
        }
        Some(PathToGoal { distance, direction: (-gy).atan2(-gx) })
    }

    /// Towards the reachable cell near `p` (within two cells) whose path,
    /// with the step to it, is shortest: for points whose own cells are all
    /// blocked (a body pressed into a wall).
    fn nearest_free(&self, p: Point) -> Option<PathToGoal> {
        let (c, r) = self.column_row(p);
        let mut best: Option<(f64, Point)> = None;
        for rr in r - 2..=r + 2 {
            for cc in c - 2..=c + 2 {
                let Some(i) = self.index(cc, rr) else { continue };
                if !self.distance[i].is_finite() {
                    continue;
                }
                let centre = self.centre(i);
                let total = self.distance[i] + (centre[0] - p[0]).hypot(centre[1] - p[1]);
                if best.is_none_or(|(d, _)| total < d) {
                    best = Some((total, centre));
                }
            }
        }
        best.map(|(distance, centre)| PathToGoal { distance, direction: (centre[1] - p[1]).atan2(centre[0] - p[0]) })
    }

    fn index(&self, column: i32, row: i32) -> Option<usize> {
        let (column, row) = (usize::try_from(column).ok()?, usize::try_from(row).ok()?);
        (column < self.columns && row < self.rows).then_some(row * self.columns + column)
    }

    /// Column and row of the cell holding `p` (outside the grid too).
    fn column_row(&self, p: Point) -> (i32, i32) {
        (((p[0] - self.origin[0]) / self.cell).floor() as i32, ((p[1] - self.origin[1]) / self.cell).floor() as i32)
    }

    fn cell_of(&self, p: Point) -> Option<usize> {
        let (column, row) = self.column_row(p);
        self.index(column, row)
    }

    fn centre(&self, index: usize) -> Point {
        let (column, row) = (index % self.columns, index / self.columns);
        [self.origin[0] + (column as f64 + 0.5) * self.cell, self.origin[1] + (row as f64 + 0.5) * self.cell]
    }

    /// Distance from `p` to the nearest wall surface, metres.
    fn surface_distance(&self, p: Point) -> f64 {
        self.walls.iter().map(|w| w.surface_distance(p)).fold(f64::INFINITY, f64::min)
    }
}

/// A cell reached by the front at a distance (ordered by distance, then
/// cell, so the march is the same on every run).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Arrival(f64, usize);

impl Eq for Arrival {}

impl PartialOrd for Arrival {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Arrival {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(a: Point, b: Point) -> Wall {
        Wall { a, b, thickness: 0.1 }
    }

    /// A 10 x 4 m room split by a wall from (5, 0) to (5, 3): the way from
    /// the left half to a goal in the right half goes over its top end.
    fn split_room() -> (Vec<Wall>, Disc) {
        let walls = vec![
            wall([0.0, 0.0], [10.0, 0.0]),
            wall([10.0, 0.0], [10.0, 4.0]),
            wall([10.0, 4.0], [0.0, 4.0]),
            wall([0.0, 4.0], [0.0, 0.0]),
            wall([5.0, 0.0], [5.0, 3.0]),
        ];
        (walls, Disc { center: [8.0, 1.0], radius: 0.3 })
    }

    #[test]
    fn in_sight_of_the_goal_the_path_is_the_straight_line() {
        let (walls, goal) = split_room();
        let field = PathField::build(&walls, goal, 0.2, 0.05).unwrap();
        let path = field.path_from([7.0, 2.0]).unwrap();
        assert!((path.distance - 2f64.sqrt()).abs() < 1e-12, "{path:?}");
        assert!((path.direction + std::f64::consts::FRAC_PI_4).abs() < 1e-12, "{path:?}");
    }

    #[test]
    fn behind_a_wall_the_path_goes_round_its_end() {
        let (walls, goal) = split_room();
        let field = PathField::build(&walls, goal, 0.2, 0.05).unwrap();
        // From (2, 1) the body passes the wall's top end (5, 3) at a
        // clearance of 0.05 + 0.2 m: about |(2,1)-(5,3.25)| + |(5,3.25)-(8,1)|.
        let path = field.path_from([2.0, 1.0]).unwrap();
        let corner = [5.0, 3.25];
        let expected = (corner[0] - 2.0f64).hypot(corner[1] - 1.0) + (8.0 - corner[0]).hypot(1.0 - corner[1]);
        assert!((path.distance - expected).abs() < 0.03 * expected, "{path:?} against {expected}");
        // It heads up towards the gap, not at the goal through the wall.
        let towards_corner = (corner[1] - 1.0).atan2(corner[0] - 2.0);
        assert!((path.direction - towards_corner).abs() < 0.25, "{path:?} against {towards_corner}");
        let straight = (goal.center[1] - 1.0).atan2(goal.center[0] - 2.0);
        assert!((path.direction - straight).abs() > 0.5, "{path:?}");
        // Pressed against the wall's left face below its end, the path
        // turns up along the face.
        let pressed = field.path_from([4.75, 1.0]).unwrap();
        assert!(pressed.direction > 1.2 && pressed.direction < 1.95, "{pressed:?}");
    }

    #[test]
    fn a_walled_off_point_has_no_path_and_a_blocked_goal_is_an_error() {
        let (mut walls, goal) = split_room();
        walls.push(wall([5.0, 3.0], [5.0, 4.0]));
        let field = PathField::build(&walls, goal, 0.2, 0.05).unwrap();
        assert_eq!(field.path_from([2.0, 1.0]), None);
        assert!(field.path_from([7.0, 2.0]).is_some());
        // A goal smaller than a cell still gets its cell.
        let tiny = Disc { center: [8.01, 1.01], radius: 0.001 };
        let path = PathField::build(&walls, tiny, 0.2, 0.05).unwrap().path_from([7.01, 2.01]).unwrap();
        assert!((path.distance - 2f64.sqrt()).abs() < 1e-9, "{path:?}");
        let inside_wall = Disc { center: [5.0, 1.0], radius: 0.1 };
        let err = PathField::build(&walls, inside_wall, 0.2, 0.05).unwrap_err();
        assert!(matches!(err, PathFieldError::GoalBlocked { .. }), "{err}");
        assert!(PathField::build(&walls, goal, 0.2, 0.0).is_err());
    }
}
