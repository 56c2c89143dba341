//! pedirl: a pedestrian navigation simulator that learns walking behaviour
//! from real trajectories with inverse reinforcement learning.
//!
//! The modules are listed in the direction of use: each one uses only the
//! modules listed before it.
//
// Each module's line below is a table of contents; its documentation is the
// `//!` block of its own file. (A `///` here as well would make rustdoc
// resolve that block's links in this scope, rust-lang/rust#134904.)

// Foundations.

// Points, discs, walls, and named routes through gates.
pub mod geometry;

// The 81 speed x heading changes.
pub mod actions;

// Stable seeds and content fingerprints.
pub mod seeds;

// Walked paths, real or simulated; selecting and transforming them.
pub mod trajectory;

// Storage that knows no algorithm: atomic writes, the run-directory lock,
// checkpoints, MCAP trajectory files.
pub mod store;

// SVG charts: line charts, histograms, arenas, heat maps.
pub mod plot;

// rapier2d physics, the agent's senses and the `reset` / `step` interface,
// built from a [`world::WorldSpec`].
pub mod world;

// Tile coding and the hashed linear Q-function.
pub mod qfunction;

// The task.

// A scenario file: the aggregate of the world's, the Q-function's, the
// routes' and the demonstrations' sections.
pub mod scenario;

// Learners, demonstrations and analysis.

// Sarsa(lambda), Soft Q-learning, policies, rollouts, learning curves.
pub mod learners;

// Demonstrations: importing recorded traces, resampling and replaying them
// in a scenario; synthetic reference walks.
pub mod demos;

// Comparing learned and real behaviour: Procrustes shape distances and
// trajectory metrics.
pub mod analysis;

// Inverse RL.

// Inverse RL: prototypes, RBF reward features, feature expectations, loop.
pub mod irl;

// The study.

// The whole study as a library type: the baseline, IRL, the comparison
// rollouts and `summary.json`, and the run directory it leaves.
pub mod study;

// Presentation.

// The study report: figures and a Markdown page.
pub mod report;

// rerun recordings (.rrd) of a study (with the `rerun` feature).
#[cfg(feature = "rerun")]
pub mod view;

// Many studies.

// Sweeps of studies over recordings, settings and seeds, run locally or
// as a Slurm job array, and their aggregate tables and figures.
pub mod sweep;

// Inverse RL on finite MDPs with known answers: grid worlds, exact
// planners, classic IRL algorithms, their experiments and metrics.
pub mod tabular;
