//! The rapier2d side of the world: static wall colliders and one dynamic
//! ball driven by a desired velocity.

use rapier2d::prelude::*;

use crate::geometry::Wall;

/// Result of driving the agent for one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsStep {
    /// Position after the step, metres.
    pub position: [f64; 2],
    /// Velocity after the step (after contact resolution), m/s.
    pub velocity: [f64; 2],
}

/// A rapier2d world holding the walls and the agent's body.
pub struct Physics {
    world: PhysicsWorld,
    agent: RigidBodyHandle,
    // What the world is built from, to build it afresh for each episode.
    walls: Vec<Wall>,
    agent_radius: f64,
    substep_dt: f64,
}

impl Physics {
    /// Builds the world: each wall is a static capsule (its segment swept by
    /// half its thickness), the agent a frictionless ball so that it slides
    /// along walls instead of sticking to them.
    pub fn new(walls: &[Wall], agent_radius: f64, substep_dt: f64) -> Self {
        let (world, agent) = Self::build(walls, agent_radius, substep_dt);
        Self { world, agent, walls: walls.to_vec(), agent_radius, substep_dt }
    }

    fn build(walls: &[Wall], agent_radius: f64, substep_dt: f64) -> (PhysicsWorld, RigidBodyHandle) {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = substep_dt as Real;
        for wall in walls {
            let collider = ColliderBuilder::capsule_from_endpoints(
                to_vector(wall.a),
                to_vector(wall.b),
                (wall.thickness / 2.0) as Real,
            )
            .friction(0.0)
            .restitution(0.0);
            world.insert_collider(collider, None);
        }
        let body = RigidBodyBuilder::dynamic()
            .lock_rotations()
            .can_sleep(false)
            // CCD keeps a fast agent from tunnelling through thin walls.
            .ccd_enabled(true);
        let agent = world.insert_body(body);
        let collider = ColliderBuilder::ball(agent_radius as Real)
            .friction(0.0)
            .restitution(0.0)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution_combine_rule(CoefficientCombineRule::Min);
        world.insert_collider(collider, Some(agent));
        (world, agent)
    }

    /// Starts an episode: the agent at rest at `position` in a world built
    /// afresh. Rapier keeps broad-phase, contact and island state from step
    /// to step, so in a reused world an episode would depend on the
    /// episodes before it (measured: random walks in the HERMES corridor
    /// diverged after a few episodes), and with it a rollout's result on
    /// which rollouts its thread ran before, and a resumed run on where it
    /// restarted.
    pub fn reset(&mut self, position: [f64; 2]) {
        (self.world, self.agent) = Self::build(&self.walls, self.agent_radius, self.substep_dt);
        self.place(position);
    }

    /// Teleports the agent to `position` at rest.
    pub fn place(&mut self, position: [f64; 2]) {
        if let Some(body) = self.world.bodies.get_mut(self.agent) {
            body.set_translation(to_vector(position), true);
            body.set_linvel(Vector::ZERO, true);
        }
        // Refresh contacts for the new position so that the first step
        // starts from the right contact state.
        self.world.detect_collisions(&(), &());
    }

    /// Whether a move of `reach` metres from a position with wall
    /// clearance `clearance` certainly touches no wall, so that
    /// [`Self::glide`] gives exactly what [`Self::drive`] would: the
    /// clearance must exceed the reach by twice rapier's contact prediction
    /// distance (within it, rapier starts speculative contacts), and the
    /// speed must stay under rapier's per-substep speed cap.
    pub fn is_free_move(&self, clearance: f64, speed: f64, duration: f64) -> bool {
        let params = &self.world.integration_parameters;
        let margin = 2.0 * f64::from(params.prediction_distance());
        speed < f64::from(params.max_linear_velocity()) && clearance - speed * duration > margin
    }

