//! The IRL loop (the reference study's Algorithm 1):
//!
//! 1. fit prototypes to the demonstration states and compute `f_demo`;
//! 2. each iteration: learn Soft Q with `R_theta`, estimate `f_pi` (and
//!    success, route share, wall contacts) from rollouts of the soft
//!    policy, and step `theta += lr_i (f_demo - f_pi)`;
//! 3. record every iteration, keep the best one, and checkpoint so that
//!    `--resume` continues bit-identically.
//!
//! [`IrlProblem::iterate`](super::step::IrlProblem::iterate) is one pure
//! iteration; this module is the driver that writes the files and
//! checkpoints around it.
//!
//! Files in the run directory: `model.json` (features and `f_demo`),
//! `iterations.csv` (one row of scalars per iteration), `iterations.jsonl`
//! (the same plus `theta` and `f_pi` vectors), `best/` (`q.bin`,
//! `policy.json`, `reward.json`), `.lock` (the run directory lock), and, while
//! unfinished, the checkpoint files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::config::{IrlConfig, IrlParams};
use super::demonstrations::Demonstrations;
use super::expectations::EpisodeWorld;
use super::features::RewardWeights;
use super::model::{IrlModel, LearnedPolicy, LearnedReward, PolicySettings};
use super::records::{BestIteration, IrlSummary, IterationRecord, PickRule};
use super::solver::SoftQSolver;
use super::step::{IrlProblem, Iteration, StepControl};
use super::IrlError;
use crate::analysis::compare::{DEFAULT_POINTS, DEFAULT_SPEED_WINDOW};
use crate::qfunction::{QFunction, QFunctionError};
use crate::scenario::Scenario;
use crate::store::atomic::write_bytes_atomically;
use crate::store::checkpoint::{Checkpoint, CheckpointError};
use crate::store::lock::{DirLock, LockError};
use crate::store::run_dir::{RunDir, RunFile};
use crate::world::{AgentState, Env, PaceModel};

/// Version of the IRL checkpoint state.
const CHECKPOINT_VERSION: u32 = 1;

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
    /// An [`IterationObserver`] could not measure an iteration.
    #[error("iteration {iteration}: {message}")]
    Observer {
        /// Iteration.
        iteration: u32,
        /// What failed.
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
    #[serde(default)]
    step: StepControl,
    /// [`Demonstrations::fingerprint`] of all the run's demonstrations
    /// (absent in checkpoints written before it was recorded).
    #[serde(default)]
    demonstrations: Option<u64>,
    /// Where the rollouts of f_pi that did not reach the goal stood, over
    /// the iterations so far (what `revisit_stuck` starts episodes from).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    stuck: Vec<AgentState>,
}

