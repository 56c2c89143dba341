//! The agent's kinematic state and the feature vector it senses.

use serde::{Deserialize, Serialize};

use crate::actions::wrap_angle;

/// Most walls a state vector can hold (k in the scenario is at most this).
pub const MAX_SENSED_WALLS: usize = 8;
/// Features before the wall pairs: speed, goal angle, goal distance.
pub const OWN_FEATURES: usize = 3;
/// Longest state vector of the agent's own features and the walls.
const MAX_WALLS_END: usize = OWN_FEATURES + 2 * MAX_SENSED_WALLS;
/// Longest state vector: the walls, then one dimension of the walker's own
/// when they sense one: their pace (see [`PaceSensing`](super::PaceSensing))
/// or their lane offset (see [`LaneSensing`](super::LaneSensing)).
pub const MAX_STATE_LEN: usize = MAX_WALLS_END + 1;

/// State vector length for `nearest_walls` sensed walls.
pub fn state_len(nearest_walls: usize) -> usize {
    OWN_FEATURES + 2 * nearest_walls
}

/// Where the agent is and how it walks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgentState {
    /// Centre of the body, metres.
    pub position: [f64; 2],
    /// Walking speed the agent commands, m/s.
    pub speed: f64,
    /// Walking direction, radians in (-pi, pi].
    pub heading: f64,
}

impl AgentState {
    /// Desired velocity from speed and heading.
    pub fn desired_velocity(&self) -> [f64; 2] {
        [self.speed * self.heading.cos(), self.speed * self.heading.sin()]
    }
}

/// The real-valued state features, stored inline so that sensing and
/// learning never allocate per step.
///
/// Layout: `[speed, goal_angle, goal_distance, wall_distance_1,
/// wall_angle_1, ..., wall_distance_k, wall_angle_k]`, nearest wall first;
/// a walker who senses their pace or lane offset as a state dimension
/// appends it last.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVector {
    values: [f32; MAX_STATE_LEN],
    len: usize,
    // Whether the last value is the walker's own (a pace or a lane offset)
    // rather than a wall's.
    paced: bool,
}

impl StateVector {
    /// A vector holding the agent's own features and no walls yet.
    pub fn new(speed: f64, goal_angle: f64, goal_distance: f64) -> Self {
        let mut values = [0.0; MAX_STATE_LEN];
        values[0] = speed as f32;
        values[1] = goal_angle as f32;
        values[2] = goal_distance as f32;
        Self { values, len: OWN_FEATURES, paced: false }
    }

    /// Builds a vector from raw values (e.g. read back from a file); `None`
    /// if the length is not `3 + 2k` with k in 0..=MAX_SENSED_WALLS.
    pub fn from_slice(values: &[f32]) -> Option<Self> {
        if values.len() < OWN_FEATURES
            || values.len() > MAX_WALLS_END
            || !(values.len() - OWN_FEATURES).is_multiple_of(2)
        {
            return None;
        }
        let mut v = [0.0; MAX_STATE_LEN];
        v[..values.len()].copy_from_slice(values);
        Some(Self { values: v, len: values.len(), paced: false })
    }

    /// Appends one sensed wall; ignored past MAX_SENSED_WALLS.
    pub fn push_wall(&mut self, distance: f64, angle: f64) {
        if !self.paced && self.len + 2 <= MAX_WALLS_END {
            self.values[self.len] = distance as f32;
            self.values[self.len + 1] = angle as f32;
            self.len += 2;
        }
    }

    /// The features as a slice.
    pub fn as_slice(&self) -> &[f32] {
        &self.values[..self.len]
    }

    /// Own speed, m/s.
    pub fn speed(&self) -> f32 {
        self.values[0]
    }

    /// This state with its speed multiplied by `scale` (a walker sensing
    /// their speed against their pace; see [`PaceModel`](super::PaceModel)).
    pub fn with_speed_scaled(mut self, scale: f64) -> Self {
        self.values[0] = (f64::from(self.values[0]) * scale) as f32;
        self
    }

    /// This state with its wall distances multiplied by `scale` (a walker
    /// sensing the walls against the clearance they keep; see
    /// [`LaneModel`](super::LaneModel)).
    pub fn with_walls_scaled(mut self, scale: f64) -> Self {
        for k in (OWN_FEATURES..self.walls_end()).step_by(2) {
            self.values[k] = (f64::from(self.values[k]) * scale) as f32;
        }
        self
    }

