//! One IRL iteration, without files: solve the forward problem for the
//! current reward, estimate the policy's feature expectations from fresh
//! rollouts, record what was measured, and step the reward weights along
//! `f_demo - f_pi`.

use super::config::IrlParams;
use super::demonstrations::Demonstrations;
use super::expectations::{estimate_policy, EpisodeWorld};
use super::features::{LinearReward, RewardFeatures, RewardWeights};
use super::likelihood::log_likelihood;
use super::model::IrlModel;
use super::records::{clear_step_share, speed_agreement, walk_score, IterationRecord};
use super::run::IrlRunError;
use super::solver::ForwardSolver;
use crate::analysis::shape::NearestShape;
use crate::analysis::speeds::SpeedReference;
use crate::qfunction::QFunction;
use crate::seeds::{episode_seed, mix64};
use crate::world::{AgentState, Env};

/// Salts of the seed streams of one iteration.
const TRAIN_STREAM: u64 = 0x7a1_0001;
const ROLLOUT_STREAM: u64 = 0x7a1_0002;
const HELD_OUT_ROLLOUT_STREAM: u64 = 0x7a1_0003;

/// What stays fixed over the iterations of a run.
pub struct IrlProblem<'a> {
    /// The scenario's world, starting where the run's episodes start.
    pub world: &'a EpisodeWorld,
    /// The checked settings.
    pub params: &'a IrlParams,
    /// Features and f_demo.
    pub model: &'a IrlModel,
    /// The demonstrations fitted (their actions give the fit's likelihood).
    pub fitted: &'a Demonstrations,
    /// The held-out demonstrations (empty without a hold-out).
    pub held_out: &'a Demonstrations,
    /// The held-out demonstrations' paths, to rate the rollouts' shape
    /// against (`None` without a hold-out or without known paths).
    pub held_out_shape: Option<&'a NearestShape>,
    /// The held-out demonstrations' speeds, to rate the rollouts' speeds
    /// against (`None` without a hold-out or without known paths).
    pub held_out_speeds: Option<&'a SpeedReference>,
    /// Where the rollouts rated against the held-out demonstrations start
    /// (`irl.walk_score_held_out_starts`: their own starts); `None`: f_pi's
    /// rollouts, from [`Self::world`]'s starts, are rated.
    pub held_out_world: Option<&'a EpisodeWorld>,
}

impl IrlProblem<'_> {
    /// Iteration `i` from the reward weights `theta`, whose forward solve
    /// starts from `start` in `env`: returns its record (with the `theta` it
    /// used), the learned Q-function and whether the next step starts from
    /// these weights, and steps `theta` to the next iteration's weights
    /// (through `control` with an adaptive step).
    pub fn iterate(
        &self,
        i: u32,
        solver: &dyn ForwardSolver,
        env: &mut Env,
        start: QFunction,
        theta: &mut RewardWeights,
        control: &mut StepControl,
    ) -> Result<Iteration, IrlRunError> {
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
            self.world,
            &learned,
            params.temperature(),
            &self.model.features,
            params.gamma(),
            params.rollouts,
            rollout_seed,
        );
        let f_pi = &estimate.expectations;
        let f_demo = &self.model.f_demo;
        let fit_log_likelihood = log_likelihood(&learned, params.temperature(), self.fitted).map(|l| l.per_step);
        let decays = weight_decays(params, &self.model.features);
        let gradient = penalised_gradient(&f_demo.mean, &f_pi.mean, &theta.0, &decays);
        let base_lr = params.learning_rate_at(i);
        let step = if params.adaptive_step {
            control.step(theta, &gradient, fit_log_likelihood, base_lr)
        } else {
            NextStep { theta: step_along(theta, &gradient, base_lr), rate: base_lr, accepted: true }
        };
        let (next, lr, accepted) = (step.theta, step.rate, step.accepted);
        let route = self.model.demonstrated_route.as_deref();
        // Rated against the held-out walks: f_pi's rollouts, or as many
        // again from the held-out walks' own starts.
        let from_held_out_starts = self.held_out_world.map(|world| {
            let seed = mix64(episode_seed(params.seed, u64::from(i)) ^ HELD_OUT_ROLLOUT_STREAM);
            let features = &self.model.features;
            estimate_policy(world, &learned, params.temperature(), features, params.gamma(), params.rollouts, seed)
        });
        let rated = from_held_out_starts.as_ref().unwrap_or(&estimate);
        let holdout_speed_ks =
            self.held_out_speeds.and_then(|speeds| speeds.ks(rated.arrived_paths.iter().map(Vec::as_slice)));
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
            fit_log_likelihood,
            holdout_log_likelihood: log_likelihood(&learned, params.temperature(), self.held_out).map(|l| l.per_step),
            holdout_walk_score: self.held_out.mean_path_length().map(|demonstrated| {
                let evaluation = &rated.evaluation;
                let arrival = route.map_or(evaluation.success_rate, |r| evaluation.route_goal_share(r));
                let walls = if params.walk_score_walls {
                    clear_step_share(evaluation.mean_wall_contacts, evaluation.mean_steps)
                } else {
                    1.0
                };
                let speed = if params.walk_score_speed { speed_agreement(holdout_speed_ks) } else { 1.0 };
                walk_score(arrival, evaluation.mean_success_path_length, demonstrated) * walls * speed
            }),
            holdout_procrustes: self
                .held_out_shape
                .and_then(|shape| shape.mean_nearest(rated.arrived_paths.iter().map(Vec::as_slice))),
            holdout_speed_ks,
        };
        *theta = next;
        if !theta.all_finite() {
            return Err(IrlRunError::Diverged {
                iteration: i,
                quantity: "the reward weights theta",
                hint: "try a smaller learning rate (--lr) or a larger sigma",
            });
        }
        Ok(Iteration { record, learned, accepted, stuck: estimate.stuck })
    }
}