impl IrlState {
    /// Checks that a state read from a checkpoint after `step` iterations
    /// fits together and fits states of `state_len` values (a damaged or
    /// hand-edited file would otherwise fail later, or index out of
    /// bounds).
    fn checked(self, step: u64, state_len: usize) -> Result<Self, String> {
        // A pace the reward sees is one more dimension of its states.
        let state_len = state_len + usize::from(self.model.pace.as_ref().is_some_and(PaceModel::in_reward));
        let features = &self.model.features;
        let normaliser = &features.prototypes.normaliser;
        let n = features.len();
        if normaliser.mean.len() != state_len || normaliser.scale.len() != state_len {
            return Err(format!(
                "its state normalisation has {} values, the scenario's states {state_len}",
                normaliser.mean.len()
            ));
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
    state
        .checked(step, state_len)
        .map_err(|reason| CheckpointError::Refused { file: checkpoint.state_path().display().to_string(), reason })?;
    Ok(step)
}

/// `model.json`: the fitted [`IrlModel`].
pub const MODEL_FILE: RunFile = RunFile::new("model.json");
/// `iterations.csv`: one row of scalars per iteration.
pub const ITERATIONS_CSV_FILE: RunFile = RunFile::new("iterations.csv");
/// `iterations.jsonl`: every [`IterationRecord`], one per line.
pub const ITERATIONS_JSONL_FILE: RunFile = RunFile::new("iterations.jsonl");
/// `best/`: the best iteration's [`LearnedPolicy`] and [`LearnedReward`].
pub const BEST_DIR: RunFile = RunFile::new("best");
/// `best/reward.json`: the best iteration's [`LearnedReward`].
pub const REWARD_FILE: RunFile = RunFile::new("reward.json");
/// `irl-finished.json`: the [`IrlSummary`] of a finished loop, so that a
/// study killed after it (in its comparison, summary or report) resumes
/// without running IRL again.
pub const FINISHED_FILE: RunFile = RunFile::new("irl-finished.json");

/// What `irl-finished.json` holds: the summary of the finished loop and
/// what it was run on, checked before a resume reuses it.
#[derive(Debug, Serialize, Deserialize)]
struct FinishedIrl {
    /// [`Scenario::fingerprint`] of the scenario it ran in.
    scenario_fingerprint: u64,
    /// [`Demonstrations::fingerprint`] of all its demonstrations.
    demonstrations: u64,
    /// Its summary, as the uninterrupted run returned it.
    summary: IrlSummary,
}

/// How far the IRL run in a directory got, as `--resume` finds it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IrlProgressOnDisk {
    /// No checkpoint and no finished loop: nothing to resume (a run killed
    /// before its first checkpoint starts again).
    NotStarted,
    /// A checkpoint: the loop resumes from it.
    Checkpointed,
    /// The loop finished (`irl-finished.json`): resuming reads its summary.
    Finished,
}

/// Files of an IRL run directory.
#[derive(Debug, Clone)]
pub struct IrlFiles {
    /// The directory.
    pub dir: RunDir,
}

impl IrlFiles {
    /// The files of the IRL run in `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: RunDir::new(dir) }
    }
    /// `model.json`.
    pub fn model(&self) -> PathBuf {
        self.dir.file(MODEL_FILE)
    }
    /// `iterations.csv`.
    pub fn iterations_csv(&self) -> PathBuf {
        self.dir.file(ITERATIONS_CSV_FILE)
    }
    /// `iterations.jsonl`.
    pub fn iterations_jsonl(&self) -> PathBuf {
        self.dir.file(ITERATIONS_JSONL_FILE)
    }
    /// `best/`.
    pub fn best_dir(&self) -> PathBuf {
        self.dir.file(BEST_DIR)
    }
    /// Checkpoint files.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint::new(self.dir.path(), "irl", CHECKPOINT_VERSION)
    }
    /// `irl-finished.json`.
    pub fn finished(&self) -> PathBuf {
        self.dir.file(FINISHED_FILE)
    }
    /// How far the run in this directory got.
    pub fn progress_on_disk(&self) -> IrlProgressOnDisk {
        if self.finished().is_file() {
            IrlProgressOnDisk::Finished
        } else if self.checkpoint().state_path().is_file() {
            IrlProgressOnDisk::Checkpointed
        } else {
            IrlProgressOnDisk::NotStarted
        }
    }
}

/// Progress callback: (iteration done, total, its record).
pub type IrlProgress<'a> = dyn FnMut(u32, u32, &IterationRecord) + 'a;

/// Looks at every iteration's learned policy while the run goes on: a
/// diagnostic that does not change the run (the study's per-iteration
/// fidelity, which needs each iteration's Q-function, of which the run
/// keeps only the best).
pub trait IterationObserver {
    /// Before the first iteration this invocation runs: `first` is 0 for a
    /// fresh run and the checkpoint's iteration on resume (what was
    /// observed from `first` on is to be observed again).
    fn starting(&mut self, first: u32) -> Result<(), IrlRunError>;
    /// After iteration `record.iteration` of the run fitted as `model`, with
    /// its Q-function acting as `settings` say, before the run checkpoints
    /// past it.
    fn iterated(
        &mut self,
        model: &IrlModel,
        record: &IterationRecord,
        q: &QFunction,
        settings: &PolicySettings,
    ) -> Result<(), IrlRunError>;
}

