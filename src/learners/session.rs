//! A training run as the CLI performs it: episodes with a learning curve,
//! checkpoints that resume exactly, a final greedy evaluation and a summary.
//!
//! Files in the run directory:
//! - `q.bin`: the learned Q-function (see [`crate::qfunction`] for the format);
//! - `curve.csv`: the learning curve, one row per window;
//! - `summary.json`: [`TrainingSummary`];
//! - `checkpoint.json` + `checkpoint-q-<episodes>.bin`: the state to resume
//!   from (removed when the run completes);
//! - `.lock`: the run directory lock (see [`crate::store::lock`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::rollout::{evaluate, EpisodeRecorder, Evaluation};
use super::{train, EpisodeStats, Greedy, Learner, LearningCurve, SarsaConfig, SarsaLambda};
use crate::qfunction::{QFunction, QFunctionError};
use crate::scenario::Scenario;
use crate::store::atomic::write_bytes_atomically;
use crate::store::checkpoint::{Checkpoint, CheckpointError};
use crate::store::lock::{DirLock, LockError};
use crate::store::run_dir::{RunDir, RunFile};
use crate::world::Env;

/// Version of `checkpoint.json`; bumped when its meaning changes.
const CHECKPOINT_VERSION: u32 = 1;

/// Errors of a training run.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// Writing or reading a run file failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A Q-function file problem.
    #[error(transparent)]
    QFunction(#[from] QFunctionError),
    /// Bad settings.
    #[error("invalid training settings: {0}")]
    Config(String),
    /// A checkpoint that cannot be written or resumed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Another run holds the output directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// The Q-function became NaN or infinite; nothing of it is written.
    #[error(
        "training diverged by episode {episode}: the Q-function holds NaN or infinite values (try a smaller alpha, \
         or rewards of smaller magnitude)"
    )]
    Diverged {
        /// Episodes done when it was found.
        episode: u64,
    },
}

/// Settings of one training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingOptions {
    /// Episodes to train.
    pub episodes: u64,
    /// Master seed.
    pub seed: u64,
    /// Episodes per learning-curve window.
    pub window: u64,
    /// Checkpoint interval in episodes (rounded up to whole windows);
    /// 0 disables checkpoints.
    pub checkpoint_every: u64,
    /// Greedy evaluation episodes after training.
    pub eval_episodes: u64,
    /// Episodes summarised as "last window" in the summary.
    pub last_episodes: u64,
    /// Sarsa(lambda) settings.
    pub sarsa: SarsaConfig,
}

impl Default for TrainingOptions {
    fn default() -> Self {
        Self {
            episodes: 20_000,
            seed: 0,
            window: 100,
            checkpoint_every: 2_000,
            eval_episodes: 200,
            last_episodes: 1_000,
            sarsa: SarsaConfig::default(),
        }
    }
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainingSummary {
    /// Algorithm name.
    pub algo: String,
    /// Scenario name.
    pub scenario: String,
    /// Scenario fingerprint (hex).
    pub scenario_fingerprint: String,
    /// Master seed.
    pub seed: u64,
    /// Episodes trained in total.
    pub episodes: u64,
    /// Episode the run resumed from (0 for a fresh run).
    pub resumed_from: u64,
    /// Wall time of this invocation's training, seconds.
    pub wall_time_s: f64,
    /// Environment steps of all the episodes trained (those before a
    /// resume included, so that a resumed run reports what an uninterrupted
    /// one does).
    pub env_steps: u64,
    /// Training steps per second (this invocation).
    pub steps_per_second: f64,
    /// Statistics of the last `last_episodes` training episodes.
    pub last_window: Evaluation,
    /// Greedy evaluation after training.
    pub greedy_evaluation: Evaluation,
    /// Mean path length of successful last-window episodes, metres.
    pub mean_path_length: f64,
    /// Settings used.
    pub options: TrainingOptions,
}

/// What a training checkpoint holds besides the Q-function.
#[derive(Debug, Serialize, Deserialize)]
struct TrainingState {
    options: TrainingOptions,
    curve: LearningCurve,
    recent: Vec<EpisodeRecord>,
    /// Environment steps of the episodes before the checkpoint, so that a
    /// resumed run's summary counts them as an uninterrupted one does
    /// (absent in older checkpoints: counted from the resume on).
    #[serde(default)]
    env_steps: u64,
}

/// The per-episode facts the summary needs, kept for the last episodes.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct EpisodeRecord {
    episode: u64,
    steps: u32,
    total_reward: f64,
    goal: bool,
    wall_contacts: u32,
    path_length: f64,
    route: Option<String>,
    epsilon: f64,
}

