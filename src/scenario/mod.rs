//! Scenarios: the walls, start region, goal and parameters of one task.

pub mod geometry;
