//! The learned reward over the arena: `R_theta` of the state the simulator
//! senses at each point, for an agent walking towards the goal.

use crate::irl::run::LearnedReward;
use crate::irl::IrlModel;
use crate::learners::StateReward;
use crate::output::plot::Grid;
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
/// centre (goal angle 0), sensed as the simulator senses it. Cells where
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
        r.reward(&sensor.observe(&AgentState { position, speed, heading }))
    })
}
