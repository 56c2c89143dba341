//! Sarsa(lambda) with replacing eligibility traces on the tile-coded
//! Q-function: the classic RL baseline, rewarded only for reaching the goal.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::policy::{EpsilonGreedy, Policy};
use super::rollout::EpisodeRecorder;
use super::traces::Traces;
use super::{EpisodeStats, Learner};
use crate::geometry::routes::Route;
use crate::qfunction::QFunction;
use crate::world::{Env, Termination};

/// Largest total step size (`alpha`, shared by the tilings) a learner
/// accepts: a step beyond the whole TD error overshoots the target on every
/// update, so the values oscillate with growing amplitude (`--alpha 1e30`
/// trained to NaN).
pub const MAX_STEP_SIZE: f64 = 1.0;

/// Sarsa(lambda) settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SarsaConfig {
    /// Discount per control step.
    pub gamma: f64,
    /// Trace decay.
    pub lambda: f64,
    /// Total step size, shared by the tilings: each tiling's weight moves
    /// by `alpha / tilings` (0.15 / 64 = 0.002344 as in the study).
    pub alpha: f64,
    /// Exploration rate of the first episode.
    pub epsilon_start: f64,
    /// Exploration rate after the decay.
    pub epsilon_end: f64,
    /// Share of the run over which epsilon decays linearly from start to
    /// end; it stays at `epsilon_end` afterwards.
    pub epsilon_decay_share: f64,
    /// Traces below this value are dropped, which keeps them sparse:
    /// with gamma * lambda = 0.81 a trace lives for 22 steps.
    pub trace_min: f64,
}

impl Default for SarsaConfig {
    fn default() -> Self {
        Self {
            gamma: 0.9,
            lambda: 0.9,
            alpha: 0.15,
            epsilon_start: 0.1,
            epsilon_end: 0.0,
            epsilon_decay_share: 0.8,
            trace_min: 0.01,
        }
    }
}

impl SarsaConfig {
    /// Exploration rate for episode `episode` of `total`.
    pub fn epsilon(&self, episode: u64, total: u64) -> f64 {
        let decay_episodes = (self.epsilon_decay_share * total as f64).max(1.0);
        let progress = (episode as f64 / decay_episodes).min(1.0);
        self.epsilon_start + (self.epsilon_end - self.epsilon_start) * progress
    }

    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |name: &str, v: f64| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("sarsa.{name} must lie in [0, 1], got {v}"))
            }
        };
        unit("gamma", self.gamma)?;
        unit("lambda", self.lambda)?;
        unit("epsilon_start", self.epsilon_start)?;
        unit("epsilon_end", self.epsilon_end)?;
        unit("epsilon_decay_share", self.epsilon_decay_share)?;
        if !(self.alpha > 0.0 && self.alpha <= MAX_STEP_SIZE) {
            return Err(format!("sarsa.alpha must lie in (0, {MAX_STEP_SIZE}], got {}", self.alpha));
        }
        if !(self.trace_min > 0.0 && self.trace_min < 1.0) {
            return Err(format!("sarsa.trace_min must lie in (0, 1), got {}", self.trace_min));
        }
        Ok(())
    }
}

/// The Sarsa(lambda) learner.
pub struct SarsaLambda {
    config: SarsaConfig,
    q: QFunction,
    traces: Traces,
    routes: Vec<Route>,
    tiles: Vec<u32>,
    next_tiles: Vec<u32>,
    recorder: EpisodeRecorder,
}

impl SarsaLambda {
    /// A learner starting from `q` (usually zero) for a scenario with
    /// `routes` (used to label episodes).
    pub fn new(config: SarsaConfig, q: QFunction, routes: Vec<Route>) -> Self {
        let tilings = q.coder().tilings();
        let traces = Traces::new(q.table().rows(), (config.gamma * config.lambda) as f32, config.trace_min as f32);
        Self {
            config,
            q,
            traces,
            routes,
            tiles: Vec::with_capacity(tilings),
            next_tiles: Vec::with_capacity(tilings),
            recorder: EpisodeRecorder::path_only(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &SarsaConfig {
        &self.config
    }

    /// Takes the learned Q-function out.
    pub fn into_q_function(self) -> QFunction {
        self.q
    }

    /// Live traces now (a measure of sparsity; 0 between episodes).
    pub fn live_traces(&self) -> usize {
        self.traces.live()
    }
}

impl Learner for SarsaLambda {
    fn name(&self) -> &'static str {
        "sarsa"
    }

    fn q_function(&self) -> &QFunction {
        &self.q
    }

    fn run_episode(&mut self, env: &mut Env, episode: u64, total: u64, seed: u64) -> EpisodeStats {
        let epsilon = self.config.epsilon(episode, total);
        let policy = EpsilonGreedy { epsilon };
        // The start draw uses `seed` itself; the policy its own stream.
        let mut rng = Pcg64::seed_from_u64(crate::seeds::mix64(seed ^ POLICY_STREAM));
        let gamma = self.config.gamma as f32;
        let step_size = (self.config.alpha / self.q.coder().tilings() as f64) as f32;
        let dt = env.spec().simulation.dt;

        self.traces.clear();
        let state = env.reset(seed);
        self.recorder.start(env.agent().position, env.agent().heading);
        self.q.tiles_into(&state, &mut self.tiles);
        let mut action = policy.choose(&self.q.table().action_values(&self.tiles), &mut rng);
        let mut q_sa = self.q.table().value(&self.tiles, action.index());
        let mut total_reward = 0.0;

        let termination = loop {
            let outcome = env.step(action);
            self.recorder.record(&outcome, action, dt);
            total_reward += outcome.reward;

            let mut delta = outcome.reward as f32 - q_sa;
            for &row in &self.tiles {
                self.traces.replace(row, action.index() as u32);
            }
            // Reaching the goal ends the task: no bootstrap. Hitting the
            // step limit only truncates it, so the TD target still
            // bootstraps from the next state.
            let mut next_action = action;
            if outcome.done != Some(Termination::Goal) {
                self.q.tiles_into(&outcome.state, &mut self.next_tiles);
                let q_next = self.q.table().action_values(&self.next_tiles);
                next_action = policy.choose(&q_next, &mut rng);
                delta += gamma * q_next[next_action.index()];
            }
            self.traces.update_and_decay(self.q.table_mut(), step_size * delta);
            if let Some(termination) = outcome.done {
                break termination;
            }

            std::mem::swap(&mut self.tiles, &mut self.next_tiles);
            action = next_action;
            // The weights just changed, so Q(s', a') is re-read for the next
            // TD error, as Sarsa(lambda) prescribes.
            q_sa = self.q.table().value(&self.tiles, action.index());
        };
        self.recorder.stats(episode, termination, total_reward, epsilon, &self.routes)
    }
}

/// Salt separating the policy's random stream from the start draw.
const POLICY_STREAM: u64 = 0x5eed_0fa1_1ac7;
