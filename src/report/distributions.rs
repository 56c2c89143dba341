//! Per-path measures behind the distributions figure: path length, time
//! to the goal and smallest wall clearance of every path of a group.

use crate::analysis::metrics::{cut_at_goal, min_wall_clearance, polyline_length, positions, time_to_goal};
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;

/// The measures of every path of one group, each path cut at the goal
/// first (as the metrics table does); paths of no length are left out, as
/// the comparison leaves them out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PathMeasures {
    /// Path length, metres, one per path.
    pub path_length: Vec<f64>,
    /// Time to the goal, seconds, one per path that reaches it.
    pub time_to_goal: Vec<f64>,
    /// Smallest distance of the body's edge to a wall, metres, one per path.
    pub min_wall_clearance: Vec<f64>,
}

impl PathMeasures {
    /// The measures of the paths of `set` in `scenario`.
    pub fn of(set: &TrajectorySet, scenario: &Scenario) -> Self {
        let walls = scenario.wall_segments();
        let mut m = Self::default();
        for t in &set.trajectories {
            let cut = cut_at_goal(t, &scenario.goal);
            let path = positions(&cut);
            let length = polyline_length(&path);
            if length.is_nan() || length <= 0.0 {
                continue;
            }
            m.path_length.push(length);
            m.time_to_goal.extend(time_to_goal(&cut, &scenario.goal));
            m.min_wall_clearance.extend(min_wall_clearance(&path, &walls, scenario.agent.radius));
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{Trajectory, TrajectorySource};

    #[test]
    fn measures_each_path_cut_at_the_goal() {
        let scenario = Scenario::default_maze().unwrap();
        let goal = scenario.goal.center;
        // Two walks towards the goal centre, one reaching it; one of no length.
        let source = TrajectorySource { origin: "test".into(), kind: "test".into() };
        let towards = |id: u64, seconds: f64| {
            let from = [goal[0] - 2.0, goal[1]];
            Trajectory::straight(id, from, [1.0, 0.0], seconds, 10.0, source.clone())
        };
        let still = Trajectory::straight(9, goal, [0.0, 0.0], 1.0, 10.0, source.clone());
        let set = TrajectorySet {
            trajectories: vec![towards(0, 4.0), towards(1, 0.5), still],
            frame_rate: Some(10.0),
            description: String::new(),
        };
        let m = PathMeasures::of(&set, &scenario);
        assert_eq!(m.path_length.len(), 2, "{m:?}");
        // Cut at the first sample inside the goal disc: shorter than 2 m.
        assert!(m.path_length[0] < 2.0 && m.path_length[0] > 2.0 - scenario.goal.radius - 0.11, "{m:?}");
        assert_eq!(m.time_to_goal.len(), 1, "only the first walk arrives");
        assert_eq!(m.min_wall_clearance.len(), 2);
    }
}
