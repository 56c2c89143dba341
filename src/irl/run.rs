//! The IRL loop (the reference study's Algorithm 1):
//!
//! 1. fit prototypes to the demonstration states and compute `f_demo`;
//! 2. each iteration: learn Soft Q with `R_theta`, estimate `f_pi` (and
//!    success, route share, wall contacts) from rollouts of the soft
//!    policy, and step `theta += lr_i (f_demo - f_pi)`;
//! 3. record every iteration, keep the best one, and checkpoint so that
//!    `--resume` continues bit-identically.
//!
//! Files in the run directory: `model.json` (features and `f_demo`),
//! `iterations.csv` (one row of scalars per iteration), `iterations.jsonl`
//! (the same plus `theta` and `f_pi` vectors), `best/` (`q.bin`,
//! `reward.json`), `.lock` (the run directory lock), and, while
//! unfinished, the checkpoint files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::expectations::{estimate_policy, FeatureExpectations, PolicyEstimate};
use super::features::{LinearReward, RbfFeatures, RewardWeights};
use super::prototypes::{PrototypeConfig, Prototypes};
use super::IrlError;
use crate::learners::{train_until, ConvergenceMonitor, ConvergenceRule, SoftQConfig, SoftQLearning};
use crate::output::atomic::write_bytes_atomically;
use crate::output::checkpoint::{Checkpoint, CheckpointError};
use crate::output::lock::{DirLock, LockError};
use crate::qfunction::hash::{episode_seed, mix64};
use crate::qfunction::{QFunction, QFunctionError};
use crate::scenario::Scenario;
use crate::world::{Env, StateVector};

/// Version of the IRL checkpoint state.
const CHECKPOINT_VERSION: u32 = 1;
/// Salts of the seed streams of one iteration.
const TRAIN_STREAM: u64 = 0x7a1_0001;
const ROLLOUT_STREAM: u64 = 0x7a1_0002;

/// Settings of an IRL run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrlConfig {
    /// IRL iterations.
    pub iterations: u32,
    /// Soft Q-learning episodes of the first iteration (from zero).
    pub first_episodes: u64,
    /// Soft Q-learning episodes of later iterations.
    pub episodes: u64,
    /// Start each iteration's Soft Q-learning from the previous Q-function
    /// (the reward changes little between iterations).
    pub warm_start: bool,
    /// Base learning rate of the reward weights.
    pub learning_rate: f64,
    /// Learning-rate decay: `lr_i = learning_rate / (1 + decay * i)`.
    pub learning_rate_decay: f64,
    /// Monte-Carlo rollouts of the soft policy per iteration for f_pi and
    /// the behaviour statistics.
    pub rollouts: u64,
    /// Prototypes (K-means).
    pub prototypes: PrototypeConfig,
    /// RBF width; `None` derives it from the prototype spacing.
    pub sigma: Option<f64>,
    /// Add the constant bias feature (see [`RbfFeatures::bias`]).
    pub bias_feature: bool,
    /// Soft Q-learning settings (its gamma is also the discount of the
    /// feature expectations).
    pub soft_q: SoftQConfig,
    /// End an iteration's Soft Q-learning once its learning curve is flat
    /// (`None`: always the whole episode budget).
    #[serde(default)]
    pub early_stop: Option<ConvergenceRule>,
    /// Master seed.
    pub seed: u64,
}

impl IrlConfig {
    /// The fast protocol: a few minutes on a 2-core laptop.
    pub fn fast() -> Self {
        Self {
            iterations: 30,
            first_episodes: 3_000,
            episodes: 600,
            warm_start: true,
            learning_rate: 0.6,
            learning_rate_decay: 0.05,
            rollouts: 200,
            prototypes: PrototypeConfig::default(),
            sigma: None,
            bias_feature: true,
            soft_q: SoftQConfig::default(),
            // 600 episodes per iteration are below any sensible minimum.
            early_stop: None,
            seed: 0,
        }
    }

