//! Soft Q-learning: the soft-max Bellman backup of maximum causal entropy,
//! `Q(s,a) += alpha [R(s) + gamma V(s') - Q(s,a)]` with the soft value
//! `V(s') = T log sum_a' exp(Q(s',a') / T)`, on the tile-coded Q-function.
//! Its policy is `pi(a|s) ~ exp(Q(s,a) / T)` ([`super::Softmax`]).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::policy::{random_action, Policy, Softmax};
use super::rollout::EpisodeRecorder;
use super::traces::Traces;
use super::{EpisodeStats, Learner};
use crate::qfunction::{ActionValues, QFunction};
use crate::scenario::routes::Route;
use crate::world::{Env, StateVector, Termination};

/// A reward that depends on the state only (IRL's `R_theta(s)`).
pub trait StateReward: Sync {
    /// Reward for being in `state` (paid for the step taken from it).
    fn reward(&self, state: &StateVector) -> f64;
}

/// Which policy generates the experience Soft Q-learning learns from (it
/// is off-policy, so any behaviour with full support converges).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Behaviour {
    /// Uniformly random actions, as in the reference study's Algorithm 2.
    Uniform,
    /// The current soft policy itself.
    Soft,
    /// The soft policy, replaced by a uniform action with probability
    /// `epsilon`.
    Mixture {
        /// Probability of a uniform action.
        epsilon: f64,
    },
}

/// Soft Q-learning settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoftQConfig {
    /// Discount per control step.
    pub gamma: f64,
    /// Total step size shared by the tilings (0.15 / tilings per weight).
    pub alpha: f64,
    /// Temperature T of the soft-max (1 = maximum causal entropy).
    pub temperature: f64,
    /// Reward paid on the step that reaches the goal, on top of R(s).
    pub goal_bonus: f64,
    /// Treat the goal as an absorbing state that keeps the soft value of
    /// acting uniformly forever, `T ln 81 / (1 - gamma)`, instead of 0.
    /// Without it, every step outside the goal earns the policy's entropy
    /// (`T ln 81` at most, 4.4 at T = 1) and reaching the goal forfeits
    /// it, so a maximum-entropy agent learns to avoid the goal.
    pub absorbing_goal: bool,
    /// Behaviour policy.
    pub behaviour: Behaviour,
    /// Trace decay lambda of Soft Q(lambda): 0 is the one-step soft
    /// backup of the reference study; larger values carry each TD error
    /// back along the recent path, as Sarsa(lambda) does. Traces are cut
    /// after a uniformly random (exploratory) action of the mixture
    /// behaviour, as in Watkins's Q(lambda), so that only on-policy
    /// stretches share credit.
    pub lambda: f64,
    /// Traces below this value are dropped.
    pub trace_min: f64,
}

impl Default for SoftQConfig {
    fn default() -> Self {
        Self {
            gamma: 0.9,
            alpha: 0.15,
            temperature: 1.0,
            goal_bonus: 0.0,
            absorbing_goal: true,
            behaviour: Behaviour::Mixture { epsilon: 0.2 },
            lambda: 0.9,
            trace_min: 0.01,
        }
    }
}

impl SoftQConfig {
    /// Checks the settings; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..1.0).contains(&self.gamma) {
            return Err(format!("soft_q.gamma must lie in [0, 1), got {}", self.gamma));
        }
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return Err(format!("soft_q.alpha must be positive, got {}", self.alpha));
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(format!("soft_q.temperature must be positive, got {}", self.temperature));
        }
        if !self.goal_bonus.is_finite() {
            return Err("soft_q.goal_bonus must be finite".into());
        }
        if !(0.0..1.0).contains(&self.lambda) {
            return Err(format!("soft_q.lambda must lie in [0, 1), got {}", self.lambda));
        }
        if !(self.trace_min > 0.0 && self.trace_min < 1.0) {
            return Err(format!("soft_q.trace_min must lie in (0, 1), got {}", self.trace_min));
        }
        if let Behaviour::Mixture { epsilon } = self.behaviour {
            if !(0.0..=1.0).contains(&epsilon) {
                return Err(format!("soft_q.behaviour.epsilon must lie in [0, 1], got {epsilon}"));
            }
        }
        Ok(())
    }

    /// The soft backup these settings define.
    pub fn backup(&self) -> SoftBackup {
        SoftBackup { gamma: self.gamma, temperature: self.temperature }
    }

    /// Value of reaching the goal beyond R(s): the bonus plus, for an
    /// absorbing goal, the discounted soft value of staying there.
    pub fn goal_value(&self) -> f64 {
        let absorbing = if self.absorbing_goal {
            self.gamma * self.temperature * (crate::actions::NUM_ACTIONS as f64).ln() / (1.0 - self.gamma)
        } else {
            0.0
        };
        self.goal_bonus + absorbing
    }
}

