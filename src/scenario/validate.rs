//! Scenario validation: everything that would make a run meaningless is
//! rejected here with the field that causes it.

use std::collections::VecDeque;

use parry2d::math::{Pose, Vector};
use parry2d::query;
use parry2d::shape::{Ball, Capsule, Cuboid, Shape};
use serde::Serialize;

use super::{Scenario, ScenarioError};
use crate::geometry::{Disc, Point, Wall};
use crate::world::spec::Region;

/// Smallest wall segment length accepted, metres.
const MIN_SEGMENT_LENGTH: f64 = 1e-6;
/// Occupancy grid cell, as a fraction of the agent radius.
const GRID_CELL_PER_RADIUS: f64 = 0.5;
/// Margin around the walls' bounding box, metres, so that a leak out of
/// an unenclosed arena reaches the grid border.
const GRID_MARGIN: f64 = 1.0;
/// Largest Q-table a scenario may ask for, bytes (4 GiB): a typo in
/// `table_rows` must fail with a message, not exhaust memory.
const MAX_Q_TABLE_BYTES: usize = 4 << 30;
/// Largest occupancy grid accepted (cells), to keep validation instant.
const MAX_GRID_CELLS: usize = 4_000_000;

/// Largest coordinate accepted, metres (100 km): rapier2d computes in f32,
/// whose spacing at 1e5 m is 8 mm, still far below a pedestrian's size;
/// beyond it the physics loses the agent (at 1e39 f32 is infinite).
pub const MAX_COORDINATE: f64 = 1e5;
/// Shortest control step accepted, seconds: 1 ms is two orders below human
/// reaction times; shorter steps only multiply episode and replay lengths
/// (a 1e-12 s step asked replay for 1e14 bytes).
pub const MIN_DT: f64 = 1e-3;
/// Longest control step accepted, seconds: at 10 s a walker crosses 15 m
/// between decisions, more than most arenas.
pub const MAX_DT: f64 = 10.0;
/// Highest agent speed accepted, m/s: four times the fastest human sprint
/// (about 12.4 m/s), room for stress tests of the physics (the world is
/// tested against tunnelling at 40 m/s); far beyond it (1e300) speeds and
/// the Q-values built on them overflow.
pub const MAX_AGENT_SPEED: f64 = 50.0;
/// Largest reward magnitude accepted: Q-values are f32 sums of discounted
/// rewards over episodes and their differences drive learning; beyond 1e6
/// they lose the precision that learning needs, and towards 1e38 overflow
/// (`reward.goal = 1e300` trained to NaN).
pub const MAX_REWARD: f64 = 1e6;

/// What `pedirl scenario check` prints about a valid scenario.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioSummary {
    /// Scenario name.
    pub name: String,
    /// Wall polylines.
    pub wall_polylines: usize,
    /// Wall segments (the sensed walls).
    pub wall_segments: usize,
    /// Bounding box of the walls, metres: [min_x, min_y, max_x, max_y].
    pub extent: [f64; 4],
    /// Area the agent's centre can reach from the start, m^2.
    pub reachable_area: f64,
    /// Length of the shortest grid path from start to goal, metres.
    pub shortest_path: f64,
    /// State vector length.
    pub state_len: usize,
    /// Q-table memory, bytes.
    pub q_table_bytes: usize,
}