/// Runs IRL on `scenario` from `demos` into `dir` (or resumes there).
pub fn run_irl(
    scenario: &Scenario,
    demos: &Demonstrations,
    params: &IrlParams,
    dir: &Path,
    resume: bool,
    progress: &mut IrlProgress<'_>,
) -> Result<IrlSummary, IrlRunError> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    // Held until the run returns: a second run into `dir` fails at once.
    let lock = DirLock::acquire(dir)?;
    run_irl_locked(&lock, scenario, demos, params, resume, progress, None)
}

/// [`run_irl`] in the directory of `lock`, which the caller holds (the
/// study keeps it across the baseline and the final comparison as well):
/// the checkpointed driver around [`IrlProblem::iterate`]; `observer`, when
/// given, sees every iteration's policy.
pub fn run_irl_locked(
    lock: &DirLock,
    scenario: &Scenario,
    demos: &Demonstrations,
    params: &IrlParams,
    resume: bool,
    progress: &mut IrlProgress<'_>,
    mut observer: Option<&mut dyn IterationObserver>,
) -> Result<IrlSummary, IrlRunError> {
    let config = params.config();
    let dir = lock.dir();
    let files = IrlFiles::new(dir);
    lock.remove_stale_temp_files(&files.best_dir())?;
    let checkpoint = files.checkpoint();
    let q_spec = scenario.q_spec();
    let fingerprint = q_spec.scenario_fingerprint;

    if resume && files.progress_on_disk() == IrlProgressOnDisk::Finished {
        let summary = read_finished(&files, config, fingerprint, demos.fingerprint())?;
        // A kill between writing the summary and removing the checkpoint
        // leaves both.
        checkpoint.remove()?;
        return Ok(summary);
    }
    // A new run: a finished loop of an earlier run in this directory is
    // not this one's.
    remove_if_present(&files.finished())?;

    // The split is drawn from the seed, so a resumed run holds out the same
    // demonstrations.
    let (fitted, held_out) = demos.split(config.holdout, config.seed);
    let (mut state, checkpointed_q, first) = if resume {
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
        if state.demonstrations.is_some_and(|recorded| recorded != demos.fingerprint()) {
            return Err(CheckpointError::Refused {
                file: checkpoint.state_path().display().to_string(),
                reason: "the demonstrations differ from the checkpointed run's (another --demos file, or the \
                         same file changed)"
                    .into(),
            }
            .into());
        }
        (state, Some(q), next as u32)
    } else {
        let model = IrlModel::fit(&fitted, held_out.len(), params)?;
        let json = serde_json::to_vec_pretty(&model).map_err(|e| io_at(&files.model())(std::io::Error::other(e)))?;
        write_bytes_atomically(&files.model(), &json).map_err(io_at(&files.model()))?;
        let theta = RewardWeights::zeros(model.features.len());
        (
            IrlState {
                config: config.clone(),
                model,
                theta,
                records: Vec::new(),
                best: None,
                step: StepControl::default(),
                demonstrations: Some(demos.fingerprint()),
                stuck: Vec::new(),
            },
            None,
            0,
        )
    };
    // With the pace a state dimension, the learned Q-function has one more.
    let q_spec = q_spec.for_pace(state.model.pace.as_ref());
    let q = match checkpointed_q {
        Some(q) => {
            q.check_fits(&q_spec, &checkpoint.q_path(u64::from(first)).display().to_string())?;
            q
        }
        None => QFunction::filled(&q_spec, config.soft_q.initial_value()),
    };
    let started = Instant::now();
    let solver =
        SoftQSolver { config: config.soft_q.clone(), early_stop: config.early_stop.clone(), routes: scenario.routes() };
    // With paces, the walkers sense their speed against them: the
    // demonstrations against their own, the simulated ones against a drawn
    // one.
    let pace = state.model.pace.as_ref();
    let (fitted, held_out) = (fitted.sensed_by(pace), held_out.sensed_by(pace));
    let world = EpisodeWorld::new(scenario, config.episode_start, &fitted).with_pace(pace);
    let held_out_world = (config.walk_score_held_out_starts && !held_out.demos.is_empty())
        .then(|| EpisodeWorld::new(scenario, config.episode_start, &held_out).with_pace(pace));
    // Resampled as the comparison resamples paths.
    let held_out_shape = held_out.shape_reference(DEFAULT_POINTS);
    let pick = PickRule::of(config, held_out.mean_path_length_relative_error());
    // Speeds over the comparison's window, the paths one position per step.
    let held_out_speeds = held_out.speed_reference(scenario.simulation.dt, DEFAULT_SPEED_WINDOW);
    // Only the forward learner starts exploring; f_pi's rollouts start as
    // `world` says.
    let training = world.world.clone().balancing_starts(config.start_balance_radius).exploring(
        &fitted.visited(),
        config.exploring_starts,
        config.exploring_radius,
    );
    let mut env = Env::new(&training);
    let fresh = || QFunction::filled(&q_spec, config.soft_q.initial_value());
    // Only the step control rejects steps, so only it needs a copy kept.
    let mut warm = WarmStart::new(q, config.warm_start, config.adaptive_step);
    if let Some(observer) = observer.as_deref_mut() {
        observer.starting(first)?;
    }
    for i in first..config.iterations {
        if config.revisit_stuck > 0.0 && !state.stuck.is_empty() {
            env = Env::new(&training.clone().revisiting(&state.stuck, config.revisit_stuck));
        }
        let start_q = warm.start(fresh);
        let problem = IrlProblem {
            world: &world,
            params,
            model: &state.model,
            fitted: &fitted,
            held_out: &held_out,
            held_out_shape: held_out_shape.as_ref(),
            held_out_speeds: held_out_speeds.as_ref(),
            held_out_world: held_out_world.as_ref(),
        };
        let Iteration { record, learned, accepted, stuck } =
            problem.iterate(i, &solver, &mut env, start_q, &mut state.theta, &mut state.step)?;
        if config.revisit_stuck > 0.0 {
            state.stuck.extend(stuck);
        }
        if state.best.as_ref().is_none_or(|b| b.better(&record, &state.records, pick)) {
            save_best(&files, &state.model, params, &record, &learned)?;
            state.best = Some(BestIteration::of(&record));
        }
        if let Some(observer) = observer.as_deref_mut() {
            observer.iterated(&state.model, &record, &learned, &policy_settings(&state.model, params, &record))?;
        }
        progress(i + 1, config.iterations, &record);
        state.records.push(record);
        write_iterations(&files, &state.records)?;
        warm.finish(learned, accepted);
        if i + 1 < config.iterations {
            if let Some(next_start) = warm.accepted() {
                checkpoint.save(u64::from(i + 1), fingerprint, &state, next_start)?;
            }
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let tail = &state.records[state.records.len().saturating_sub(10)..];
    let mean = |f: &dyn Fn(&IterationRecord) -> f64| tail.iter().map(f).sum::<f64>() / tail.len().max(1) as f64;
    let best = state.best.clone().ok_or_else(|| IrlError::Config("no iteration completed".into()))?;
    let done_now = config.iterations - first;
    let summary = IrlSummary {
        scenario: scenario.name.clone(),
        iterations: config.iterations,
        resumed_from: first,
        best,
        route_share_last_10: mean(&|r| r.route_share),
        success_rate_last_10: mean(&|r| r.success_rate),
        pick_tolerance: held_out.mean_path_length().map(|_| pick.tolerance),
        demonstrated_route: state.model.demonstrated_route.clone(),
        demonstrations: state.model.demonstrations,
        demonstration_states: state.model.demonstration_states,
        prototypes: state.model.features.prototypes.len(),
        sigma: state.model.features.sigma,
        wall_time_s,
        seconds_per_iteration: wall_time_s / f64::from(done_now.max(1)),
        config: config.clone(),
    };
    // The summary first, then the checkpoint goes: a kill between the two
    // leaves both, and resume takes the finished loop.
    let finished = FinishedIrl {
        scenario_fingerprint: fingerprint,
        demonstrations: demos.fingerprint(),
        summary: summary.clone(),
    };
    let path = files.finished();
    let json = serde_json::to_vec_pretty(&finished).map_err(|e| io_at(&path)(std::io::Error::other(e)))?;
    write_bytes_atomically(&path, &json).map_err(io_at(&path))?;
    checkpoint.remove()?;
    Ok(summary)
}

/// Reads `irl-finished.json` and checks that it is the loop asked for:
/// the same scenario, settings and demonstrations.
fn read_finished(
    files: &IrlFiles,
    config: &IrlConfig,
    scenario_fingerprint: u64,
    demonstrations: u64,
) -> Result<IrlSummary, IrlRunError> {
    let path = files.finished();
    let refuse = |reason: String| CheckpointError::Refused { file: path.display().to_string(), reason };
    let bytes = std::fs::read(&path).map_err(io_at(&path))?;
    let finished: FinishedIrl =
        serde_json::from_slice(&bytes).map_err(|e| refuse(format!("not a finished IRL run: {e}")))?;
    if finished.scenario_fingerprint != scenario_fingerprint {
        return Err(refuse("it belongs to another scenario".into()).into());
    }
    if finished.summary.config != *config {
        return Err(refuse("the IRL settings differ from the finished run's".into()).into());
    }
    if finished.demonstrations != demonstrations {
        return Err(refuse(
            "the demonstrations differ from the finished run's (another --demos file, or the same file changed)".into(),
        )
        .into());
    }
    Ok(finished.summary)
}

/// Removes `path` unless it is absent.
fn remove_if_present(path: &Path) -> Result<(), IrlRunError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_at(path)(e)),
        _ => Ok(()),
    }
}

