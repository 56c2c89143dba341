//! The forward problem of IRL: a policy that is (soft-)optimal for the
//! current reward. [`ForwardSolver`] is the seam; [`SoftQSolver`] is the
//! pipeline's solver, Soft Q-learning in the simulator.

use super::features::LinearReward;
use crate::geometry::Route;
use crate::learners::{train_until, ConvergenceMonitor, ConvergenceRule, SoftQConfig, SoftQLearning};
use crate::qfunction::QFunction;
use crate::world::Env;

/// What one forward solve produced.
#[derive(Debug, Clone)]
pub struct ForwardSolution {
    /// The learned Q-function.
    pub q: QFunction,
    /// Episodes run (fewer than the budget when a stop rule ended it).
    pub episodes: u64,
    /// Environment steps run.
    pub steps: u64,
}

/// Learns a policy for a reward: one inner step of IRL.
pub trait ForwardSolver {
    /// Learns from `start` for `reward` with at most `episodes` episodes in
    /// `env`, episode seeds derived from `seed`.
    fn solve(
        &self,
        env: &mut Env,
        start: QFunction,
        reward: &LinearReward<'_>,
        episodes: u64,
        seed: u64,
    ) -> ForwardSolution;
}

/// Soft Q-learning (the soft-max Bellman backup of maximum causal entropy)
/// in the simulator, optionally ended by a stop rule once its learning
/// curve is flat.
#[derive(Debug, Clone)]
pub struct SoftQSolver {
    /// Learner settings.
    pub config: SoftQConfig,
    /// Stop rule (`None`: the whole budget).
    pub early_stop: Option<ConvergenceRule>,
    /// Routes the learner's episode statistics classify.
    pub routes: Vec<Route>,
}

impl ForwardSolver for SoftQSolver {
    fn solve(
        &self,
        env: &mut Env,
        start: QFunction,
        reward: &LinearReward<'_>,
        episodes: u64,
        seed: u64,
    ) -> ForwardSolution {
        let mut learner = SoftQLearning::new(self.config.clone(), start, reward, self.routes.clone());
        let mut steps = 0u64;
        let mut monitor = self.early_stop.clone().map(ConvergenceMonitor::new);
        let episodes = train_until(&mut learner, env, 0, episodes, seed, |_, s| {
            steps += u64::from(s.steps);
            monitor.as_mut().is_some_and(|m| m.observe(s))
        });
        ForwardSolution { q: learner.into_q_function(), episodes, steps }
    }
}