impl Scenario {
    /// Checks the scenario; `origin` names the file in errors.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        self.check(origin).map(|_| ())
    }

    /// Validates and summarises the scenario.
    pub fn summary(&self, origin: &str) -> Result<ScenarioSummary, ScenarioError> {
        self.check(origin)
    }

    fn check(&self, origin: &str) -> Result<ScenarioSummary, ScenarioError> {
        let invalid = |field: &str, reason: String| ScenarioError::Invalid {
            file: origin.to_string(),
            field: field.to_string(),
            reason,
        };
        let positive = |field: &str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, format!("must be a positive finite number, got {value}")))
            }
        };

        positive("agent.radius", self.agent.radius)?;
        positive("agent.max_speed", self.agent.max_speed)?;
        if self.agent.max_speed > MAX_AGENT_SPEED {
            return Err(invalid(
                "agent.max_speed",
                format!("{} m/s is faster than any pedestrian (at most {MAX_AGENT_SPEED} m/s)", self.agent.max_speed),
            ));
        }
        let radius = self.agent.radius;
        if radius > MAX_COORDINATE {
            return Err(invalid("agent.radius", format!("{radius} m exceeds {MAX_COORDINATE} m")));
        }
        if !(0.0..=self.agent.max_speed).contains(&self.agent.initial_speed) {
            return Err(invalid(
                "agent.initial_speed",
                format!("must lie in [0, max_speed = {}]", self.agent.max_speed),
            ));
        }
        positive("simulation.dt", self.simulation.dt)?;
        if !(MIN_DT..=MAX_DT).contains(&self.simulation.dt) {
            return Err(invalid(
                "simulation.dt",
                format!(
                    "{} s is outside [{MIN_DT}, {MAX_DT}] s, the control steps pedirl supports",
                    self.simulation.dt
                ),
            ));
        }
        if !(self.simulation.contact_distance.is_finite() && self.simulation.contact_distance >= 0.0) {
            return Err(invalid("simulation.contact_distance", "must be a non-negative distance".into()));
        }
        if self.simulation.substeps == 0 {
            return Err(invalid("simulation.substeps", "must be at least 1".into()));
        }
        if self.simulation.max_steps == 0 {
            return Err(invalid("simulation.max_steps", "must be at least 1".into()));
        }
        positive("goal.radius", self.goal.radius)?;
        check_point("goal.center", self.goal.center).map_err(|r| invalid("goal.center", r))?;
        if !(self.reward.goal.is_finite() && self.reward.wall_contact.is_finite()) {
            return Err(invalid("reward", "rewards must be finite".into()));
        }
        for (field, value) in [("reward.goal", self.reward.goal), ("reward.wall_contact", self.reward.wall_contact)] {
            if value.abs() > MAX_REWARD {
                return Err(invalid(
                    field,
                    format!("|{value}| exceeds {MAX_REWARD}: Q-values would lose their precision or overflow"),
                ));
            }
        }

        let tc = &self.tile_coding;
        if tc.tilings == 0 || tc.tilings > crate::qfunction::MAX_TILINGS {
            return Err(invalid(
                "tile_coding.tilings",
                format!("must lie in [1, {}], got {}", crate::qfunction::MAX_TILINGS, tc.tilings),
            ));
        }
        if tc.table_rows == 0 {
            return Err(invalid("tile_coding.table_rows", "must be at least 1".into()));
        }
        if u32::try_from(tc.table_rows).is_err()
            || crate::qfunction::QTable::bytes_for(tc.table_rows) > MAX_Q_TABLE_BYTES
        {
            return Err(invalid(
                "tile_coding.table_rows",
                format!(
                    "{} rows would need {:.1} GB; at most {} GB are allowed",
                    tc.table_rows,
                    crate::qfunction::QTable::bytes_for(tc.table_rows) as f64 / 1e9,
                    MAX_Q_TABLE_BYTES >> 30
                ),
            ));
        }
        let w = &tc.widths;
        positive("tile_coding.widths.speed", w.speed)?;
        positive("tile_coding.widths.goal_angle", w.goal_angle)?;
        positive("tile_coding.widths.goal_distance", w.goal_distance)?;
        positive("tile_coding.widths.wall_distance", w.wall_distance)?;
        positive("tile_coding.widths.wall_angle", w.wall_angle)?;

        if self.walls.is_empty() {
            return Err(invalid("walls", "a scenario needs walls that enclose the arena".into()));
        }
        for (i, spec) in self.walls.iter().enumerate() {
            let field = format!("walls[{i}]");
            positive(&format!("{field}.thickness"), spec.thickness)?;
            if spec.points.len() < 2 {
                return Err(invalid(&format!("{field}.points"), "needs at least two points".into()));
            }
            for (j, p) in spec.points.iter().enumerate() {
                check_point(&format!("{field}.points[{j}]"), *p)
                    .map_err(|r| invalid(&format!("{field}.points[{j}]"), r))?;
            }
            for (j, pair) in spec.points.windows(2).enumerate() {
                let len = (pair[1][0] - pair[0][0]).hypot(pair[1][1] - pair[0][1]);
                if len < MIN_SEGMENT_LENGTH {
                    return Err(invalid(
                        &format!("{field}.points[{j}..{}]", j + 2),
                        "degenerate wall segment: its two end points coincide".into(),
                    ));
                }
            }
        }
        let walls = self.wall_segments();
        let most = walls.len().min(crate::world::MAX_SENSED_WALLS);
        if self.simulation.nearest_walls == 0 || self.simulation.nearest_walls > most {
            return Err(invalid(
                "simulation.nearest_walls",
                format!(
                    "must lie in [1, {most}] (at most the {} wall segments and at most {})",
                    walls.len(),
                    crate::world::MAX_SENSED_WALLS
                ),
            ));
        }

        for (i, route) in self.routes.iter().enumerate() {
            if route.gates.is_empty() {
                return Err(invalid(&format!("routes[{i}].gates"), "a route needs at least one gate".into()));
            }
            for (j, [a, b]) in route.gates.iter().enumerate() {
                let field = format!("routes[{i}].gates[{j}]");
                check_point(&field, *a).and(check_point(&field, *b)).map_err(|r| invalid(&field, r))?;
                if (b[0] - a[0]).hypot(b[1] - a[1]) < MIN_SEGMENT_LENGTH {
                    return Err(invalid(&field, "degenerate gate: its end points coincide".into()));
                }
            }
        }

        self.demo_transform.validate().map_err(|e| invalid("demo_transform", e.to_string()))?;
        self.demo_selection.validate().map_err(|e| invalid("demo_selection", e.to_string()))?;

        let r = self.agent.radius;
        // The goal disc must be clear of every wall.
        for (i, wall) in walls.iter().enumerate() {
            if wall.surface_distance(self.goal.center) < self.goal.radius {
                return Err(invalid(
                    "goal",
                    format!("the goal disc overlaps wall segment {i} ({:?} -> {:?})", wall.a, wall.b),
                ));
            }
        }
        // A start inside the goal ends every episode before it begins.
        if start_meets_goal(&self.start.region, &self.goal) {
            return Err(invalid(
                "goal",
                "the goal disc overlaps the start region: every episode would end at its first step".into(),
            ));
        }
        // Every start position must leave room for the agent's body.
        let start_shape = start_region_shape(&self.start.region).map_err(|r| invalid("start.region", r))?;
        for (i, wall) in walls.iter().enumerate() {
            let clearance = region_wall_distance(&start_shape, wall);
            if clearance < r {
                return Err(invalid(
                    "start.region",
                    format!(
                        "the start region lies within the agent radius ({r} m) of wall segment {i} \
                         ({:?} -> {:?}): clearance {clearance:.3} m",
                        wall.a, wall.b
                    ),
                ));
            }
        }
        if let crate::world::spec::HeadingRule::TowardsGoal { jitter }
        | crate::world::spec::HeadingRule::Fixed { angle: jitter } = self.start.heading
        {
            if !jitter.is_finite() {
                return Err(invalid("start.heading", "angles must be finite".into()));
            }
        }

        let grid = OccupancyGrid::build(&walls, r, &self.start.region, &self.goal)
            .map_err(|reason| invalid("walls", reason))?;
        let reach = grid.flood_from(start_point(&self.start.region));
        if reach.leaked {
            return Err(invalid(
                "walls",
                "the arena is not enclosed: an agent can walk from the start out of the walls' bounding box".into(),
            ));
        }
        let shortest_path = grid.goal_distance(&reach, &self.goal).ok_or_else(|| {
            invalid("goal", format!("the goal cannot be reached from the start by a disc of radius {r} m"))
        })?;
        self.goal_paths(&walls).map_err(|e| invalid("simulation.goal_sensing", e.to_string()))?;

        let extent = crate::geometry::walls_extent(&walls);
        Ok(ScenarioSummary {
            name: self.name.clone(),
            wall_polylines: self.walls.len(),
            wall_segments: walls.len(),
            extent,
            reachable_area: reach.cells as f64 * grid.cell * grid.cell,
            shortest_path,
            state_len: self.state_len(),
            q_table_bytes: crate::qfunction::QTable::bytes_for(tc.table_rows),
        })
    }
}