/// Where each iteration's forward solve starts: with a warm start, from the
/// Q-function of the last accepted reward weights (a rejected step goes
/// back to those weights, and the Q-function trained for the weights it
/// gives up is no start for them: measured on HERMES bo-360-050-050, going
/// on from it left the fit's log-likelihood at -6 to -13 per step where the
/// accepted weights had scored -4.2); without, from a fresh one.
#[derive(Debug)]
struct WarmStart {
    /// The accepted Q-function; `None` only between `start` and `finish`
    /// when it was moved into the solve.
    accepted: Option<QFunction>,
    warm: bool,
    /// Keep a copy for a step that may be rejected (with the step control);
    /// otherwise every step is accepted and the Q-function is moved.
    keep: bool,
}

impl WarmStart {
    /// Starting from `q` (the first iteration's start, or the checkpoint's).
    fn new(q: QFunction, warm: bool, keep: bool) -> Self {
        Self { accepted: Some(q), warm, keep }
    }

    /// The next solve's start: the accepted Q-function (a copy when a
    /// rejected step may need it again), or `fresh()` without warm starts.
    fn start(&mut self, fresh: impl FnOnce() -> QFunction) -> QFunction {
        match (self.warm, self.keep) {
            (true, true) => self.accepted.clone(),
            (true, false) => self.accepted.take(),
            (false, _) => None,
        }
        .unwrap_or_else(fresh)
    }

