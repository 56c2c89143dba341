//! pedirl: a pedestrian navigation simulator that learns walking behaviour
//! from real trajectories with inverse reinforcement learning.

pub mod output;
pub mod scenario;
pub mod trajectory;
