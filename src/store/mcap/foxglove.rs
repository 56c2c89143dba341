//! The Foxglove side of a trajectory file: the agent's poses
//! (`foxglove.PoseInFrame`) and the static scene (`foxglove.SceneUpdate`)
//! in Foxglove's published JSON schemas. The reader ignores both.

use serde::Serialize;

use super::{Scene, NS_PER_S};
use crate::trajectory::TrajectorySample;

/// Frame all Foxglove messages are expressed in.
pub(super) const WORLD_FRAME: &str = "world";
/// Walls are 2D; Foxglove needs a height to draw them as boxes.
pub(super) const WALL_HEIGHT_M: f64 = 1.0;
/// The goal is a flat disc; drawn as a thin cylinder on the floor.
pub(super) const GOAL_HEIGHT_M: f64 = 0.02;
pub(super) const WALL_COLOR: Color = Color { r: 0.55, g: 0.55, b: 0.6, a: 1.0 };
pub(super) const GOAL_COLOR: Color = Color { r: 0.2, g: 0.8, b: 0.3, a: 0.5 };
pub(super) const SCENE_ENTITY_ID: &str = "scene";
#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / NS_PER_S,
            // The remainder is below 10^9 and so fits in u32.
            nsec: (ns % NS_PER_S) as u32,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Duration {
    sec: i64,
    nsec: u32,
}

/// Foxglove's "forever" lifetime.
pub(super) const FOREVER: Duration = Duration { sec: 0, nsec: 0 };

#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(super) struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quaternion {
    const IDENTITY: Self = Self { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// Rotation by `yaw` radians about +z.
    fn from_yaw(yaw: f64) -> Self {
        let half = yaw / 2.0;
        Self { x: 0.0, y: 0.0, z: half.sin(), w: half.cos() }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Pose {
    position: Vector3,
    orientation: Quaternion,
}

#[derive(Debug, Serialize)]
pub(super) struct PoseInFrame {
    timestamp: Time,
    frame_id: &'static str,
    pose: Pose,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(super) struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(Debug, Serialize)]
pub(super) struct CubePrimitive {
    pose: Pose,
    size: Vector3,
    color: Color,
}

#[derive(Debug, Serialize)]
pub(super) struct CylinderPrimitive {
    pose: Pose,
    size: Vector3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(Debug, Serialize)]
pub(super) struct KeyValuePair {
    key: &'static str,
    value: String,
}

/// Primitive kinds pedirl never draws are still required by the schema;
/// they serialise as empty arrays.
type Unused = &'static [()];

#[derive(Debug, Serialize)]
pub(super) struct SceneEntity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Duration,
    frame_locked: bool,
    metadata: Vec<KeyValuePair>,
    arrows: Unused,
    cubes: Vec<CubePrimitive>,
    spheres: Unused,
    cylinders: Vec<CylinderPrimitive>,
    lines: Unused,
    triangles: Unused,
    texts: Unused,
    models: Unused,
}

#[derive(Debug, Serialize)]
pub(super) struct SceneUpdate {
    deletions: Unused,
    entities: Vec<SceneEntity>,
}

/// The agent's pose: position on the floor, facing its heading or, failing
/// that, its direction of motion.
pub(super) fn pose_in_frame(s: &TrajectorySample, log_time: u64) -> PoseInFrame {
    let yaw = s.heading.or_else(|| s.velocity.filter(|v| v[0] != 0.0 || v[1] != 0.0).map(|v| v[1].atan2(v[0])));
    PoseInFrame {
        timestamp: Time::from_ns(log_time),
        frame_id: WORLD_FRAME,
        pose: Pose {
            position: Vector3 { x: s.position[0], y: s.position[1], z: 0.0 },
            orientation: yaw.map_or(Quaternion::IDENTITY, Quaternion::from_yaw),
        },
    }
}

pub(super) fn scene_update(scene: &Scene) -> SceneUpdate {
    let cubes = scene
        .walls
        .iter()
        .map(|wall| {
            let (dx, dy) = (wall.b[0] - wall.a[0], wall.b[1] - wall.a[1]);
            CubePrimitive {
                pose: Pose {
                    position: Vector3 {
                        x: (wall.a[0] + wall.b[0]) / 2.0,
                        y: (wall.a[1] + wall.b[1]) / 2.0,
                        z: WALL_HEIGHT_M / 2.0,
                    },
                    orientation: Quaternion::from_yaw(dy.atan2(dx)),
                },
                // The wall is a capsule; the box covers its rounded ends too.
                size: Vector3 { x: wall.length() + wall.thickness, y: wall.thickness, z: WALL_HEIGHT_M },
                color: WALL_COLOR,
            }
        })
        .collect();
    let cylinders = scene
        .goal
        .map(|goal| CylinderPrimitive {
            pose: Pose {
                position: Vector3 { x: goal.center[0], y: goal.center[1], z: GOAL_HEIGHT_M / 2.0 },
                orientation: Quaternion::IDENTITY,
            },
            size: Vector3 { x: 2.0 * goal.radius, y: 2.0 * goal.radius, z: GOAL_HEIGHT_M },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: GOAL_COLOR,
        })
        .into_iter()
        .collect();
    SceneUpdate {
        deletions: &[],
        entities: vec![SceneEntity {
            timestamp: Time::from_ns(0),
            frame_id: WORLD_FRAME,
            id: SCENE_ENTITY_ID,
            lifetime: FOREVER,
            frame_locked: false,
            metadata: vec![KeyValuePair { key: "agent_radius", value: scene.agent_radius.to_string() }],
            arrows: &[],
            cubes,
            spheres: &[],
            cylinders,
            lines: &[],
            triangles: &[],
            texts: &[],
            models: &[],
        }],
    }
}

// ---------------------------------------------------------------------------
// Reading

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::TrajectorySample;

    #[test]
    fn yaw_quaternion() {
        let q = Quaternion::from_yaw(std::f64::consts::FRAC_PI_2);
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert!((q.w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert_eq!(Quaternion::from_yaw(0.0), Quaternion::IDENTITY);
    }

    #[test]
    fn pose_falls_back_to_velocity_then_identity() {
        let mut s = TrajectorySample::at(0.0, [1.0, 2.0]);
        assert_eq!(pose_in_frame(&s, 0).pose.orientation, Quaternion::IDENTITY);
        s.velocity = Some([0.0, 0.0]);
        assert_eq!(pose_in_frame(&s, 0).pose.orientation, Quaternion::IDENTITY);
        s.velocity = Some([0.0, 2.0]);
        let q = pose_in_frame(&s, 0).pose.orientation;
        assert_eq!(q, Quaternion::from_yaw(std::f64::consts::FRAC_PI_2));
        s.heading = Some(1.0);
        assert_eq!(pose_in_frame(&s, 0).pose.orientation, Quaternion::from_yaw(1.0));
    }

    #[test]
    fn time_splits_into_seconds_and_nanoseconds() {
        let t = Time::from_ns(3 * NS_PER_S + 25);
        assert_eq!((t.sec, t.nsec), (3, 25));
    }
}