/// What one IRL iteration produced.
pub struct Iteration {
    /// Its record.
    pub record: IterationRecord,
    /// The Q-function learned for its weights.
    pub learned: QFunction,
    /// Whether its weights were accepted: the next step starts from them,
    /// so the next forward solve should start from `learned`. A rejected
    /// step goes back to the last accepted weights, and its Q-function,
    /// trained for weights that are given up, is no warm start for them.
    pub accepted: bool,
    /// Where its rollouts that did not reach the goal stood at the end.
    pub stuck: Vec<AgentState>,
}

/// The weights of the next iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct NextStep {
    /// The weights.
    pub theta: RewardWeights,
    /// The learning rate that led to them.
    pub rate: f64,
    /// Whether the step was taken from the current weights (they were
    /// accepted) rather than from the last accepted ones.
    pub accepted: bool,
}

/// The L2 penalty of each reward weight: `weight_decay`, and the wall
/// and action features' own `wall_weight_decay` and `action_weight_decay`
/// where one is set.
fn weight_decays(params: &IrlParams, features: &RewardFeatures) -> Vec<f64> {
    let mut decays = vec![params.weight_decay; features.len()];
    if let Some(decay) = params.wall_weight_decay {
        for wall in [features.wall_index(), features.contact_index()].into_iter().flatten() {
            decays[wall] = decay;
        }
    }
    if let Some(decay) = params.action_weight_decay {
        decays[features.action_indices()].fill(decay);
    }
    decays
}

/// The step direction `f_demo - f_pi - decay * theta`, weight by weight.
fn penalised_gradient(f_demo: &[f64], f_pi: &[f64], theta: &[f64], decays: &[f64]) -> Vec<f64> {
    f_demo.iter().zip(f_pi).zip(theta).zip(decays).map(|(((d, p), t), decay)| d - p - decay * t).collect()
}

/// `theta + lr * gradient`.
fn step_along(theta: &RewardWeights, gradient: &[f64], lr: f64) -> RewardWeights {
    RewardWeights(theta.0.iter().zip(gradient).map(|(t, g)| t + lr * g).collect())
}

/// Factor the step shrinks by after a step that lowered the fit's
/// log-likelihood.
const BACKTRACK: f64 = 0.5;
/// Factor it grows by (up to the scheduled rate) after a step that raised it.
const GROWTH: f64 = 1.25;

/// Step-size control on the objective IRL maximises, the log-likelihood of
/// the fitted demonstrations' actions ("bold driver"): a step that raised
/// it is kept and the next one may be a little longer; a step that lowered
/// it is taken back, and the gradient of the last good weights is followed
/// again with half the step. Plain gradient ascent with a decaying rate
/// overshoots: measured on the maze, the log-likelihood rose for three
/// iterations and then fell ten times below uniform choice.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepControl {
    /// Multiplier of the scheduled learning rate, in (0, 1].
    pub scale: f64,
    /// The last weights whose step raised the log-likelihood, with their
    /// gradient and log-likelihood.
    pub accepted: Option<AcceptedStep>,
}

/// Reward weights a step was accepted at.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AcceptedStep {
    /// The weights.
    pub theta: Vec<f64>,
    /// `f_demo - f_pi` at them.
    pub gradient: Vec<f64>,
    /// The fit's log-likelihood per step at them.
    pub log_likelihood: f64,
}

impl Default for StepControl {
    fn default() -> Self {
        Self { scale: 1.0, accepted: None }
    }
}