    /// This state as a walker heading for `direction` (radians, the goal
    /// `distance` metres away) senses it, where it was sensed towards
    /// another goal line by a walker of `heading`: the goal angle and
    /// distance replaced, every wall's angle turned by the change of the
    /// goal line (see [`DestinationModel`](super::DestinationModel)).
    pub fn towards(mut self, heading: f64, direction: f64, distance: f64) -> Self {
        let old_direction = heading - f64::from(self.values[1]);
        let turn = old_direction - direction;
        self.values[1] = wrap_angle(heading - direction) as f32;
        self.values[2] = distance as f32;
        for k in (OWN_FEATURES + 1..self.walls_end()).step_by(2) {
            self.values[k] = wrap_angle(f64::from(self.values[k]) + turn) as f32;
        }
        self
    }

    /// This state with the walker's pace (m/s) appended as its last
    /// dimension, after the walls (see
    /// [`PaceSensing`](super::PaceSensing)).
    pub fn with_pace(self, pace: f64) -> Self {
        self.with_walker_value(pace)
    }

    /// This state with the walker's lane offset appended as its last
    /// dimension: the nearest wall's distance minus `clearance`, the one
    /// they keep (0 without walls; see [`LaneSensing`](super::LaneSensing)).
    pub fn with_lane_offset(self, clearance: f64) -> Self {
        let offset = self.nearest_wall_distance().map_or(0.0, |d| f64::from(d) - clearance);
        self.with_walker_value(offset)
    }

    // Where the walls end: before the walker's own dimension, if any.
    fn walls_end(&self) -> usize {
        self.len - usize::from(self.paced)
    }

    fn with_walker_value(mut self, value: f64) -> Self {
        if !self.paced && self.len < MAX_STATE_LEN {
            self.values[self.len] = value as f32;
            self.len += 1;
            self.paced = true;
        }
        self
    }

    /// Distance to the nearest sensed wall, metres (`None` without walls).
    pub fn nearest_wall_distance(&self) -> Option<f32> {
        (self.walls_end() > OWN_FEATURES).then(|| self.values[OWN_FEATURES])
    }

    /// Heading relative to the goal line, radians.
    pub fn goal_angle(&self) -> f32 {
        self.values[1]
    }

    /// Distance to the goal centre, metres.
    pub fn goal_distance(&self) -> f32 {
        self.values[2]
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a state has at least the agent's own features.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Names of the features, in layout order, for reports and CSV headers.
pub fn feature_names(nearest_walls: usize) -> Vec<String> {
    let mut names = vec!["speed".to_string(), "goal_angle".into(), "goal_distance".into()];
    for i in 1..=nearest_walls {
        names.push(format!("wall{i}_distance"));
        names.push(format!("wall{i}_angle"));
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pace_follows_the_walls_and_is_not_read_back_as_a_plain_state() {
        let mut state = StateVector::new(1.0, 0.25, 3.0);
        state.push_wall(0.5, -0.5);
        let paced = state.with_pace(1.25);
        assert_eq!(paced.as_slice(), &[1.0, 0.25, 3.0, 0.5, -0.5, 1.25]);
        assert_eq!(paced.nearest_wall_distance(), Some(0.5));
        assert_eq!(StateVector::new(1.0, 0.0, 3.0).with_pace(1.25).nearest_wall_distance(), None);
        // Files hold plain states: 3 + 2k values.
        assert_eq!(StateVector::from_slice(state.as_slice()), Some(state));
        assert_eq!(StateVector::from_slice(paced.as_slice()), None);
        // The longest state: every wall and the pace; no wall past them.
        let mut full = StateVector::new(1.0, 0.0, 3.0);
        for _ in 0..=MAX_SENSED_WALLS {
            full.push_wall(0.5, 0.0);
        }
        assert_eq!(full.len(), state_len(MAX_SENSED_WALLS));
        assert_eq!(full.with_pace(1.0).len(), MAX_STATE_LEN);
        // A lane offset takes the same place: the nearest wall's distance
        // minus the clearance kept.
        let offset = state.with_lane_offset(0.2);
        assert_eq!(offset.as_slice(), &[1.0, 0.25, 3.0, 0.5, -0.5, 0.3]);
        assert_eq!(offset.nearest_wall_distance(), Some(0.5));
        assert_eq!(offset.with_pace(1.0), offset, "one own dimension at most");
        assert_eq!(StateVector::new(1.0, 0.0, 3.0).with_lane_offset(0.2).as_slice(), &[1.0, 0.0, 3.0, 0.0]);
    }
}