    /// The reference study's budget: 100 iterations of up to 20,000 Soft Q
    /// episodes each, 128 prototypes, 64 tilings. Each iteration starts
    /// from the previous Q-function and ends once its learning curve is
    /// flat ([`ConvergenceRule::default`]); the learning rate decays as in
    /// the fast protocol. The study's own choices are [`Self::study`]:
    /// learning from scratch takes 51 s per iteration here (85 minutes in
    /// all), and with a constant learning rate the route share, once at
    /// 100%, collapses again (measured at iteration 14 of a warm-started
    /// run), the oscillation the study reported.
    pub fn full() -> Self {
        Self {
            iterations: 100,
            first_episodes: 20_000,
            episodes: 20_000,
            early_stop: Some(ConvergenceRule::default()),
            ..Self::fast()
        }
    }

    /// The reference study's protocol as published: 100 iterations of
    /// 20,000 episodes from scratch, constant learning rate, no stop rule.
    pub fn study() -> Self {
        Self { warm_start: false, learning_rate_decay: 0.0, early_stop: None, ..Self::full() }
    }

    /// Checks the settings; the message names the field.
    pub fn validate(&self) -> Result<(), IrlError> {
        let bad = |m: String| Err(IrlError::Config(m));
        if self.iterations == 0 {
            return bad("iterations must be at least 1".into());
        }
        if self.first_episodes == 0 || self.episodes == 0 {
            return bad("episodes per iteration must be at least 1".into());
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(format!("the learning rate must be positive, got {}", self.learning_rate));
        }
        if !(self.learning_rate_decay.is_finite() && self.learning_rate_decay >= 0.0) {
            return bad(format!("the learning-rate decay must be non-negative, got {}", self.learning_rate_decay));
        }
        if self.rollouts < 2 {
            return bad("rollouts must be at least 2 (for a standard error)".into());
        }
        if let Some(sigma) = self.sigma {
            if !(sigma.is_finite() && sigma > 0.0) {
                return bad(format!("sigma must be positive, got {sigma}"));
            }
        }
        if let Some(rule) = &self.early_stop {
            rule.validate().map_err(IrlError::Config)?;
        }
        self.soft_q.validate().map_err(IrlError::Config)
    }

    /// Learning rate of iteration `i`.
    pub fn learning_rate_at(&self, i: u32) -> f64 {
        self.learning_rate / (1.0 + self.learning_rate_decay * f64::from(i))
    }

    /// Soft Q-learning episodes of iteration `i`.
    pub fn episodes_at(&self, i: u32) -> u64 {
        if i == 0 || !self.warm_start {
            self.first_episodes
        } else {
            self.episodes
        }
    }
}

/// The demonstrations IRL learns from: the states each one went through
/// (as replayed in the simulator) and the scenario route it took.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstrations {
    /// States per demonstration, s_0 first.
    pub states: Vec<Vec<StateVector>>,
    /// Route taken by each demonstration (`None`: no route).
    pub routes: Vec<Option<String>>,
}

impl Demonstrations {
    /// The states of replayed demonstrations, each cut where it first
    /// enters the goal (a simulated episode ends there, so later states
    /// have no counterpart in the policy's feature expectations).
    pub fn from_replay(replay: &crate::demos::replay::ReplaySet, scenario: &Scenario) -> Self {
        let mut demos = Self::default();
        for demo in &replay.demos {
            let states: Vec<StateVector> = (0..demo.len())
                .take_while(|&k| demo.agents.get(k).is_some_and(|a| !scenario.goal.contains(a.position)))
                .filter_map(|k| demo.state_vector(k))
                .collect();
            if !states.is_empty() {
                demos.states.push(states);
                demos.routes.push(demo.stats.route.clone());
            }
        }
        demos
    }

    /// The route most demonstrations take, if any takes one.
    pub fn main_route(&self) -> Option<String> {
        let mut counts: Vec<(String, usize)> = Vec::new();
        for r in self.routes.iter().flatten() {
            match counts.iter_mut().find(|(n, _)| n == r) {
                Some((_, c)) => *c += 1,
                None => counts.push((r.clone(), 1)),
            }
        }
        // Most frequent; the first seen wins ties, so the result is stable.
        let mut best: Option<(String, usize)> = None;
        for (name, count) in counts {
            if best.as_ref().is_none_or(|(_, c)| count > *c) {
                best = Some((name, count));
            }
        }
        best.map(|(n, _)| n)
    }
}