fn check_point(field: &str, p: Point) -> Result<(), String> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(format!("{field} has a non-finite coordinate {p:?}"));
    }
    if !p.iter().all(|v| v.abs() <= MAX_COORDINATE) {
        return Err(format!(
            "{field} = {p:?} lies beyond {MAX_COORDINATE} m from the origin, where f32 physics loses precision"
        ));
    }
    Ok(())
}

/// The start region as a parry shape with its pose.
fn start_region_shape(region: &Region) -> Result<(Pose, Box<dyn Shape>), String> {
    match *region {
        Region::Point { at } => {
            check_point("at", at)?;
            Ok((pose_at(at), Box::new(Ball::new(0.0))))
        }
        Region::Disc { center, radius } => {
            check_point("center", center)?;
            if !(radius.is_finite() && radius >= 0.0) {
                return Err(format!("disc radius must be non-negative, got {radius}"));
            }
            Ok((pose_at(center), Box::new(Ball::new(radius as f32))))
        }
        Region::Box { min, max } => {
            check_point("min", min)?;
            check_point("max", max)?;
            if !(min[0] <= max[0] && min[1] <= max[1]) {
                return Err(format!("box min {min:?} must not exceed max {max:?}"));
            }
            let center = [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0];
            let half = Vector::new(((max[0] - min[0]) / 2.0) as f32, ((max[1] - min[1]) / 2.0) as f32);
            Ok((pose_at(center), Box::new(Cuboid::new(half))))
        }
    }
}

