//! Learners on the tile-coded Q-function, and the loop that trains them.

pub mod curve;
pub mod policy;
pub mod rollout;
pub mod sarsa;
pub mod session;
pub mod soft_q;
pub mod stop;
mod traces;

pub use curve::{CurveWindow, LearningCurve};
pub use policy::{EpsilonGreedy, Greedy, Policy, Softmax};
pub use rollout::{evaluate, EpisodeRecorder, Evaluation};
pub use sarsa::{SarsaConfig, SarsaLambda, MAX_STEP_SIZE};
pub use soft_q::{Behaviour, Reward, SoftQConfig, SoftQLearning};
pub use stop::{ConvergenceMonitor, ConvergenceRule};

use serde::Serialize;

use crate::qfunction::QFunction;
use crate::world::{Env, Termination};

/// What one training or evaluation episode did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeStats {
    /// Episode index within its run.
    pub episode: u64,
    /// Control steps taken.
    pub steps: u32,
    /// Undiscounted sum of rewards.
    pub total_reward: f64,
    /// Why it ended.
    pub termination: Termination,
    /// Steps that ended touching a wall.
    pub wall_contacts: u32,
    /// Length of the walked path, metres.
    pub path_length: f64,
    /// Name of the scenario route taken, if any.
    pub route: Option<String>,
    /// Exploration rate used (0 for evaluations).
    pub epsilon: f64,
}

impl EpisodeStats {
    /// True when the goal was reached.
    pub fn reached_goal(&self) -> bool {
        self.termination == Termination::Goal
    }
}

/// A learning algorithm that improves a Q-function episode by episode.
pub trait Learner {
    /// Short name, e.g. "sarsa".
    fn name(&self) -> &'static str;

    /// The Q-function learned so far.
    fn q_function(&self) -> &QFunction;

    /// Runs and learns from episode `episode` of `total`; `seed` is the
    /// episode's own seed (see [`crate::seeds::episode_seed`]).
    fn run_episode(&mut self, env: &mut Env, episode: u64, total: u64, seed: u64) -> EpisodeStats;
}

/// Trains `learner` for episodes `first..total` with master seed `seed`,
/// calling `observe` after each episode. Every episode draws from its own
/// seed, so a run resumed at episode `first` continues exactly as an
/// uninterrupted one would.
pub fn train<L: Learner + ?Sized>(
    learner: &mut L,
    env: &mut Env,
    first: u64,
    total: u64,
    seed: u64,
    mut observe: impl FnMut(&L, &EpisodeStats),
) {
    train_until(learner, env, first, total, seed, |learner, stats| {
        observe(learner, stats);
        false
    });
}

/// [`train`] that ends early once `stop` returns true after an episode
/// (for example a [`ConvergenceMonitor`]). Returns the episodes run.
pub fn train_until<L: Learner + ?Sized>(
    learner: &mut L,
    env: &mut Env,
    first: u64,
    total: u64,
    seed: u64,
    mut stop: impl FnMut(&L, &EpisodeStats) -> bool,
) -> u64 {
    for episode in first..total {
        let episode_seed = crate::seeds::episode_seed(seed, episode);
        let stats = learner.run_episode(env, episode, total, episode_seed);
        if stop(learner, &stats) {
            return episode + 1 - first;
        }
    }
    total.saturating_sub(first)
}