/// The fitted model: what turns states into rewards, and the target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IrlModel {
    /// RBF features (prototypes, normalisation, sigma).
    pub features: RbfFeatures,
    /// f_demo.
    pub f_demo: FeatureExpectations,
    /// Route most demonstrations take; the route test of the run.
    pub demonstrated_route: Option<String>,
    /// Demonstrations used.
    pub demonstrations: usize,
    /// Demonstration states clustered.
    pub demonstration_states: usize,
}

impl IrlModel {
    /// Fits prototypes and computes f_demo.
    pub fn fit(demos: &Demonstrations, config: &IrlConfig) -> Result<Self, IrlError> {
        if demos.states.is_empty() || demos.states.iter().all(Vec::is_empty) {
            return Err(IrlError::NoDemonstrations);
        }
        let all: Vec<StateVector> = demos.states.iter().flatten().copied().collect();
        let prototypes = Prototypes::fit(&all, &config.prototypes)?;
        let features = RbfFeatures::new(prototypes, config.sigma, config.bias_feature);
        let f_demo = FeatureExpectations::of_demonstrations(&demos.states, &features, config.soft_q.gamma);
        Ok(Self {
            features,
            f_demo,
            demonstrated_route: demos.main_route(),
            demonstrations: demos.states.len(),
            demonstration_states: all.len(),
        })
    }
}

/// What one iteration measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration index, from 0.
    pub iteration: u32,
    /// Learning rate used for this iteration's step.
    pub learning_rate: f64,
    /// Soft Q-learning episodes run (fewer than the budget when the stop
    /// rule ended the run).
    pub episodes: u64,
    /// Environment steps of the Soft Q-learning.
    pub train_steps: u64,
    /// ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Norm of f_pi's standard error (Monte-Carlo noise).
    pub f_pi_std_error_norm: f64,
    /// Share of rollouts that reached the goal.
    pub success_rate: f64,
    /// Share of rollouts that took the demonstrated route and reached the
    /// goal ("rational" trajectories in the reference study's sense).
    pub route_share: f64,
    /// Mean wall-contact steps per rollout.
    pub mean_wall_contacts: f64,
    /// Mean path length of successful rollouts, metres.
    pub mean_path_length: f64,
    /// ||theta|| used in this iteration.
    pub theta_norm: f64,
    /// Wall time of the iteration, seconds.
    pub wall_time_s: f64,
    /// theta used in this iteration.
    pub theta: Vec<f64>,
    /// f_pi of this iteration.
    pub f_pi: Vec<f64>,
}

/// The best iteration by the documented criterion: the highest share of
/// rollouts that take the demonstrated route and reach the goal, ties
/// broken by the smaller ||f_demo - f_pi|| (without a demonstrated route,
/// the smallest ||f_demo - f_pi||).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestIteration {
    /// Iteration index.
    pub iteration: u32,
    /// Its route share.
    pub route_share: f64,
    /// Its ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Its success rate.
    pub success_rate: f64,
}

impl BestIteration {
    /// The best of `records` by the documented criterion (None if empty).
    pub fn select(records: &[IterationRecord]) -> Option<Self> {
        let mut best: Option<Self> = None;
        for record in records {
            if best.as_ref().is_none_or(|b| b.better(record)) {
                best = Some(Self::of(record));
            }
        }
        best
    }

    fn of(record: &IterationRecord) -> Self {
        Self {
            iteration: record.iteration,
            route_share: record.route_share,
            gradient_norm: record.gradient_norm,
            success_rate: record.success_rate,
        }
    }

    fn better(&self, record: &IterationRecord) -> bool {
        record.route_share > self.route_share
            || (record.route_share == self.route_share && record.gradient_norm < self.gradient_norm)
    }
}

