//! Soft Q-learning: the soft-max Bellman backup of maximum causal entropy,
//! `Q(s,a) += alpha [R(s,a) + gamma V(s') - Q(s,a)]` with the soft value
//! `V(s') = T log sum_a' exp(Q(s',a') / T)`, on the tile-coded Q-function.
//! Its policy is `pi(a|s) ~ exp(Q(s,a) / T)` ([`super::Softmax`]).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::policy::{random_action, SoftmaxWeights};
use super::rollout::EpisodeRecorder;
use super::traces::Traces;
use super::{EpisodeStats, Learner};
use crate::actions::Action;
use crate::geometry::routes::Route;
use crate::qfunction::{ActionValues, QFunction};
use crate::world::{Env, StateVector, Termination};

/// The reward of a step (IRL's `R_theta(s, a)`).
pub trait Reward: Sync {
    /// Reward for taking `action` in `state` (paid for that step).
    fn reward(&self, state: &StateVector, action: Action) -> f64;

    /// Reward per step of staying in the absorbing goal once there, on top
    /// of [`SoftQConfig::goal_value`] (a learned goal reward; 0 by default).
    fn goal_reward(&self) -> f64 {
        0.0
    }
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
    /// Reward paid on the step that reaches the goal, on top of R(s, a).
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
    /// Start a fresh Q-function at the soft value of acting uniformly
    /// forever, `T ln 81 / (1 - gamma)` (the exact answer for a zero reward)
    /// instead of 0. From 0, every update pulls the values it touches
    /// towards that much larger value, so the actions tried most early on
    /// pull ahead and the soft policy grows peaked by chance (measured with
    /// theta = 0 on the maze: the demonstrations' log-likelihood per step
    /// fell from -7.3 to -9.3 over six iterations where -4.39 is exact).
    #[serde(default)]
    pub uniform_start: bool,
    /// Share of each TD update that also moves every other action of the
    /// state (a shared state-value component; 0 updates only the action
    /// taken). Tile coding keeps one weight per action, so an action the
    /// behaviour never tried keeps its initial value while the tried ones
    /// move towards the reward's level: with rewards above that level the
    /// tried actions pull ahead, the soft policy samples them more, and it
    /// grows peaked by chance instead of by value (measured in IRL: the
    /// demonstrations' log-likelihood kept falling at fixed reward weights).
    /// Moving the untried actions along leaves the fixed point unchanged
    /// (every action's TD error is still 0 there) and keeps their advantage
    /// at 0 until they are tried.
    #[serde(default)]
    pub shared_update: f64,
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
            uniform_start: false,
            shared_update: 0.0,
        }
    }
}

