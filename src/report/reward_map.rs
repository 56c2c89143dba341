//! The learned reward over the arena: `R_theta` of the state the simulator
//! senses at each point, for an agent walking the way the demonstrations
//! walk there, over the part of the arena a walker can reach.

use std::collections::VecDeque;

use crate::actions::Action;
use crate::irl::IrlModel;
use crate::irl::LearnedReward;
use crate::learners::Reward;
use crate::plot::Grid;
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;
use crate::world::sensing::Sensor;
use crate::world::spec::Region;
use crate::world::state::AgentState;

/// How the reward map is sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardMapConfig {
    /// Cell size, metres.
    pub cell: f64,
    /// Most cells along either axis (the cell grows for large arenas).
    pub max_cells: usize,
    /// Walking speed of the sensed agent, m/s; `None` takes the mean speed
    /// of the demonstration states.
    pub speed: Option<f64>,
}

impl Default for RewardMapConfig {
    fn default() -> Self {
        Self { cell: 0.1, max_cells: 300, speed: None }
    }
}

/// The speed the map is drawn for: the configured one, or the mean speed
/// of the demonstration states (feature 0 of the model's normalisation).
pub fn map_speed(model: &IrlModel, config: &RewardMapConfig) -> f64 {
    config.speed.unwrap_or_else(|| model.features.prototypes.normaliser.mean.first().copied().unwrap_or(0.0))
}

/// The cells of a map: extent and counts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cells {
    x_range: (f64, f64),
    y_range: (f64, f64),
    columns: usize,
    rows: usize,
}

impl Cells {
    fn size(&self) -> [f64; 2] {
        [(self.x_range.1 - self.x_range.0) / self.columns as f64, (self.y_range.1 - self.y_range.0) / self.rows as f64]
    }

    /// Row-major index of the cell holding `p`, if it is on the map.
    fn index(&self, p: [f64; 2]) -> Option<usize> {
        let [dx, dy] = self.size();
        let c = ((p[0] - self.x_range.0) / dx).floor();
        let r = ((p[1] - self.y_range.0) / dy).floor();
        let on_map = c >= 0.0 && r >= 0.0 && (c as usize) < self.columns && (r as usize) < self.rows;
        // Whole cell numbers on the map: the truncation is exact.
        on_map.then(|| r as usize * self.columns + c as usize)
    }

    fn centre(&self, index: usize) -> [f64; 2] {
        let [dx, dy] = self.size();
        let (r, c) = (index / self.columns, index % self.columns);
        [self.x_range.0 + (c as f64 + 0.5) * dx, self.y_range.0 + (r as f64 + 0.5) * dy]
    }

