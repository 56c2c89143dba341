//! One IRL iteration, without files: solve the forward problem for the
//! current reward, estimate the policy's feature expectations from fresh
//! rollouts, record what was measured, and step the reward weights along
//! `f_demo - f_pi`.

use super::config::IrlParams;
use super::expectations::estimate_policy;
use super::features::{LinearReward, RewardWeights};
use super::model::IrlModel;
use super::records::IterationRecord;
use super::run::IrlRunError;
use super::solver::ForwardSolver;
use crate::qfunction::QFunction;
use crate::scenario::Scenario;
use crate::seeds::{episode_seed, mix64};
use crate::world::Env;

/// Salts of the seed streams of one iteration.
const TRAIN_STREAM: u64 = 0x7a1_0001;
const ROLLOUT_STREAM: u64 = 0x7a1_0002;

/// What stays fixed over the iterations of a run.
pub struct IrlProblem<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// The checked settings.
    pub params: &'a IrlParams,
    /// Features and f_demo.
    pub model: &'a IrlModel,
}

impl IrlProblem<'_> {
    /// Iteration `i` from the reward weights `theta`, whose forward solve
    /// starts from `start` in `env`: returns its record (with the `theta` it
    /// used) and the learned Q-function, and steps `theta` to the next
    /// iteration's weights.
    pub fn iterate(
        &self,
        i: u32,
        solver: &dyn ForwardSolver,
        env: &mut Env,
        start: QFunction,
        theta: &mut RewardWeights,
    ) -> Result<(IterationRecord, QFunction), IrlRunError> {
        let started = std::time::Instant::now();
        let params = self.params;
        let reward = LinearReward { features: &self.model.features, weights: theta };
        let train_seed = mix64(episode_seed(params.seed, u64::from(i)) ^ TRAIN_STREAM);
        let solution = solver.solve(env, start, &reward, params.episodes_at(i), train_seed);
        let learned = solution.q;
        if !learned.table().all_finite() {
            return Err(IrlRunError::Diverged {
                iteration: i,
                quantity: "the Q-function",
                hint: "try a smaller learning rate (--lr) or a larger sigma; large reward weights make Q explode",
            });
        }
        let rollout_seed = mix64(episode_seed(params.seed, u64::from(i)) ^ ROLLOUT_STREAM);
        let estimate = estimate_policy(
            self.scenario,
            &learned,
            params.temperature(),
            &self.model.features,
            params.gamma(),
            params.rollouts,
            rollout_seed,
        );
        let f_pi = &estimate.expectations;
        let f_demo = &self.model.f_demo;
        let lr = params.learning_rate_at(i);
        let route = self.model.demonstrated_route.as_deref();
        let record = IterationRecord {
            iteration: i,
            learning_rate: lr,
            episodes: solution.episodes,
            train_steps: solution.steps,
            gradient_norm: f_demo.distance(f_pi),
            f_pi_std_error_norm: f_pi.std_error_norm(),
            success_rate: estimate.evaluation.success_rate,
            route_share: route.map_or(0.0, |r| estimate.evaluation.route_goal_share(r)),
            mean_wall_contacts: estimate.evaluation.mean_wall_contacts,
            mean_path_length: estimate.evaluation.mean_success_path_length,
            theta_norm: theta.0.iter().map(|t| t * t).sum::<f64>().sqrt(),
            wall_time_s: started.elapsed().as_secs_f64(),
            theta: theta.0.clone(),
            f_pi: f_pi.mean.clone(),
        };
        for ((t, d), p) in theta.0.iter_mut().zip(&f_demo.mean).zip(&f_pi.mean) {
            *t += lr * (d - p);
        }
        if !theta.all_finite() {
            return Err(IrlRunError::Diverged {
                iteration: i,
                quantity: "the reward weights theta",
                hint: "try a smaller learning rate (--lr) or a larger sigma",
            });
        }
        Ok((record, learned))
    }
}