    /// Records an iteration's learned Q-function and whether its weights
    /// were accepted.
    fn finish(&mut self, learned: QFunction, accepted: bool) {
        if accepted || self.accepted.is_none() {
            self.accepted = Some(learned);
        }
    }

    /// The Q-function of the last accepted weights (what a checkpoint
    /// resumes from).
    fn accepted(&self) -> Option<&QFunction> {
        self.accepted.as_ref()
    }
}

/// Writes the best iteration so far into `best/`: its learned policy (the
/// Q-function and the temperature it acts with) and its reward.
fn save_best(
    files: &IrlFiles,
    model: &IrlModel,
    params: &IrlParams,
    record: &IterationRecord,
    q: &QFunction,
) -> Result<(), IrlRunError> {
    let dir = files.best_dir();
    std::fs::create_dir_all(&dir).map_err(io_at(&dir))?;
    LearnedPolicy::save(&dir, q, &policy_settings(model, params, record))?;
    let reward = LearnedReward {
        iteration: record.iteration,
        features: model.features.clone(),
        theta: RewardWeights(record.theta.clone()),
        goal_bonus: params.goal_bonus(),
    };
    let path = dir.join(REWARD_FILE.name());
    let json = serde_json::to_vec_pretty(&reward).map_err(|e| io_at(&path)(std::io::Error::other(e)))?;
    write_bytes_atomically(&path, &json).map_err(io_at(&path))
}