    /// Moves the agent at `velocity` for `substeps` physics steps with no
    /// wall in reach (check [`Self::is_free_move`] first), skipping rapier's
    /// pipeline: broad phase, narrow phase and solver have nothing to do for
    /// a free ball, and they cost most of an environment step. The position
    /// is integrated the way rapier's solver integrates a free body,
    /// `x += v * (dt / n)` in f32 over its `n` solver substeps, so the
    /// position is the same, bit for bit (a test checks this). Rapier's
    /// broad phase then meets the new position one or more steps late,
    /// which can reorder its contact pairs: at a later wall contact the
    /// solver's result may differ in the last bits (under 2e-6 m over
    /// 15,000 random maze steps, tests/world.rs); runs stay deterministic.
    pub fn glide(&mut self, velocity: [f64; 2], substeps: u32) -> PhysicsStep {
        let params = &self.world.integration_parameters;
        let solver_substeps = params.num_solver_iterations;
        let h = params.dt / solver_substeps as Real;
        let v = to_vector(velocity);
        let Some(body) = self.world.bodies.get_mut(self.agent) else {
            return PhysicsStep { position: [f64::NAN; 2], velocity: [f64::NAN; 2] };
        };
        let mut x = body.translation();
        for _ in 0..substeps as usize * solver_substeps {
            x += v * h;
        }
        body.set_translation(x, true);
        body.set_linvel(v, true);
        PhysicsStep { position: from_vector(x), velocity: from_vector(v) }
    }

    /// Drives the agent at `velocity` for `substeps` physics steps; rapier
    /// resolves wall contacts (the agent slides, it never passes through).
    /// Contacts are judged by the sensor from the resulting clearance, not
    /// from rapier's contact pairs, which include speculative contacts
    /// several centimetres before touching.
    pub fn drive(&mut self, velocity: [f64; 2], substeps: u32) -> PhysicsStep {
        for _ in 0..substeps {
            if let Some(body) = self.world.bodies.get_mut(self.agent) {
                body.set_linvel(to_vector(velocity), true);
            }
            self.world.step();
        }
        let (position, velocity) = match self.world.bodies.get(self.agent) {
            Some(body) => (from_vector(body.translation()), from_vector(body.linvel())),
            None => ([f64::NAN; 2], [f64::NAN; 2]),
        };
        PhysicsStep { position, velocity }
    }
}

fn to_vector(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as Real, p[1] as Real)
}

fn from_vector(v: Vector) -> [f64; 2] {
    [f64::from(v.x), f64::from(v.y)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> (Physics, Physics) {
        let walls = [Wall { a: [0.0, 0.0], b: [10.0, 0.0], thickness: 0.1 }];
        (Physics::new(&walls, 0.25, 0.5), Physics::new(&walls, 0.25, 0.5))
    }

    #[test]
    fn a_glide_lands_where_a_rapier_step_lands() {
        let (mut a, mut b) = world();
        for i in 0..500 {
            let f = f64::from(i);
            let start = [1.0 + (f * 0.37) % 8.0, 3.0 + (f * 0.73) % 5.0];
            let velocity = [(f * 0.11) % 4.0 - 2.0, (f * 0.29) % 4.0 - 2.0];
            a.place(start);
            b.place(start);
            assert_eq!(a.glide(velocity, 1), b.drive(velocity, 1), "move {i} from {start:?} at {velocity:?}");
        }
    }

    #[test]
    fn moves_that_could_reach_a_wall_are_not_free() {
        let (p, _) = world();
        // 1 m of clearance: 1.95 m/s for 0.5 s reaches 0.975 m, within the margin of 0.04 m.
        assert!(p.is_free_move(1.0, 1.0, 0.5));
        assert!(!p.is_free_move(1.0, 1.95, 0.5));
        assert!(!p.is_free_move(0.01, 0.0, 0.5));
        // Above rapier's speed cap the solver would clamp the velocity.
        assert!(!p.is_free_move(1e6, 1000.0, 0.5));
    }
}
