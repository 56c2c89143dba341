//! What the agent senses: the state features of the reference study,
//! computed with parry2d point queries against the wall shapes.

use std::sync::Arc;

use parry2d::math::{Pose, Vector};
use parry2d::query::PointQuery;
use parry2d::shape::Capsule;

use super::pace::WalkerSenses;
use super::spec::WorldSpec;
use super::state::{AgentState, StateVector, MAX_SENSED_WALLS};
use crate::actions::wrap_angle;
use crate::geometry::path_field::PathField;
use crate::geometry::{bearing, Disc, Wall};

/// One sensed wall: distance from the agent's edge to the wall's surface
/// and the angle of the wall's nearest point relative to the goal line
/// (the first leg of the walkable path with walkable-path sensing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallReading {
    /// Index of the wall segment in scenario order.
    pub wall: usize,
    /// Edge-to-surface distance, metres (negative when penetrating).
    pub distance: f64,
    /// Angle of the nearest point, radians in (-pi, pi], relative to the
    /// line from the agent to the goal (positive = left of it).
    pub angle: f64,
}

/// Computes state vectors for an agent in a fixed set of walls.
#[derive(Debug, Clone)]
pub struct Sensor {
    walls: Vec<Capsule>,
    goal: Disc,
    agent_radius: f64,
    nearest: usize,
    // Reused per call so sensing never allocates.
    scratch: Vec<WallReading>,
    // Edge-to-surface distance of the nearest wall at the last reading.
    clearance: f64,
    // With walkable-path sensing: where the goal lies along the floor.
    goal_paths: Option<Arc<PathField>>,
    // What the walker senses of their pace (plain without paces).
    senses: WalkerSenses,
}

impl Sensor {
    /// A sensor for `walls`, reporting the `nearest` closest ones.
    pub fn new(walls: &[Wall], goal: Disc, agent_radius: f64, nearest: usize) -> Self {
        let shapes = walls
            .iter()
            .map(|w| {
                Capsule::new(
                    Vector::new(w.a[0] as f32, w.a[1] as f32),
                    Vector::new(w.b[0] as f32, w.b[1] as f32),
                    (w.thickness / 2.0) as f32,
                )
            })
            .collect::<Vec<_>>();
        Self {
            scratch: Vec::with_capacity(shapes.len()),
            walls: shapes,
            goal,
            agent_radius,
            nearest: nearest.min(MAX_SENSED_WALLS),
            clearance: f64::INFINITY,
            goal_paths: None,
            senses: WalkerSenses::PLAIN,
        }
    }

    /// The sensor of `world`: its walls, goal, body and goal sensing.
    pub fn of_world(world: &WorldSpec) -> Self {
        let mut sensor = Self::new(&world.walls, world.goal, world.agent.radius, world.simulation.nearest_walls);
        sensor.goal_paths = world.goal_paths.clone();
        sensor
    }

    /// Direction and distance of the goal from `position`: along the
    /// walkable path when the sensor has one there, else along the straight
    /// line.
    fn goal_frame(&self, position: [f64; 2]) -> (f64, f64) {
        if let Some(path) = self.goal_paths.as_ref().and_then(|field| field.path_from(position)) {
            return (path.direction, path.distance);
        }
        bearing(position, self.goal.center)
    }

    /// Senses as a walker of `senses` from now on: speeds and wall
    /// distances multiplied by its scales, its pace (if any) appended to
    /// every state (see [`PaceModel`](super::PaceModel)).
    pub fn set_pace(&mut self, senses: WalkerSenses) {
        self.senses = senses;
    }

    /// Number of walls reported.
    pub fn nearest(&self) -> usize {
        self.nearest
    }

    /// Direction of the goal from `position`: the line to its centre, or
    /// the first leg of the walkable path.
    pub fn goal_direction(&self, position: [f64; 2]) -> f64 {
        self.goal_frame(position).0
    }

    /// Distance to the goal centre from `position`, metres: straight or
    /// along the walkable path.
    pub fn goal_distance(&self, position: [f64; 2]) -> f64 {
        self.goal_frame(position).1
    }

    /// Readings of all walls, nearest first (ties by wall index).
    pub fn wall_readings(&mut self, position: [f64; 2]) -> &[WallReading] {
        let goal_dir = self.goal_direction(position);
        self.readings_towards(position, goal_dir)
    }

    fn readings_towards(&mut self, position: [f64; 2], goal_dir: f64) -> &[WallReading] {
        let p = Vector::new(position[0] as f32, position[1] as f32);
        self.scratch.clear();
        for (i, wall) in self.walls.iter().enumerate() {
            let proj = wall.project_point(&Pose::IDENTITY, p, false);
            let offset = proj.point - p;
            let centre_distance = f64::from(offset.length());
            let surface = if proj.is_inside { -centre_distance } else { centre_distance };
            self.scratch.push(WallReading {
                wall: i,
                distance: surface - self.agent_radius,
                angle: wrap_angle(f64::from(offset.y).atan2(f64::from(offset.x)) - goal_dir),
            });
        }
        let k = self.nearest.min(self.scratch.len());
        let by_distance =
            |a: &WallReading, b: &WallReading| a.distance.total_cmp(&b.distance).then(a.wall.cmp(&b.wall));
        if k < self.scratch.len() {
            self.scratch.select_nth_unstable_by(k, by_distance);
        }
        self.scratch[..k].sort_unstable_by(by_distance);
        self.clearance = self.scratch.first().map_or(f64::INFINITY, |r| r.distance);
        &self.scratch[..k]
    }

    /// The state vector: speed (times the speed scale), heading relative
    /// to the goal line, goal distance, then (distance times the wall
    /// scale, angle) of each of the k nearest walls, and the walker's pace
    /// if it is sensed.
    pub fn observe(&mut self, agent: &AgentState) -> StateVector {
        // A walker with a destination of their own heads for it; the others
        // for the goal's centre.
        let (goal_direction, goal_distance) = match self.senses.destination {
            Some(destination) => bearing(agent.position, destination),
            None => self.goal_frame(agent.position),
        };
        let goal_angle = wrap_angle(agent.heading - goal_direction);
        let mut state = StateVector::new(agent.speed * self.senses.speed_scale, goal_angle, goal_distance);
        let wall_scale = self.senses.wall_scale;
        for r in self.readings_towards(agent.position, goal_direction) {
            // Contact reads as distance 0: penetration depth is not a
            // feature a pedestrian perceives.
            // Scaled by the walker's lane (1 without one), so contact
            // still reads as 0.
            state.push_wall(r.distance.max(0.0) * wall_scale, r.angle);
        }
        self.senses.append_own(state)
    }

    /// Edge-to-surface distance of the nearest wall at the last reading
    /// (`observe` or `wall_readings`), metres; negative when penetrating.
    pub fn clearance(&self) -> f64 {
        self.clearance
    }

    /// The deepest penetration of the agent's body into any wall, metres
    /// (positive when the body overlaps a wall, otherwise 0).
    pub fn penetration(&mut self, position: [f64; 2]) -> f64 {
        self.wall_readings(position).first().map_or(0.0, |r| (-r.distance).max(0.0))
    }
}