/// How the Q-function of `record`'s iteration acts.
fn policy_settings(model: &IrlModel, params: &IrlParams, record: &IterationRecord) -> PolicySettings {
    PolicySettings { iteration: record.iteration, temperature: params.temperature(), pace: model.pace.clone() }
}

/// `rows` as the text of the JSON-lines file `path`, one value per line.
pub(crate) fn json_lines<T: Serialize>(rows: &[T], path: &Path) -> Result<String, IrlRunError> {
    let mut text = String::new();
    for row in rows {
        text.push_str(&serde_json::to_string(row).map_err(|e| io_at(path)(std::io::Error::other(e)))?);
        text.push('\n');
    }
    Ok(text)
}

/// Maps an I/O error on `path` to [`IrlRunError::Io`] naming the file.
pub(crate) fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> IrlRunError {
    let file = path.display().to_string();
    move |source| IrlRunError::Io { file, source }
}

/// Column names of `iterations.csv`.
const CSV_HEADER: &str = "iteration,learning_rate,episodes,train_steps,gradient_norm,f_pi_std_error_norm,\
success_rate,route_share,mean_wall_contacts,mean_path_length,theta_norm,wall_time_s,fit_log_likelihood,\
holdout_log_likelihood,holdout_walk_score,holdout_procrustes,holdout_speed_ks";

/// An optional number as a CSV field (empty when absent).
fn optional(value: Option<f64>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

fn write_iterations(files: &IrlFiles, records: &[IterationRecord]) -> Result<(), IrlRunError> {
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    let jsonl_path = files.iterations_jsonl();
    let jsonl = json_lines(records, &jsonl_path)?;
    for r in records {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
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
            r.wall_time_s,
            optional(r.fit_log_likelihood),
            optional(r.holdout_log_likelihood),
            optional(r.holdout_walk_score),
            optional(r.holdout_procrustes),
            optional(r.holdout_speed_ks)
        ));
    }
    let write = |path: PathBuf, text: &str| write_bytes_atomically(&path, text.as_bytes()).map_err(io_at(&path));
    write(files.iterations_csv(), &csv)?;
    write(files.iterations_jsonl(), &jsonl)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn a_rejected_step_warm_starts_from_the_last_accepted_q_function() {
        let spec = Scenario::default_maze().unwrap().q_spec();
        let filled = |v: f32| QFunction::filled(&spec, f64::from(v));
        let value = |q: &QFunction| q.table().value(&[0], 0);
        let mut warm = WarmStart::new(filled(1.0), true, true);
        assert_eq!(value(&warm.start(|| filled(9.0))), value(&filled(1.0)));
        warm.finish(filled(2.0), true);
        assert_eq!(value(&warm.start(|| filled(9.0))), value(&filled(2.0)), "accepted: the next start is its Q");
        warm.finish(filled(3.0), false);
        assert_eq!(value(&warm.start(|| filled(9.0))), value(&filled(2.0)), "rejected: back to the accepted Q");
        assert_eq!(value(warm.accepted().unwrap()), value(&filled(2.0)), "and the checkpoint resumes from it");
        warm.finish(filled(4.0), false);
        assert_eq!(value(&warm.start(|| filled(9.0))), value(&filled(2.0)), "rejected twice: still the accepted Q");
        let mut cold = WarmStart::new(filled(1.0), false, true);
        assert_eq!(value(&cold.start(|| filled(9.0))), value(&filled(9.0)), "no warm start: a fresh Q every time");
        // Without the step control every step is accepted: the Q-function
        // moves from one solve to the next, and the checkpoint gets it.
        let mut moved = WarmStart::new(filled(1.0), true, false);
        assert_eq!(value(&moved.start(|| filled(9.0))), value(&filled(1.0)));
        moved.finish(filled(2.0), true);
        assert_eq!(value(moved.accepted().unwrap()), value(&filled(2.0)));
        assert_eq!(value(&moved.start(|| filled(9.0))), value(&filled(2.0)));
    }
}