/// The soft Bellman backup, separated from the environment loop so that
/// it can be checked against exact soft value iteration on small MDPs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftBackup {
    /// Discount.
    pub gamma: f64,
    /// Temperature.
    pub temperature: f64,
}

impl SoftBackup {
    /// `T log sum exp(q / T)`, computed stably (shifted by the maximum).
    pub fn soft_value(&self, q: &[f32]) -> f64 {
        log_sum_exp(q, self.temperature)
    }

    /// The TD target `r + gamma V(s')`, or `r` at a terminal state.
    pub fn target(&self, reward: f64, next: Option<&[f32]>) -> f64 {
        match next {
            Some(q) => reward + self.gamma * self.soft_value(q),
            None => reward,
        }
    }
}

/// `T log sum_i exp(x_i / T)`, stable for any magnitudes (NaN only if an
/// input is NaN).
pub fn log_sum_exp(x: &[f32], temperature: f64) -> f64 {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if !max.is_finite() {
        return f64::from(max);
    }
    let t = temperature as f32;
    let sum: f32 = x.iter().map(|&v| ((v - max) / t).exp()).sum();
    f64::from(max) + temperature * f64::from(sum.ln())
}

/// The Soft Q-learning learner for a given reward.
pub struct SoftQLearning<'r> {
    config: SoftQConfig,
    q: QFunction,
    reward: &'r dyn StateReward,
    routes: Vec<Route>,
    tiles: Vec<u32>,
    next_tiles: Vec<u32>,
    recorder: EpisodeRecorder,
    traces: Traces,
}

impl<'r> SoftQLearning<'r> {
    /// A learner starting from `q` (zero, or the previous IRL iteration's).
    pub fn new(config: SoftQConfig, q: QFunction, reward: &'r dyn StateReward, routes: Vec<Route>) -> Self {
        let tilings = q.coder().tilings();
        let traces = Traces::new(q.table().rows(), (config.gamma * config.lambda) as f32, config.trace_min as f32);
        Self {
            config,
            q,
            reward,
            routes,
            tiles: Vec::with_capacity(tilings),
            next_tiles: Vec::with_capacity(tilings),
            recorder: EpisodeRecorder::path_only(),
            traces,
        }
    }

    /// The settings.
    pub fn config(&self) -> &SoftQConfig {
        &self.config
    }

    /// Takes the learned Q-function out.
    pub fn into_q_function(self) -> QFunction {
        self.q
    }

    /// The behaviour's action, and whether it came from the soft policy
    /// (on-policy) rather than the uniform exploration.
    fn behave(&self, q: &ActionValues, rng: &mut Pcg64) -> (crate::actions::Action, bool) {
        let soft = Softmax { temperature: self.config.temperature };
        match self.config.behaviour {
            Behaviour::Uniform => (random_action(rng), false),
            Behaviour::Soft => (soft.choose(q, rng), true),
            Behaviour::Mixture { epsilon } => {
                if rng.random::<f64>() < epsilon {
                    (random_action(rng), false)
                } else {
                    (soft.choose(q, rng), true)
                }
            }
        }
    }
}

