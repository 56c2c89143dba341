//! pedirl: a pedestrian navigation simulator that learns walking behaviour
//! from real trajectories with inverse reinforcement learning.
//!
//! The modules follow the pipeline:
//!
//! 1. [`scenario`]: walls, start, goal and parameters, read from TOML;
//! 2. [`world`]: rapier2d physics, the agent's senses, `reset` / `step`;
//! 3. [`actions`]: the 81 speed x heading changes;
//! 4. [`qfunction`]: tile coding and the hashed linear Q-function;
//! 5. [`learners`]: Sarsa(lambda), policies, rollouts, learning curves;
//! 6. [`trajectory`]: walked paths, real or simulated;
//! 7. [`output`]: files a run writes (atomic writes, MCAP, summaries).

pub mod actions;
pub mod learners;
pub mod output;
pub mod qfunction;
pub mod scenario;
pub mod trajectory;
pub mod world;