impl StepControl {
    /// The next weights after `theta` (whose gradient is `gradient` and
    /// whose policy explains the fitted demonstrations with
    /// `log_likelihood`), at scheduled rate `lr`.
    pub fn step(&mut self, theta: &RewardWeights, gradient: &[f64], log_likelihood: Option<f64>, lr: f64) -> NextStep {
        let Some(ll) = log_likelihood else {
            return NextStep { theta: step_along(theta, gradient, lr), rate: lr, accepted: true };
        };
        let improved = self.accepted.as_ref().is_none_or(|a| ll >= a.log_likelihood);
        if improved {
            if self.accepted.is_some() {
                self.scale = (self.scale * GROWTH).min(1.0);
            }
            self.accepted =
                Some(AcceptedStep { theta: theta.0.clone(), gradient: gradient.to_vec(), log_likelihood: ll });
        } else {
            self.scale *= BACKTRACK;
        }
        let rate = lr * self.scale;
        let theta = match &self.accepted {
            Some(a) => step_along(&RewardWeights(a.theta.clone()), &a.gradient, rate),
            None => step_along(theta, gradient, rate),
        };
        NextStep { theta, rate, accepted: improved }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_weight_has_its_own_decay_when_one_is_set() {
        use crate::irl::config::IrlConfig;
        use crate::irl::prototypes::{Prototypes, StateNormaliser};
        let normaliser = StateNormaliser { mean: vec![0.0; 4], scale: vec![1.0; 4] };
        let prototypes = Prototypes { normaliser, centres: vec![vec![0.0; 4], vec![1.0; 4]] };
        // Two RBFs, the bias, the wall feature.
        let features = RewardFeatures::new(prototypes, Some(1.0), true).with_wall_feature(Some(0.2));
        let params = |wall_weight_decay| {
            IrlConfig { weight_decay: 0.5, wall_weight_decay, ..IrlConfig::fast() }.check().expect("valid")
        };
        assert_eq!(weight_decays(&params(None), &features), vec![0.5; 4]);
        assert_eq!(weight_decays(&params(Some(0.0)), &features), vec![0.5, 0.5, 0.5, 0.0]);
        // The contact feature decays as the wall feature does.
        let contact = features.clone().with_contact_feature(true);
        assert_eq!(weight_decays(&params(Some(0.0)), &contact), vec![0.5, 0.5, 0.5, 0.0, 0.0]);
        // No wall feature: the setting has nothing to act on.
        let plain = RewardFeatures::new(features.prototypes.clone(), Some(1.0), true);
        assert_eq!(weight_decays(&params(Some(0.0)), &plain), vec![0.5; 3]);
        let gradient = penalised_gradient(&[1.0, 1.0, 1.0, 0.0], &[0.5; 4], &[2.0; 4], &[0.5, 0.5, 0.5, 0.0]);
        assert_eq!(gradient, vec![-0.5, -0.5, -0.5, -0.5]);
    }

    #[test]
    fn the_action_weights_have_their_own_decay_when_one_is_set() {
        use crate::irl::config::IrlConfig;
        use crate::irl::features::ACTION_FEATURES;
        use crate::irl::prototypes::{Prototypes, StateNormaliser};
        let normaliser = StateNormaliser { mean: vec![0.0; 4], scale: vec![1.0; 4] };
        let prototypes = Prototypes { normaliser, centres: vec![vec![0.0; 4], vec![1.0; 4]] };
        // Two RBFs, the bias, the goal, the action features, the wall feature.
        let features = RewardFeatures::new(prototypes, Some(1.0), true)
            .with_goal_feature(true)
            .with_action_features(true)
            .with_wall_feature(Some(0.2));
        assert_eq!(features.action_indices(), 4..4 + ACTION_FEATURES);
        let params = |action_weight_decay| {
            IrlConfig { weight_decay: 0.5, wall_weight_decay: Some(0.0), action_weight_decay, ..IrlConfig::fast() }
                .check()
                .expect("valid")
        };
        let mut expected = vec![0.5; 4 + ACTION_FEATURES];
        expected.push(0.0);
        assert_eq!(weight_decays(&params(None), &features), expected, "None: the shared decay");
        expected[4..4 + ACTION_FEATURES].fill(0.1);
        assert_eq!(weight_decays(&params(Some(0.1)), &features), expected);
        // No action features: the setting has nothing to act on.
        let plain = RewardFeatures::new(features.prototypes.clone(), Some(1.0), true);
        assert!(plain.action_indices().is_empty());
        assert_eq!(weight_decays(&params(Some(0.0)), &plain), vec![0.5; 3]);
    }

    #[test]
    fn a_step_that_lowers_the_likelihood_is_taken_back_with_half_the_rate() {
        let mut control = StepControl::default();
        let first = control.step(&RewardWeights(vec![0.0]), &[1.0], Some(-4.0), 1.0);
        assert_eq!(first, NextStep { theta: RewardWeights(vec![1.0]), rate: 1.0, accepted: true });
        // Worse at theta = 1: back to theta = 0's gradient, half the step.
        let second = control.step(&first.theta, &[5.0], Some(-6.0), 1.0);
        assert_eq!(second, NextStep { theta: RewardWeights(vec![0.5]), rate: 0.5, accepted: false });
        // Better at 0.5: accepted, the step grows again.
        let third = control.step(&RewardWeights(vec![0.5]), &[2.0], Some(-3.0), 1.0);
        assert_eq!(third, NextStep { theta: RewardWeights(vec![0.5 + 0.625 * 2.0]), rate: 0.625, accepted: true });
    }

    #[test]
    fn without_a_likelihood_it_is_plain_gradient_ascent() {
        let mut control = StepControl::default();
        let next = control.step(&RewardWeights(vec![1.0, 2.0]), &[1.0, -1.0], None, 0.5);
        assert_eq!(next, NextStep { theta: RewardWeights(vec![1.5, 1.5]), rate: 0.5, accepted: true });
    }
}