/// What the run leaves in `summary.json` (the CLI adds the baseline).
#[derive(Debug, Clone, Serialize)]
pub struct IrlSummary {
    /// Scenario name.
    pub scenario: String,
    /// Iterations completed.
    pub iterations: u32,
    /// Iteration the run resumed from (0 for a fresh run).
    pub resumed_from: u32,
    /// Best iteration.
    pub best: BestIteration,
    /// Mean route share over the last 10 (or fewer) iterations.
    pub route_share_last_10: f64,
    /// Mean success rate over the last 10 (or fewer) iterations.
    pub success_rate_last_10: f64,
    /// Demonstrated route.
    pub demonstrated_route: Option<String>,
    /// Demonstrations and their states.
    pub demonstrations: usize,
    /// Demonstration states clustered into prototypes.
    pub demonstration_states: usize,
    /// Prototypes.
    pub prototypes: usize,
    /// RBF width.
    pub sigma: f64,
    /// Wall time of this invocation, seconds.
    pub wall_time_s: f64,
    /// Mean wall time per iteration (this invocation), seconds.
    pub seconds_per_iteration: f64,
    /// Settings.
    pub config: IrlConfig,
}

/// Errors of an IRL run.
#[derive(Debug, thiserror::Error)]
pub enum IrlRunError {
    /// Model or settings.
    #[error(transparent)]
    Irl(#[from] IrlError),
    /// File I/O.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A Q-function file.
    #[error(transparent)]
    QFunction(#[from] QFunctionError),
    /// A checkpoint.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Another run holds the output directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// A run file that does not parse.
    #[error("{file}{}: {message}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Parse {
        /// The file.
        file: String,
        /// 1-based line, for line-oriented files.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A quantity became NaN or infinite.
    #[error("iteration {iteration}: {quantity} diverged (NaN or infinite); {hint}")]
    Diverged {
        /// Iteration.
        iteration: u32,
        /// Which quantity.
        quantity: &'static str,
        /// What to try.
        hint: &'static str,
    },
}

#[derive(Debug, Serialize, Deserialize)]
struct IrlState {
    config: IrlConfig,
    model: IrlModel,
    theta: RewardWeights,
    records: Vec<IterationRecord>,
    best: Option<BestIteration>,
}

impl IrlState {
    /// Checks that a state read from a checkpoint after `step` iterations
    /// fits together and fits states of `state_len` values (a damaged or
    /// hand-edited file would otherwise fail later, or index out of
    /// bounds), and rebuilds the features' cache, which serde skips.
    fn checked(mut self, step: u64, state_len: usize) -> Result<Self, String> {
        let features = &self.model.features;
        let normaliser = &features.prototypes.normaliser;
        let n = features.len();
        if normaliser.mean.len() != state_len || normaliser.scale.len() != state_len {
            return Err(format!("its state normalisation has {} values, the scenario's states {state_len}", normaliser.mean.len()));
        }
        if features.prototypes.centres.iter().any(|c| c.len() != state_len) {
            return Err(format!("a prototype does not have the {state_len} values of a state"));
        }
        if !(features.sigma.is_finite() && features.sigma > 0.0) {
            return Err(format!("sigma {} is not positive", features.sigma));
        }
        if self.theta.0.len() != n || self.model.f_demo.mean.len() != n || self.model.f_demo.std_error.len() != n {
            return Err(format!("the reward weights or f_demo do not have one value per feature ({n})"));
        }
        if step != self.records.len() as u64 || step > u64::from(self.config.iterations) {
            return Err(format!(
                "it is after iteration {step} but records {} of {} iterations",
                self.records.len(),
                self.config.iterations
            ));
        }
        self.model.features = self.model.features.rebuilt();
        Ok(self)
    }
}

/// Parses and checks an IRL checkpoint state file (`checkpoint.json`) for
/// a scenario with `scenario_fingerprint` and states of `state_len`
/// values, as `--resume` does before it loads the Q file; returns the step.
pub fn check_checkpoint_state(
    files: &IrlFiles,
    bytes: &[u8],
    scenario_fingerprint: u64,
    state_len: usize,
) -> Result<u64, CheckpointError> {
    let checkpoint = files.checkpoint();
    let (step, state): (u64, IrlState) = checkpoint.parse_state(bytes, scenario_fingerprint)?;
    state.checked(step, state_len).map_err(|reason| CheckpointError::Refused {
        file: checkpoint.state_path().display().to_string(),
        reason,
    })?;
    Ok(step)
}

/// Files of an IRL run directory.
#[derive(Debug, Clone)]
pub struct IrlFiles {
    /// The directory.
    pub dir: PathBuf,
}

impl IrlFiles {
    /// `model.json`.
    pub fn model(&self) -> PathBuf {
        self.dir.join("model.json")
    }
    /// `iterations.csv`.
    pub fn iterations_csv(&self) -> PathBuf {
        self.dir.join("iterations.csv")
    }
    /// `iterations.jsonl`.
    pub fn iterations_jsonl(&self) -> PathBuf {
        self.dir.join("iterations.jsonl")
    }
    /// `best/`.
    pub fn best_dir(&self) -> PathBuf {
        self.dir.join("best")
    }
    /// Checkpoint files.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint::new(&self.dir, "irl", CHECKPOINT_VERSION)
    }
}

/// The best iteration's reward, as written to `best/reward.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LearnedReward {
    /// Iteration it comes from.
    pub iteration: u32,
    /// Features.
    pub features: RbfFeatures,
    /// Weights.
    pub theta: RewardWeights,
    /// Goal bonus used with it.
    pub goal_bonus: f64,
}

