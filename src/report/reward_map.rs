//! The learned reward over the arena: `R_theta` of the state the simulator
//! senses at each point, for an agent walking towards the goal.

use crate::actions::Action;
use crate::irl::IrlModel;
use crate::irl::LearnedReward;
use crate::learners::Reward;
use crate::plot::Grid;
use crate::scenario::Scenario;
use crate::world::sensing::Sensor;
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

/// `R_theta` at the centre of every cell over the walls' bounding box, for
/// an agent there walking at [`map_speed`] straight towards the goal
/// centre (goal angle 0) and keeping its speed and heading (the action
/// features' reference), sensed as the simulator senses it. Cells where
/// the body would overlap a wall hold NaN.
pub fn reward_grid(scenario: &Scenario, model: &IrlModel, reward: &LearnedReward, config: &RewardMapConfig) -> Grid {
    let walls = scenario.wall_segments();
    let mut sensor = Sensor::new(&walls, scenario.goal, scenario.agent.radius, scenario.simulation.nearest_walls);
    let span = |axis: usize| {
        walls
            .iter()
            .flat_map(|w| [w.a[axis], w.b[axis]])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let (x_range, y_range) = (span(0), span(1));
    let cells = |(lo, hi): (f64, f64)| {
        // Whole cells; at least one, at most max_cells.
        (((hi - lo) / config.cell).ceil().max(1.0) as usize).min(config.max_cells.max(1))
    };
    let (columns, rows) = (cells(x_range), cells(y_range));
    let speed = map_speed(model, config);
    let r = reward.reward();
    Grid::sample(x_range, y_range, columns, rows, |position| {
        if sensor.penetration(position) > 0.0 {
            return f64::NAN;
        }
        let heading = sensor.goal_direction(position);
        r.reward(&sensor.observe(&AgentState { position, speed, heading }), Action::KEEP)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::{FeatureExpectations, Prototypes, RewardFeatures, RewardWeights, StateNormaliser};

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
        let grid = reward_grid(&scenario, &model, &reward, &config);
        let walls = scenario.wall_segments();
        let xs: Vec<f64> = walls.iter().flat_map(|w| [w.a[0], w.b[0]]).collect();
        assert_eq!(grid.x_range.0, xs.iter().copied().fold(f64::INFINITY, f64::min));
        assert_eq!(grid.columns, ((grid.x_range.1 - grid.x_range.0) / config.cell).ceil() as usize);
        let missing = grid.values.iter().filter(|v| v.is_nan()).count();
        assert!(missing > 0 && missing < grid.values.len() / 2, "{missing} of {} cells in walls", grid.values.len());
        assert!(grid.values.iter().filter(|v| !v.is_nan()).all(|&v| v == 1.0));

        // With the RBF weight the reward varies with the sensed state.
        let (model, reward) = model_and_reward(&scenario, vec![1.0, 0.0]);
        let grid = reward_grid(&scenario, &model, &reward, &config);
        let finite: Vec<f64> = grid.values.iter().copied().filter(|v| v.is_finite()).collect();
        let (lo, hi) = finite.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo >= 0.0 && hi <= 1.0 && hi > lo, "RBF values in [0, 1] that vary: {lo}..{hi}");
    }
}
