//! pedirl: a pedestrian navigation simulator that learns walking behaviour
//! from real trajectories with inverse reinforcement learning.

pub mod demos;
pub mod scenario;
pub mod trajectory;