    /// The 4 (or, with `diagonal`, 8) neighbours of cell `index`.
    fn neighbours(&self, index: usize, diagonal: bool) -> impl Iterator<Item = usize> + '_ {
        let (r, c) = ((index / self.columns) as i64, (index % self.columns) as i64);
        let steps: &[(i64, i64)] = if diagonal {
            &[(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
        } else {
            &[(-1, 0), (0, -1), (0, 1), (1, 0)]
        };
        let (rows, columns) = (self.rows as i64, self.columns as i64);
        steps.iter().filter_map(move |&(dr, dc)| {
            let (r, c) = (r + dr, c + dc);
            (r >= 0 && c >= 0 && r < rows && c < columns).then(|| (r * columns + c) as usize)
        })
    }
}

/// The direction of travel of the demonstrations at every cell, radians:
/// the direction of the sum of the unit step vectors of the steps whose
/// midpoint lies in the cell, or, for a cell no step crosses, that of the
/// nearest cell (in steps of one cell, diagonals included) that has one.
/// `None` everywhere when the demonstrations have no step of any length.
fn headings(demos: &TrajectorySet, cells: &Cells) -> Vec<Option<f64>> {
    let n = cells.columns * cells.rows;
    let mut sum = vec![[0.0f64; 2]; n];
    for t in &demos.trajectories {
        for w in t.samples.windows(2) {
            let (a, b) = (w[0].position, w[1].position);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let length = dx.hypot(dy);
            if !(length > 0.0 && length.is_finite()) {
                continue;
            }
            if let Some(i) = cells.index([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]) {
                sum[i][0] += dx / length;
                sum[i][1] += dy / length;
            }
        }
    }
    let mut heading: Vec<Option<f64>> =
        sum.iter().map(|s| (s[0] != 0.0 || s[1] != 0.0).then(|| s[1].atan2(s[0]))).collect();
    // Breadth-first from every cell with a heading: each other cell takes
    // the heading of the cell it is first reached from.
    let mut queue: VecDeque<usize> = (0..n).filter(|&i| heading[i].is_some()).collect();
    while let Some(i) = queue.pop_front() {
        for j in cells.neighbours(i, true).collect::<Vec<_>>() {
            if heading[j].is_none() {
                heading[j] = heading[i];
                queue.push_back(j);
            }
        }
    }
    heading
}

/// The directions of travel of `demos` over the reward map of `scenario`
/// drawn with `config` (see [`reward_grid`]), as a grid of radians (NaN
/// where there is none).
pub fn travel_headings(scenario: &Scenario, demos: &TrajectorySet, config: &RewardMapConfig) -> Grid {
    let cells = cells(scenario, config);
    let values = headings(demos, &cells).into_iter().map(|h| h.unwrap_or(f64::NAN)).collect();
    Grid { x_range: cells.x_range, y_range: cells.y_range, columns: cells.columns, rows: cells.rows, values }
}

fn cells(scenario: &Scenario, config: &RewardMapConfig) -> Cells {
    let walls = scenario.wall_segments();
    let span = |axis: usize| {
        walls
            .iter()
            .flat_map(|w| [w.a[axis], w.b[axis]])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let (x_range, y_range) = (span(0), span(1));
    let count = |(lo, hi): (f64, f64)| {
        // Whole cells; at least one, at most max_cells.
        (((hi - lo) / config.cell).ceil().max(1.0) as usize).min(config.max_cells.max(1))
    };
    Cells { x_range, y_range, columns: count(x_range), rows: count(y_range) }
}

/// `R_theta` at the centre of every cell over the walls' bounding box, for
/// an agent there walking at `map_speed` in the demonstrations' direction
/// of travel at that place (see [`travel_headings`]; straight at the goal
/// centre when the demonstrations have no steps) and keeping its speed and
/// heading (the action features' reference), sensed as the simulator
/// senses it. NaN marks the cells without a value: where the body would
/// overlap a wall, and where no walker gets (cells not connected, through
/// cells where the body fits, to the start region's centre or to a cell
/// the demonstrations cross: outside the walls).
pub fn reward_grid(
    scenario: &Scenario,
    model: &IrlModel,
    reward: &LearnedReward,
    demos: &TrajectorySet,
    config: &RewardMapConfig,
) -> Grid {
    let mut sensor = Sensor::of_world(&scenario.world());
    let cells = cells(scenario, config);
    let n = cells.columns * cells.rows;
    let free: Vec<bool> = (0..n).map(|i| sensor.penetration(cells.centre(i)) <= 0.0).collect();
    let heading = headings(demos, &cells);

    let start = match scenario.start.region {
        Region::Point { at } => at,
        Region::Disc { center, .. } => center,
        Region::Box { min, max } => [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
    };
    let crossed = demos.trajectories.iter().flat_map(|t| t.samples.iter().filter_map(|s| cells.index(s.position)));
    let mut reached = vec![false; n];
    let mut queue: VecDeque<usize> = VecDeque::new();
    for seed in cells.index(start).into_iter().chain(crossed) {
        if free[seed] && !reached[seed] {
            reached[seed] = true;
            queue.push_back(seed);
        }
    }
    while let Some(i) = queue.pop_front() {
        for j in cells.neighbours(i, false).collect::<Vec<_>>() {
            if free[j] && !reached[j] {
                reached[j] = true;
                queue.push_back(j);
            }
        }
    }

    let speed = map_speed(model, config);
    let r = reward.reward();
    let values = (0..n)
        .map(|i| {
            if !reached[i] {
                return f64::NAN;
            }
            let position = cells.centre(i);
            let heading = heading[i].unwrap_or_else(|| sensor.goal_direction(position));
            r.reward(&sensor.observe(&AgentState { position, speed, heading }), Action::KEEP)
        })
        .collect();
    Grid { x_range: cells.x_range, y_range: cells.y_range, columns: cells.columns, rows: cells.rows, values }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::{FeatureExpectations, Prototypes, RewardFeatures, RewardWeights, StateNormaliser};
    use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySource};

    /// One prototype at the mean state, plus the bias feature.
    fn model_and_reward(scenario: &Scenario, theta: Vec<f64>) -> (IrlModel, LearnedReward) {
        let dims = scenario.state_len();
        let mut mean = vec![0.0; dims];
        mean[0] = 1.25;
        let prototypes =
            Prototypes { normaliser: StateNormaliser { mean, scale: vec![1.0; dims] }, centres: vec![vec![0.0; dims]] };
        let features = RewardFeatures::new(prototypes, Some(1.0), true);
        let model = IrlModel {
            features: features.clone(),
            f_demo: FeatureExpectations { mean: vec![0.0; 2], std_error: vec![0.0; 2], samples: 1 },
            demonstrated_route: None,
            demonstrations: 1,
            demonstration_states: 1,
            held_out: 0,
            pace: None,
        };
        (model, LearnedReward { iteration: 0, features, theta: RewardWeights(theta), goal_bonus: 0.0 })
    }

    #[test]
    fn covers_the_walls_marks_cells_inside_them_and_evaluates_the_reward_elsewhere() {
        let scenario = Scenario::default_maze().unwrap();
        // Only the bias weight: R = 1 wherever the body fits.
        let (model, reward) = model_and_reward(&scenario, vec![0.0, 1.0]);
        let config = RewardMapConfig::default();
        assert_eq!(map_speed(&model, &config), 1.25, "the demonstrations' mean speed");
        let none = TrajectorySet { trajectories: vec![], frame_rate: None, description: String::new() };
        let grid = reward_grid(&scenario, &model, &reward, &none, &config);
        let walls = scenario.wall_segments();
        let xs: Vec<f64> = walls.iter().flat_map(|w| [w.a[0], w.b[0]]).collect();
        assert_eq!(grid.x_range.0, xs.iter().copied().fold(f64::INFINITY, f64::min));
        assert_eq!(grid.columns, ((grid.x_range.1 - grid.x_range.0) / config.cell).ceil() as usize);
        let missing = grid.values.iter().filter(|v| v.is_nan()).count();
        assert!(missing > 0 && missing < grid.values.len() / 2, "{missing} of {} cells in walls", grid.values.len());
        assert!(grid.values.iter().filter(|v| !v.is_nan()).all(|&v| v == 1.0));

        // With the RBF weight the reward varies with the sensed state.
        let (model, reward) = model_and_reward(&scenario, vec![1.0, 0.0]);
        let grid = reward_grid(&scenario, &model, &reward, &none, &config);
        let finite: Vec<f64> = grid.values.iter().copied().filter(|v| v.is_finite()).collect();
        let (lo, hi) = finite.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo >= 0.0 && hi <= 1.0 && hi > lo, "RBF values in [0, 1] that vary: {lo}..{hi}");
    }

    fn walk(id: u64, points: &[[f64; 2]]) -> Trajectory {
        let samples = points.iter().enumerate().map(|(k, &p)| TrajectorySample::at(k as f64, p)).collect();
        Trajectory { id, samples, source: TrajectorySource { origin: "test".into(), kind: "test".into() } }
    }

    #[test]
    fn the_heading_follows_the_demonstrations_and_spreads_to_cells_they_do_not_cross() {
        let scenario = Scenario::default_maze().unwrap();
        let config = RewardMapConfig::default();
        // East along y = 2 up to x = 7, then north from (7, 2) to (7, 3.5).
        let mut east: Vec<[f64; 2]> = (0..=50).map(|k| [2.0 + 0.1 * f64::from(k), 2.0]).collect();
        east.extend((1..=15).map(|k| [7.0, 2.0 + 0.1 * f64::from(k)]));
        let demos = TrajectorySet { trajectories: vec![walk(0, &east)], frame_rate: None, description: String::new() };
        let grid = travel_headings(&scenario, &demos, &config);
        let at = |p: [f64; 2]| {
            let cells = cells(&scenario, &config);
            grid.values[cells.index(p).unwrap()]
        };
        assert!(at([3.05, 2.05]).abs() < 1e-9, "east on the first leg: {}", at([3.05, 2.05]));
        assert!((at([7.05, 3.05]) - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "north on the second");
        // Far below the first leg: the nearest crossed cell's heading.
        assert!(at([3.05, 0.55]).abs() < 1e-9);
        assert!(grid.values.iter().all(|v| v.is_finite()), "every cell has a heading");
    }

    #[test]
    fn cells_outside_the_walls_have_no_value() {
        // The maze with an L-shaped boundary: the corner x > 11, y > 4 of
        // the bounding box is outside.
        let text = include_str!("../../assets/maze.toml").replace(
            "points = [[0.0, 0.0], [14.0, 0.0], [14.0, 8.0], [0.0, 8.0], [0.0, 0.0]]",
            "points = [[0.0, 0.0], [14.0, 0.0], [14.0, 4.0], [11.0, 4.0], [11.0, 8.0], [0.0, 8.0], [0.0, 0.0]]",
        );
        let scenario = Scenario::from_toml_str(&text, "L-shaped maze").unwrap();
        let (model, reward) = model_and_reward(&scenario, vec![0.0, 1.0]);
        let none = TrajectorySet { trajectories: vec![], frame_rate: None, description: String::new() };
        let config = RewardMapConfig::default();
        let grid = reward_grid(&scenario, &model, &reward, &none, &config);
        let cells = cells(&scenario, &config);
        let at = |p: [f64; 2]| grid.values[cells.index(p).unwrap()];
        assert!(at([12.55, 6.05]).is_nan() && at([13.55, 7.55]).is_nan(), "outside the walls");
        assert_eq!(at([12.55, 2.05]), 1.0, "inside, next to the goal");
        assert_eq!(at([7.05, 4.85]), 1.0, "inside the corridor");
    }
}