fn pose_at(p: Point) -> Pose {
    Pose::from_translation(Vector::new(p[0] as f32, p[1] as f32))
}

/// Distance between the start region and the wall's solid, metres (0 when
/// they overlap).
fn region_wall_distance(region: &(Pose, Box<dyn Shape>), wall: &Wall) -> f64 {
    let capsule = Capsule::new(
        Vector::new(wall.a[0] as f32, wall.a[1] as f32),
        Vector::new(wall.b[0] as f32, wall.b[1] as f32),
        (wall.thickness / 2.0) as f32,
    );
    query::distance(&region.0, region.1.as_ref(), &Pose::IDENTITY, &capsule)
        .map(|d| f64::from(d.distance))
        .unwrap_or(0.0)
}

/// True when some start position lies inside the goal disc.
fn start_meets_goal(region: &Region, goal: &Disc) -> bool {
    let gap = |p: Point| (p[0] - goal.center[0]).hypot(p[1] - goal.center[1]);
    match *region {
        Region::Point { at } => gap(at) <= goal.radius,
        Region::Disc { center, radius } => gap(center) <= goal.radius + radius,
        Region::Box { min, max } => {
            let nearest = [goal.center[0].clamp(min[0], max[0]), goal.center[1].clamp(min[1], max[1])];
            gap(nearest) <= goal.radius
        }
    }
}

/// The y-range of the part of segment `a`-`b` whose x lies in
/// `[xlo, xhi]`, or `None` when no part does.
fn segment_y_range(a: Point, b: Point, xlo: f64, xhi: f64) -> Option<(f64, f64)> {
    let dx = b[0] - a[0];
    let (t0, t1) = if dx == 0.0 {
        if !(xlo..=xhi).contains(&a[0]) {
            return None;
        }
        (0.0, 1.0)
    } else {
        let (u, v) = ((xlo - a[0]) / dx, (xhi - a[0]) / dx);
        (u.min(v).max(0.0), u.max(v).min(1.0))
    };
    if t0 > t1 {
        return None;
    }
    let (y0, y1) = (a[1] + t0 * (b[1] - a[1]), a[1] + t1 * (b[1] - a[1]));
    Some((y0.min(y1), y0.max(y1)))
}