impl LearnedReward {
    /// Reads `best/reward.json` (as written by the IRL run) and rebuilds the
    /// features' cached layout.
    pub fn load(path: &Path) -> Result<Self, IrlRunError> {
        let text = std::fs::read_to_string(path).map_err(io_at(path))?;
        let reward: Self = serde_json::from_str(&text)
            .map_err(|e| io_at(path)(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        if reward.theta.0.len() != reward.features.len() {
            let message = format!(
                "theta has {} weights but the features number {}",
                reward.theta.0.len(),
                reward.features.len()
            );
            return Err(io_at(path)(std::io::Error::new(std::io::ErrorKind::InvalidData, message)));
        }
        Ok(Self { features: reward.features.rebuilt(), ..reward })
    }

    /// `R_theta(s)`, without the goal bonus.
    pub fn reward(&self) -> LinearReward<'_> {
        LinearReward { features: &self.features, weights: &self.theta }
    }
}

/// Progress callback: (iteration done, total, its record).
pub type IrlProgress<'a> = dyn FnMut(u32, u32, &IterationRecord) + 'a;

/// Runs IRL on `scenario` from `demos` into `dir` (or resumes there).
pub fn run_irl(
    scenario: &Scenario,
    demos: &Demonstrations,
    config: &IrlConfig,
    dir: &Path,
    resume: bool,
    progress: &mut IrlProgress<'_>,
) -> Result<IrlSummary, IrlRunError> {
    config.validate()?;
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    // Held until the run returns: a second run into `dir` fails at once.
    let lock = DirLock::acquire(dir)?;
    run_irl_locked(&lock, scenario, demos, config, resume, progress)
}

/// [`run_irl`] in the directory of `lock`, which the caller holds (the CLI
/// keeps it across the baseline and the final comparison as well).
pub fn run_irl_locked(
    lock: &DirLock,
    scenario: &Scenario,
    demos: &Demonstrations,
    config: &IrlConfig,
    resume: bool,
    progress: &mut IrlProgress<'_>,
) -> Result<IrlSummary, IrlRunError> {
    config.validate()?;
    let dir = lock.dir();
    let files = IrlFiles { dir: dir.to_path_buf() };
    lock.remove_stale_temp_files(&files.best_dir())?;
    let checkpoint = files.checkpoint();
    let fingerprint = scenario.fingerprint();

    let (mut state, q, first) = if resume {
        let (next, state, q): (u64, IrlState, QFunction) = checkpoint.load(fingerprint)?;
        let state = state.checked(next, scenario.state_len()).map_err(|reason| CheckpointError::Refused {
            file: checkpoint.state_path().display().to_string(),
            reason,
        })?;
        if state.config != *config {
            return Err(CheckpointError::Refused {
                file: checkpoint.state_path().display().to_string(),
                reason: "the IRL settings differ from the checkpointed run's".into(),
            }
            .into());
        }
        q.check_fits(scenario, &checkpoint.q_path(next).display().to_string())?;
        (state, q, next as u32)
    } else {
        let model = IrlModel::fit(demos, config)?;
        let json = serde_json::to_vec_pretty(&model).map_err(|e| io_at(&files.model())(std::io::Error::other(e)))?;
        write_bytes_atomically(&files.model(), &json).map_err(io_at(&files.model()))?;
        let theta = RewardWeights::zeros(model.features.len());
        (IrlState { config: config.clone(), model, theta, records: Vec::new(), best: None }, QFunction::for_scenario(scenario), 0)
    };
    let started = Instant::now();
    let route = state.model.demonstrated_route.clone();
    let mut env = Env::new(scenario);
    // The latest Q-function; moved into each warm-started learner and
    // back out, never copied.
    let mut q = Some(q);
    for i in first..config.iterations {
        let t0 = Instant::now();
        let start_q = match q.take() {
            Some(previous) if config.warm_start => previous,
            _ => QFunction::for_scenario(scenario),
        };
        let reward = LinearReward { features: &state.model.features, weights: &state.theta };
        let episodes = config.episodes_at(i);
        let mut learner = SoftQLearning::new(config.soft_q.clone(), start_q, &reward, scenario.routes());
        let mut train_steps = 0u64;
        let train_seed = mix64(episode_seed(config.seed, u64::from(i)) ^ TRAIN_STREAM);
        let mut monitor = config.early_stop.clone().map(ConvergenceMonitor::new);
        let episodes = train_until(&mut learner, &mut env, 0, episodes, train_seed, |_, s| {
            train_steps += u64::from(s.steps);
            monitor.as_mut().is_some_and(|m| m.observe(s))
        });
        let learned = learner.into_q_function();
        if !learned.table().all_finite() {
            return Err(IrlRunError::Diverged {
                iteration: i,
                quantity: "the Q-function",
                hint: "try a smaller learning rate (--lr) or a larger sigma; large reward weights make Q explode",
            });
        }
        let rollout_seed = mix64(episode_seed(config.seed, u64::from(i)) ^ ROLLOUT_STREAM);
        let estimate: PolicyEstimate = estimate_policy(
            scenario,
            &learned,
            config.soft_q.temperature,
            &state.model.features,
            config.soft_q.gamma,
            config.rollouts,
            rollout_seed,
        );
        let f_pi = &estimate.expectations;
        let gradient: Vec<f64> = state.model.f_demo.mean.iter().zip(&f_pi.mean).map(|(d, p)| d - p).collect();
        let lr = config.learning_rate_at(i);
        let record = IterationRecord {
            iteration: i,
            learning_rate: lr,
            episodes,
            train_steps,
            gradient_norm: state.model.f_demo.distance(f_pi),
            f_pi_std_error_norm: f_pi.std_error_norm(),
            success_rate: estimate.evaluation.success_rate,
            route_share: route.as_deref().map_or(0.0, |r| estimate.evaluation.route_goal_share(r)),
            mean_wall_contacts: estimate.evaluation.mean_wall_contacts,
            mean_path_length: estimate.evaluation.mean_success_path_length,
            theta_norm: state.theta.0.iter().map(|t| t * t).sum::<f64>().sqrt(),
            wall_time_s: t0.elapsed().as_secs_f64(),
            theta: state.theta.0.clone(),
            f_pi: f_pi.mean.clone(),
        };
        if state.best.as_ref().is_none_or(|b| b.better(&record)) {
            save_best(&files, &state, config, &record, &learned)?;
            state.best = Some(BestIteration::of(&record));
        }
        for (t, g) in state.theta.0.iter_mut().zip(&gradient) {
            *t += lr * g;
        }
        if !state.theta.all_finite() {
            return Err(IrlRunError::Diverged {
                iteration: i,
                quantity: "the reward weights theta",
                hint: "try a smaller learning rate (--lr) or a larger sigma",
            });
        }
        progress(i + 1, config.iterations, &record);
        state.records.push(record);
        write_iterations(&files, &state.records)?;
        if i + 1 < config.iterations {
            checkpoint.save(u64::from(i + 1), fingerprint, &state, &learned)?;
        }
        q = Some(learned);
    }
    checkpoint.remove()?;

    let wall_time_s = started.elapsed().as_secs_f64();
    let tail = &state.records[state.records.len().saturating_sub(10)..];
    let mean = |f: &dyn Fn(&IterationRecord) -> f64| tail.iter().map(f).sum::<f64>() / tail.len().max(1) as f64;
    let best = state.best.clone().ok_or_else(|| IrlError::Config("no iteration completed".into()))?;
    let done_now = config.iterations - first;
    Ok(IrlSummary {
        scenario: scenario.name.clone(),
        iterations: config.iterations,
        resumed_from: first,
        best,
        route_share_last_10: mean(&|r| r.route_share),
        success_rate_last_10: mean(&|r| r.success_rate),
        demonstrated_route: route,
        demonstrations: state.model.demonstrations,
        demonstration_states: state.model.demonstration_states,
        prototypes: state.model.features.prototypes.len(),
        sigma: state.model.features.sigma,
        wall_time_s,
        seconds_per_iteration: wall_time_s / f64::from(done_now.max(1)),
        config: config.clone(),
    })
}

fn save_best(
    files: &IrlFiles,
    state: &IrlState,
    config: &IrlConfig,
    record: &IterationRecord,
    q: &QFunction,
) -> Result<(), IrlRunError> {
    let dir = files.best_dir();
    std::fs::create_dir_all(&dir).map_err(io_at(&dir))?;
    q.save(&dir.join("q.bin"))?;
    let reward = LearnedReward {
        iteration: record.iteration,
        features: state.model.features.clone(),
        theta: RewardWeights(record.theta.clone()),
        goal_bonus: config.soft_q.goal_bonus,
    };
    let path = dir.join("reward.json");
    let json = serde_json::to_vec_pretty(&reward).map_err(|e| io_at(&path)(std::io::Error::other(e)))?;
    write_bytes_atomically(&path, &json).map_err(io_at(&path))
}

/// Maps an I/O error on `path` to [`IrlRunError::Io`] naming the file.
pub(crate) fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> IrlRunError {
    let file = path.display().to_string();
    move |source| IrlRunError::Io { file, source }
}

/// Column names of `iterations.csv`.
const CSV_HEADER: &str = "iteration,learning_rate,episodes,train_steps,gradient_norm,f_pi_std_error_norm,\
success_rate,route_share,mean_wall_contacts,mean_path_length,theta_norm,wall_time_s";

fn write_iterations(files: &IrlFiles, records: &[IterationRecord]) -> Result<(), IrlRunError> {
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    let mut jsonl = String::new();
    let jsonl_path = files.iterations_jsonl();
    let encode_error = |e: serde_json::Error| io_at(&jsonl_path)(std::io::Error::other(e));
    for r in records {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.iteration,
            r.learning_rate,
            r.episodes,
            r.train_steps,
            r.gradient_norm,
            r.f_pi_std_error_norm,
            r.success_rate,
            r.route_share,
            r.mean_wall_contacts,
            r.mean_path_length,
            r.theta_norm,
            r.wall_time_s
        ));
        jsonl.push_str(&serde_json::to_string(r).map_err(encode_error)?);
        jsonl.push('\n');
    }
    let write = |path: PathBuf, text: &str| write_bytes_atomically(&path, text.as_bytes()).map_err(io_at(&path));
    write(files.iterations_csv(), &csv)?;
    write(files.iterations_jsonl(), &jsonl)
}