impl From<&EpisodeStats> for EpisodeRecord {
    fn from(s: &EpisodeStats) -> Self {
        Self {
            episode: s.episode,
            steps: s.steps,
            total_reward: s.total_reward,
            goal: s.reached_goal(),
            wall_contacts: s.wall_contacts,
            path_length: s.path_length,
            route: s.route.clone(),
            epsilon: s.epsilon,
        }
    }
}

impl From<&EpisodeRecord> for EpisodeStats {
    fn from(r: &EpisodeRecord) -> Self {
        Self {
            episode: r.episode,
            steps: r.steps,
            total_reward: r.total_reward,
            termination: if r.goal { crate::world::Termination::Goal } else { crate::world::Termination::StepLimit },
            wall_contacts: r.wall_contacts,
            path_length: r.path_length,
            route: r.route.clone(),
            epsilon: r.epsilon,
        }
    }
}

/// `q.bin`: the learned Q-function.
pub const Q_FILE: RunFile = RunFile::new("q.bin");
/// `curve.csv`: the learning curve.
pub const CURVE_FILE: RunFile = RunFile::new("curve.csv");
/// `summary.json`: the [`TrainingSummary`].
pub const SUMMARY_FILE: RunFile = RunFile::new("summary.json");

/// Paths of the files in a training run directory.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// The directory.
    pub dir: RunDir,
}

impl RunFiles {
    /// Files under `dir`.
    pub fn new(dir: &Path) -> Self {
        Self { dir: RunDir::new(dir) }
    }
    /// Learned Q-function.
    pub fn q(&self) -> PathBuf {
        self.dir.file(Q_FILE)
    }
    /// Learning curve.
    pub fn curve(&self) -> PathBuf {
        self.dir.file(CURVE_FILE)
    }
    /// Summary.
    pub fn summary(&self) -> PathBuf {
        self.dir.file(SUMMARY_FILE)
    }
    /// Checkpoints of the run.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint::new(self.dir.path(), "train", CHECKPOINT_VERSION)
    }
}

/// Progress callback: (episodes done, total, stats of the last episode).
pub type ProgressFn<'a> = dyn FnMut(u64, u64, &EpisodeStats) + 'a;