/// Representative start point for the reachability flood fill.
fn start_point(region: &Region) -> Point {
    match *region {
        Region::Point { at } => at,
        Region::Disc { center, .. } => center,
        Region::Box { min, max } => [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
    }
}

/// A coarse grid of where the agent's centre fits.
struct OccupancyGrid {
    origin: Point,
    cell: f64,
    nx: usize,
    ny: usize,
    free: Vec<bool>,
    /// Wall distances computed while building (the work done; tests bound
    /// it).
    #[cfg_attr(not(test), allow(dead_code))]
    distance_checks: usize,
}

struct Reach {
    /// BFS distance in cells (8-connected, diagonal steps cost sqrt 2),
    /// infinite where not reached.
    distance: Vec<f64>,
    cells: usize,
    leaked: bool,
}

impl OccupancyGrid {
    fn build(walls: &[Wall], radius: f64, start: &Region, goal: &Disc) -> Result<Self, String> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut include = |p: Point| {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        };
        for w in walls {
            include(w.a);
            include(w.b);
        }
        include(start_point(start));
        include(goal.center);
        let cell = radius * GRID_CELL_PER_RADIUS;
        let origin = [lo[0] - GRID_MARGIN, lo[1] - GRID_MARGIN];
        let nx = ((hi[0] - lo[0] + 2.0 * GRID_MARGIN) / cell).ceil() as usize + 1;
        let ny = ((hi[1] - lo[1] + 2.0 * GRID_MARGIN) / cell).ceil() as usize + 1;
        if nx.saturating_mul(ny) > MAX_GRID_CELLS {
            return Err(format!(
                "the arena is too large for the reachability check at this agent radius ({nx} x {ny} cells)"
            ));
        }
        // A cell is blocked when some wall comes closer than the radius.
        // Each wall can only block cells within `radius + thickness / 2` of
        // its segment, so it visits the band of cells along it, not the
        // whole grid: the work grows with the walls' length, not with
        // walls x cells (606 segments took minutes that way).
        let mut free = vec![true; nx * ny];
        let mut distance_checks = 0;
        for w in walls {
            let reach = radius + w.thickness / 2.0;
            let to_cell = |v: f64, o: f64| (v - o) / cell;
            let ix0 = to_cell(w.a[0].min(w.b[0]) - reach, origin[0]).floor().max(0.0) as usize;
            let ix1 = (to_cell(w.a[0].max(w.b[0]) + reach, origin[0]).ceil().max(0.0) as usize).min(nx - 1);
            for ix in ix0..=ix1 {
                let x = origin[0] + ix as f64 * cell;
                let Some((ylo, yhi)) = segment_y_range(w.a, w.b, x - reach, x + reach) else {
                    continue;
                };
                let iy0 = to_cell(ylo - reach, origin[1]).floor().max(0.0) as usize;
                let iy1 = (to_cell(yhi + reach, origin[1]).ceil().max(0.0) as usize).min(ny - 1);
                for iy in iy0..=iy1 {
                    let k = iy * nx + ix;
                    if free[k] {
                        distance_checks += 1;
                        free[k] = w.surface_distance([x, origin[1] + iy as f64 * cell]) >= radius;
                    }
                }
            }
        }
        Ok(Self { origin, cell, nx, ny, free, distance_checks })
    }

    fn index_of(&self, p: Point) -> Option<usize> {
        let ix = ((p[0] - self.origin[0]) / self.cell).round();
        let iy = ((p[1] - self.origin[1]) / self.cell).round();
        if ix < 0.0 || iy < 0.0 || ix as usize >= self.nx || iy as usize >= self.ny {
            return None;
        }
        Some(iy as usize * self.nx + ix as usize)
    }

    fn flood_from(&self, start: Point) -> Reach {
        let mut distance = vec![f64::INFINITY; self.free.len()];
        let mut reach = Reach { distance: Vec::new(), cells: 0, leaked: false };
        let Some(s) = self.index_of(start).filter(|&i| self.free[i]) else {
            reach.distance = distance;
            return reach;
        };
        // Dijkstra on a uniform-cost 8-connected grid; a deque suffices
        // because costs are 1 and sqrt 2 and we only need them roughly.
        let mut queue = VecDeque::from([s]);
        distance[s] = 0.0;
        while let Some(i) = queue.pop_front() {
            let (ix, iy) = ((i % self.nx) as i64, (i / self.nx) as i64);
            if ix == 0 || iy == 0 || ix as usize == self.nx - 1 || iy as usize == self.ny - 1 {
                reach.leaked = true;
            }
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (jx, jy) = (ix + dx, iy + dy);
                if jx < 0 || jy < 0 || jx as usize >= self.nx || jy as usize >= self.ny {
                    continue;
                }
                let j = jy as usize * self.nx + jx as usize;
                // Diagonal moves need both side cells free, so the path
                // never cuts a wall corner.
                let side_a = iy as usize * self.nx + jx as usize;
                let side_b = jy as usize * self.nx + ix as usize;
                if !self.free[j] || (dx != 0 && dy != 0 && !(self.free[side_a] && self.free[side_b])) {
                    continue;
                }
                let step = if dx != 0 && dy != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
                if distance[i] + step < distance[j] {
                    distance[j] = distance[i] + step;
                    queue.push_back(j);
                }
            }
        }
        reach.cells = distance.iter().filter(|d| d.is_finite()).count();
        reach.distance = distance;
        reach
    }

    /// Grid path length to the nearest reached cell inside the goal.
    fn goal_distance(&self, reach: &Reach, goal: &Disc) -> Option<f64> {
        let mut best: Option<f64> = None;
        for (i, d) in reach.distance.iter().enumerate() {
            if !d.is_finite() {
                continue;
            }
            let p =
                [self.origin[0] + (i % self.nx) as f64 * self.cell, self.origin[1] + (i / self.nx) as f64 * self.cell];
            if goal.contains(p) {
                best = Some(best.map_or(*d, |b: f64| b.min(*d)));
            }
        }
        best.map(|cells| cells * self.cell)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic stream of numbers in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn start_and_goal() -> (Region, Disc) {
        (Region::Point { at: [1.0, 1.0] }, Disc { center: [2.0, 2.0], radius: 0.3 })
    }

    #[test]
    fn the_banded_grid_equals_checking_every_wall_at_every_cell() {
        let mut state = 7;
        let mut walls = Vec::new();
        for _ in 0..60 {
            let a = [20.0 * uniform(&mut state) - 5.0, 20.0 * uniform(&mut state) - 5.0];
            // Horizontal, vertical and slanted segments of all lengths.
            let b = match walls.len() % 3 {
                0 => [a[0] + 8.0 * uniform(&mut state), a[1]],
                1 => [a[0], a[1] - 8.0 * uniform(&mut state)],
                _ => [a[0] + 6.0 * uniform(&mut state) - 3.0, a[1] + 6.0 * uniform(&mut state) - 3.0],
            };
            walls.push(Wall { a, b, thickness: 0.5 * uniform(&mut state) + 0.01 });
        }
        let (start, goal) = start_and_goal();
        for radius in [0.05, 0.2, 0.7] {
            let grid = OccupancyGrid::build(&walls, radius, &start, &goal).unwrap();
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    let p = [grid.origin[0] + ix as f64 * grid.cell, grid.origin[1] + iy as f64 * grid.cell];
                    let brute = walls.iter().all(|w| w.surface_distance(p) >= radius);
                    assert_eq!(grid.free[iy * grid.nx + ix], brute, "cell ({ix}, {iy}) at radius {radius}");
                }
            }
        }
    }

    #[test]
    fn building_the_grid_visits_only_the_cells_along_the_walls() {
        // A room whose floor is a comb of 4,000 short segments.
        let radius = 0.2;
        let cell = radius * GRID_CELL_PER_RADIUS;
        let mut walls = vec![
            Wall { a: [0.0, 0.0], b: [200.0, 0.0], thickness: 0.1 },
            Wall { a: [200.0, 0.0], b: [200.0, 20.0], thickness: 0.1 },
            Wall { a: [200.0, 20.0], b: [0.0, 20.0], thickness: 0.1 },
            Wall { a: [0.0, 20.0], b: [0.0, 0.0], thickness: 0.1 },
        ];
        for i in 0..4_000 {
            let x = 0.05 * i as f64;
            walls.push(Wall { a: [x, 15.0], b: [x + 0.04, 15.5 + 0.001 * (i % 7) as f64], thickness: 0.02 });
        }
        let (start, goal) = start_and_goal();
        let grid = OccupancyGrid::build(&walls, radius, &start, &goal).unwrap();
        // The band of each wall: its extent widened by its reach on both sides.
        let band: f64 = walls
            .iter()
            .map(|w| {
                let reach = radius + w.thickness / 2.0;
                let columns = ((w.a[0] - w.b[0]).abs() + 2.0 * reach) / cell + 3.0;
                let rows = ((w.a[1] - w.b[1]).abs() + 4.0 * reach) / cell + 3.0;
                columns * rows
            })
            .sum();
        assert!(grid.distance_checks as f64 <= band, "{} checks, band bound {band}", grid.distance_checks);
        let everywhere = walls.len() * grid.free.len();
        assert!(grid.distance_checks * 100 < everywhere, "{} checks vs {everywhere}", grid.distance_checks);
    }
}