impl Learner for SoftQLearning<'_> {
    fn name(&self) -> &'static str {
        "soft_q"
    }

    fn q_function(&self) -> &QFunction {
        &self.q
    }

    fn run_episode(&mut self, env: &mut Env, episode: u64, _total: u64, seed: u64) -> EpisodeStats {
        let mut rng = Pcg64::seed_from_u64(crate::qfunction::hash::mix64(seed ^ POLICY_STREAM));
        let backup = self.config.backup();
        let step_size = self.config.alpha / self.q.coder().tilings() as f64;
        let dt = env.scenario().simulation.dt;
        // The goal's value beyond the bonus (already counted in the reward).
        let goal_extra = self.config.goal_value() - self.config.goal_bonus;

        let mut state = env.reset(seed);
        self.recorder.start(env.agent().position, env.agent().heading);
        self.q.tiles_into(&state, &mut self.tiles);
        let mut q_now = self.q.table().action_values(&self.tiles);
        let mut total_reward = 0.0;

        self.traces.clear();
        let use_traces = self.config.lambda > 0.0;
        let termination = loop {
            let (action, on_policy) = self.behave(&q_now, &mut rng);
            let outcome = env.step(action);
            self.recorder.record(&outcome, action, dt);
            let mut reward = self.reward.reward(&state);
            let target = if outcome.done == Some(Termination::Goal) {
                reward += self.config.goal_bonus;
                backup.target(reward + goal_extra, None)
            } else {
                // The step limit truncates: still bootstrap from s'.
                self.q.tiles_into(&outcome.state, &mut self.next_tiles);
                q_now = self.q.table().action_values(&self.next_tiles);
                backup.target(reward, Some(&q_now))
            };
            total_reward += reward;
            let delta = target - f64::from(self.q.table().value(&self.tiles, action.index()));
            if use_traces {
                if !on_policy {
                    // An exploratory action is not what the soft policy
                    // would do: earlier steps get no credit for its outcome.
                    self.traces.clear();
                }
                for &row in &self.tiles {
                    self.traces.replace(row, action.index() as u32);
                }
                self.traces.update_and_decay(self.q.table_mut(), (step_size * delta) as f32);
            } else {
                self.q.table_mut().add(&self.tiles, action.index(), (step_size * delta) as f32);
            }
            if let Some(t) = outcome.done {
                break t;
            }
            // Q(s', .) was read before this update; the update touched
            // only Q(s, a), so the behaviour's next choice may see a value
            // one step stale, which an off-policy learner tolerates.
            std::mem::swap(&mut self.tiles, &mut self.next_tiles);
            state = outcome.state;
        };
        let epsilon = match self.config.behaviour {
            Behaviour::Uniform => 1.0,
            Behaviour::Soft => 0.0,
            Behaviour::Mixture { epsilon } => epsilon,
        };
        self.recorder.stats(episode, termination, total_reward, epsilon, &self.routes)
    }
}

/// Salt separating the behaviour's random stream from the start draw.
const POLICY_STREAM: u64 = 0x50f_70a1_1ac7;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sum_exp_is_stable_and_exact() {
        let big = [1000.0f32, 1000.0];
        assert!((log_sum_exp(&big, 1.0) - (1000.0 + 2f64.ln())).abs() < 1e-3);
        let small = [-1000.0f32, -1000.0];
        assert!((log_sum_exp(&small, 1.0) - (-1000.0 + 2f64.ln())).abs() < 1e-3);
        let mixed = [0.0f32, (3.0f32).ln()];
        assert!((log_sum_exp(&mixed, 1.0) - 4f64.ln()).abs() < 1e-6);
        // Temperature scales: T log sum exp(x / T).
        assert!((log_sum_exp(&[0.0, 0.0], 2.0) - 2.0 * 2f64.ln()).abs() < 1e-6);
    }

    // Convergence of this backup to the soft value iteration fixed point
    // on tabular MDPs (one tile per state) is tested in tests/tabular.rs,
    // against pedirl::tabular::solve::soft_value_iteration.
}