/// Trains Sarsa(lambda) on `scenario` into `dir`; with `resume`, continues
/// from the checkpoint there (the result equals an uninterrupted run).
pub fn train_sarsa(
    scenario: &Scenario,
    options: &TrainingOptions,
    dir: &Path,
    resume: bool,
    progress: &mut ProgressFn<'_>,
) -> Result<TrainingSummary, SessionError> {
    options.sarsa.validate().map_err(SessionError::Config)?;
    if options.episodes == 0 {
        return Err(SessionError::Config("episodes must be at least 1".into()));
    }
    let files = RunFiles::new(dir);
    let io = |file: &Path| {
        let file = file.display().to_string();
        move |source| SessionError::Io { file, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    // Held until the run returns: a second run into `dir` fails at once.
    let _lock = DirLock::acquire(dir)?;

    let checkpoint = files.checkpoint();
    let (q, mut curve, first, mut recent, mut env_steps) = if resume {
        let (next_episode, state, q): (u64, TrainingState, QFunction) = checkpoint.load(scenario.fingerprint())?;
        if state.options != *options {
            return Err(SessionError::Checkpoint(CheckpointError::Refused {
                file: checkpoint.state_path().display().to_string(),
                reason: "the training options differ from the checkpointed run's (same --episodes, --seed \
                         and settings are needed)"
                    .into(),
            }));
        }
        q.check_fits(&scenario.q_spec(), &checkpoint.q_path(next_episode).display().to_string())?;
        (q, state.curve, next_episode, state.recent, state.env_steps)
    } else {
        (QFunction::new(&scenario.q_spec()), LearningCurve::new(options.window), 0, Vec::new(), 0)
    };
    let mut learner = SarsaLambda::new(options.sarsa.clone(), q, scenario.routes());
    let mut env = Env::new(&scenario.world());
    let checkpoint_every = round_up(options.checkpoint_every, options.window);

    let started = Instant::now();
    let steps_before = env_steps;
    let mut failure: Option<SessionError> = None;
    let keep = options.last_episodes.max(1) as usize;
    train(&mut learner, &mut env, first, options.episodes, options.seed, |learner, stats| {
        env_steps += u64::from(stats.steps);
        curve.push(stats);
        recent.push(EpisodeRecord::from(stats));
        if recent.len() > keep {
            recent.drain(..recent.len() - keep);
        }
        let done = stats.episode + 1;
        progress(done, options.episodes, stats);
        if failure.is_none() && checkpoint_every > 0 && done % checkpoint_every == 0 && done < options.episodes {
            if !learner.q_function().table().all_finite() {
                failure = Some(SessionError::Diverged { episode: done });
                return;
            }
            let state =
                TrainingState { options: options.clone(), curve: curve.clone(), recent: recent.clone(), env_steps };
            if let Err(e) = checkpoint.save(done, scenario.fingerprint(), &state, learner.q_function()) {
                failure = Some(e.into());
            }
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    if !learner.q_function().table().all_finite() {
        return Err(SessionError::Diverged { episode: options.episodes });
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    curve.finish();

    let routes = scenario.routes();
    let recent_stats: Vec<EpisodeStats> = recent.iter().map(EpisodeStats::from).collect();
    let last_window = Evaluation::from_stats(&recent_stats, &routes);
    let mut recorder = EpisodeRecorder::path_only();
    let greedy_evaluation = evaluate(
        &mut env,
        &routes,
        learner.q_function(),
        &Greedy,
        options.eval_episodes,
        crate::seeds::mix64(options.seed ^ EVALUATION_STREAM),
        &mut recorder,
        |_, _| {},
    );

    learner.q_function().save(&files.q())?;
    curve.write_csv(&files.curve()).map_err(io(&files.curve()))?;
    let summary = TrainingSummary {
        algo: learner.name().into(),
        scenario: scenario.name.clone(),
        scenario_fingerprint: format!("{:016x}", scenario.fingerprint()),
        seed: options.seed,
        episodes: options.episodes,
        resumed_from: first,
        wall_time_s,
        env_steps,
        steps_per_second: (env_steps - steps_before) as f64 / wall_time_s.max(f64::MIN_POSITIVE),
        mean_path_length: last_window.mean_success_path_length,
        last_window,
        greedy_evaluation,
        options: options.clone(),
    };
    let json = serde_json::to_vec_pretty(&summary).map_err(|e| SessionError::Config(e.to_string()))?;
    write_bytes_atomically(&files.summary(), &json).map_err(io(&files.summary()))?;
    // A finished run needs no checkpoint; remove it so `--resume` cannot
    // pick up a stale one.
    checkpoint.remove()?;
    Ok(summary)
}

/// Salt of the evaluation's seed stream.
const EVALUATION_STREAM: u64 = 0xe7a1_0a7e;

fn round_up(value: u64, multiple: u64) -> u64 {
    if value == 0 {
        0
    } else {
        value.div_ceil(multiple.max(1)) * multiple.max(1)
    }
}
