//! pedirl: a pedestrian navigation simulator that learns walking behaviour
//! from real trajectories with inverse reinforcement learning.
//!
//! The modules follow the pipeline, in this order.

/// Walls, start, goal and parameters of a task, read from TOML.
pub mod scenario;

/// rapier2d physics, the agent's senses and the `reset` / `step` interface.
pub mod world;

/// The 81 speed x heading changes.
pub mod actions;

/// Tile coding and the hashed linear Q-function.
pub mod qfunction;

/// Sarsa(lambda), Soft Q-learning, policies, rollouts, learning curves.
pub mod learners;

/// Inverse RL: prototypes, RBF reward features, feature expectations, loop.
pub mod irl;

/// Walked paths, real or simulated.
pub mod trajectory;

/// Demonstrations: importing recorded traces, selecting, resampling and
/// replaying them in a scenario; synthetic reference walks.
pub mod demos;

/// Files a run writes: atomic writes, MCAP trajectories, SVG figures.
pub mod output;

/// Comparing learned and real behaviour: Procrustes shape distances and
/// trajectory metrics.
pub mod analysis;

/// Inverse RL on finite MDPs with known answers: grid worlds, exact
/// planners, classic IRL algorithms, their experiments and metrics.
pub mod tabular;