impl SoftQConfig {
    /// Checks the settings; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..1.0).contains(&self.gamma) {
            return Err(format!("soft_q.gamma must lie in [0, 1), got {}", self.gamma));
        }
        if !(self.alpha > 0.0 && self.alpha <= super::sarsa::MAX_STEP_SIZE) {
            return Err(format!("soft_q.alpha must lie in (0, {}], got {}", super::sarsa::MAX_STEP_SIZE, self.alpha));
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
        if !(0.0..=1.0).contains(&self.shared_update) {
            return Err(format!("soft_q.shared_update must lie in [0, 1], got {}", self.shared_update));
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

    /// The soft value of acting uniformly forever with zero reward,
    /// `T ln 81 / (1 - gamma)`.
    pub fn uniform_value(&self) -> f64 {
        self.temperature * (crate::actions::NUM_ACTIONS as f64).ln() / (1.0 - self.gamma)
    }

    /// The value a fresh Q-function starts from (see [`Self::uniform_start`]).
    pub fn initial_value(&self) -> f64 {
        if self.uniform_start {
            self.uniform_value()
        } else {
            0.0
        }
    }

    /// Value of reaching the goal beyond R(s, a): the bonus plus, for an
    /// absorbing goal, the discounted soft value of staying there.
    pub fn goal_value(&self) -> f64 {
        let absorbing = if self.absorbing_goal { self.gamma * self.uniform_value() } else { 0.0 };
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

    /// The TD target `r + gamma V(s')` from the soft value `V(s')`, or `r`
    /// at a terminal state.
    pub fn target(&self, reward: f64, next_soft_value: Option<f64>) -> f64 {
        match next_soft_value {
            Some(v) => reward + self.gamma * v,
            None => reward,
        }
    }
}

/// `T log sum_i exp(x_i / T)`, stable for any magnitudes (NaN only if an
/// input is NaN).
pub fn log_sum_exp(x: &[f32], temperature: f64) -> f64 {
    let max = x.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if !max.is_finite() {
        // f32::max skips NaN, so all-NaN values would come out as -inf.
        return if x.iter().any(|v| v.is_nan()) { f64::NAN } else { f64::from(max) };
    }
    let t = temperature as f32;
    if !t.is_normal() {
        // A temperature beyond f32's range (1e-50 rounds to 0, 1e50 to
        // infinity) would make 0/0 or inf/inf: take the slow f64 path.
        let sum: f64 = x.iter().map(|&v| ((f64::from(v) - f64::from(max)) / temperature).exp()).sum();
        return f64::from(max) + temperature * sum.ln();
    }
    // The largest term is exp(0) = 1, so the sum is in [1, len] whatever
    // the magnitudes: no overflow, and its logarithm is finite.
    let sum: f32 = x.iter().map(|&v| ((v - max) / t).exp()).sum();
    f64::from(max) + temperature * f64::from(sum.ln())
}

/// The Soft Q-learning learner for a given reward.
pub struct SoftQLearning<'r> {
    config: SoftQConfig,
    q: QFunction,
    reward: &'r dyn Reward,
    routes: Vec<Route>,
    tiles: Vec<u32>,
    next_tiles: Vec<u32>,
    recorder: EpisodeRecorder,
    traces: Traces,
}

impl<'r> SoftQLearning<'r> {
    /// A learner starting from `q` (zero, or the previous IRL iteration's).
    pub fn new(config: SoftQConfig, q: QFunction, reward: &'r dyn Reward, routes: Vec<Route>) -> Self {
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
    fn behave(&self, q: &ActionValues, soft: &SoftmaxWeights, rng: &mut Pcg64) -> (Action, bool) {
        match self.config.behaviour {
            Behaviour::Uniform => (random_action(rng), false),
            Behaviour::Soft => (soft.sample(q, rng), true),
            Behaviour::Mixture { epsilon } => {
                if rng.random::<f64>() < epsilon {
                    (random_action(rng), false)
                } else {
                    (soft.sample(q, rng), true)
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
        let mut rng = Pcg64::seed_from_u64(crate::seeds::mix64(seed ^ POLICY_STREAM));
        let backup = self.config.backup();
        let step_size = self.config.alpha / self.q.coder().tilings() as f64;
        let dt = env.spec().simulation.dt;
        // The goal's value beyond the bonus (already counted in the
        // reward): the absorbing goal's, plus the learned reward of staying
        // there from the next step on, gamma r_goal / (1 - gamma).
        let gamma = self.config.gamma;
        let goal_extra =
            self.config.goal_value() - self.config.goal_bonus + gamma * self.reward.goal_reward() / (1.0 - gamma);

        let mut state = env.reset(seed);
        self.recorder.start(env.agent().position, env.agent().heading);
        self.q.tiles_into(&state, &mut self.tiles);
        let temperature = self.config.temperature;
        let mut q_now = self.q.table().action_values(&self.tiles);
        let mut soft_now = SoftmaxWeights::new(&q_now, temperature);
        let mut total_reward = 0.0;

        self.traces.clear();
        let use_traces = self.config.lambda > 0.0;
        let termination = loop {
            let (action, on_policy) = self.behave(&q_now, &soft_now, &mut rng);
            let outcome = env.step(action);
            self.recorder.record(&outcome, action, dt);
            let reached_goal = outcome.done == Some(Termination::Goal);
            if !reached_goal {
                // Start loading Q(s', .)'s rows; the reward is computed
                // while they arrive.
                self.q.tiles_into(&outcome.state, &mut self.next_tiles);
                self.q.table().prefetch(&self.next_tiles);
            }
            let mut reward = self.reward.reward(&state, action);
            let target = if reached_goal {
                reward += self.config.goal_bonus;
                backup.target(reward + goal_extra, None)
            } else {
                // The step limit truncates: still bootstrap from s'.
                q_now = self.q.table().action_values(&self.next_tiles);
                soft_now = SoftmaxWeights::new(&q_now, temperature);
                backup.target(reward, Some(soft_now.soft_value(&q_now, temperature)))
            };
            total_reward += reward;
            let delta = target - f64::from(self.q.table().value(&self.tiles, action.index()));
            if self.config.shared_update > 0.0 {
                let shared = (self.config.shared_update * step_size * delta) as f32;
                self.q.table_mut().add_to_all_actions(&self.tiles, shared);
            }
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

    #[test]
    fn log_sum_exp_survives_extreme_values_and_temperatures() {
        // Values at the ends of f32: the difference overflows to -inf and
        // its term is 0, the maximum's term is 1.
        let extremes = [f32::MAX, -f32::MAX, f32::MAX];
        let v = log_sum_exp(&extremes, 1.0);
        assert!(v.is_finite() && (v - (f64::from(f32::MAX) + 2f64.ln())).abs() <= 1e25, "{v}");
        let tiny = [f32::MIN_POSITIVE, 0.0, -f32::MIN_POSITIVE];
        assert!((log_sum_exp(&tiny, 1.0) - 3f64.ln()).abs() < 1e-6);
        // Temperatures beyond f32's range: T -> 0 gives the maximum, a huge
        // T gives max + T ln(n).
        assert_eq!(log_sum_exp(&[1.0, 2.0, 3.0], 1e-60), 3.0);
        assert_eq!(log_sum_exp(&[1.0, -f32::MAX], 1e-60), 1.0);
        let hot = log_sum_exp(&[0.0, -f32::MAX], 1e60);
        assert!((hot / 1e60 - 2f64.ln()).abs() < 1e-9, "{hot}");
        // Infinite or NaN inputs pass through instead of becoming garbage.
        assert_eq!(log_sum_exp(&[1.0, f32::INFINITY], 1.0), f64::INFINITY);
        assert!(log_sum_exp(&[f32::NAN, f32::NAN], 1.0).is_nan());
        assert_eq!(log_sum_exp(&[], 1.0), f64::NEG_INFINITY);
    }

    // Convergence of this backup to the soft value iteration fixed point
    // on tabular MDPs (one tile per state) is tested in tests/tabular.rs,
    // against pedirl::tabular::solve::soft_value_iteration.
}
