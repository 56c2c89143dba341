//! The rapier2d side of the world: static wall colliders and one dynamic
//! ball driven by a desired velocity.

use rapier2d::prelude::*;

use crate::scenario::Wall;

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
}

impl Physics {
    /// Builds the world: each wall is a static capsule (its segment swept by
    /// half its thickness), the agent a frictionless ball so that it slides
    /// along walls instead of sticking to them.
    pub fn new(walls: &[Wall], agent_radius: f64, substep_dt: f64) -> Self {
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
        Self { world, agent }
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
