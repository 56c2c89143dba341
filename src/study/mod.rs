//! The study as a library type: the Sarsa(lambda) baseline, inverse RL
//! from demonstrations, and the comparison of both on fresh rollouts, with
//! `summary.json` and the run directory they leave.
//!
//! [`Study::new`] checks a [`StudyConfig`] and loads the scenario and the
//! demonstrations; [`Study::run`] trains and compares into a directory,
//! reporting progress as [`StudyEvent`]s (the library never prints); and
//! [`StudyRun::open`] reads a finished study back, for the report, the
//! rerun view and the comparisons.

pub mod analysis;
pub mod config;
pub mod criteria;
pub mod crossval;
pub mod demonstrations;
pub mod fidelity;
pub mod files;
pub mod iterations;
pub mod paths;
pub mod summary;

use std::path::{Path, PathBuf};

pub use analysis::{AnalysisConfig, FidelityMeasures, Headline, StudyAnalysis, StudyAnalysisError, StudyResults};
pub use config::{BaselineConfig, Protocol, StudyConfig, DEFAULT_DEMOS};
pub use criteria::{criteria_names, Criterion, FidelityCriteria, FidelityOutcome};
pub use crossval::{CrossValidation, CrossValidationEvent, CrossValidationSummary, FoldOutcome};
pub use demonstrations::{read_demonstrations, ReplayedDemonstrations, SelectedTraces, EMBEDDED_DEMOS_MCAP};
pub use fidelity::Fidelity;
pub use files::StudyFiles;
pub use iterations::{read_iteration_fidelity, FidelityObserver, IterationFidelity, ITERATION_FIDELITY_FILE};
pub use summary::StudySummary;

use crate::demos::replay::ReplayError;
use crate::irl::{
    compare_returns, run_irl_locked, Demonstrations, EpisodeStart, EpisodeWorld, HoldOut, IrlError, IrlModel,
    IrlParams, IrlProgressOnDisk, IrlRunError, IterationObserver, IterationRecord, LearnedPolicy, LearnedReward,
    Prototypes, ReturnComparison, ReturnsConfig,
};
use crate::learners::rollout::record_episodes;
use crate::learners::session::{train_sarsa, RunFiles, SessionError, TrainingOptions, TrainingSummary};
use crate::learners::{Evaluation, Greedy, Policy};
use crate::qfunction::{QFunction, QFunctionError};
use crate::scenario::{Scenario, ScenarioError};
use crate::seeds::mix64;
use crate::store::lock::{DirLock, LockError};
use crate::store::mcap::{read_trajectories, McapError, Scene, TrajectorySetMeta, TrajectoryWriter};
use crate::trajectory::select::FilterError;
use crate::trajectory::TrajectorySet;
use crate::world::Env;

/// Salt of the comparison's seed stream.
const COMPARE_STREAM: u64 = 0xc0_3a_7e;

/// Seed of the comparison rollouts of a study with master seed `seed`.
pub fn compare_seed(seed: u64) -> u64 {
    mix64(seed ^ COMPARE_STREAM)
}

/// Label of the baseline's comparison rollouts.
pub const BASELINE_LABEL: &str = "Sarsa(lambda) baseline, greedy policy";

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A study config that cannot be used.
    #[error("{file}: {message}")]
    Config {
        /// The config file (or the flag).
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {file}: {source}")]
    Read {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("writing {file}: {source}")]
    Write {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The directory holds no study.
    #[error("reading {file} (is it a `pedirl irl` or `pedirl run` directory?): {source}")]
    NotAStudy {
        /// `summary.json`.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A study file that does not parse.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// The scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The embedded default scenario does not load (a build defect).
    #[error("the embedded default scenario is invalid: {0}")]
    DefaultScenario(ScenarioError),
    /// A trajectory file (boxed: the error is large).
    #[error(transparent)]
    Mcap(Box<McapError>),
    /// The demonstrations file does not exist.
    #[error(
        "demonstrations {file}{place}: {source}; `data/maze-demos.mcap` names the shipped maze demonstrations \
         from any directory (the default of `run` and `irl`), other demonstrations are a pedirl MCAP file from \
         `pedirl import` or `pedirl demos synth`"
    )]
    MissingDemonstrations {
        /// The file asked for.
        file: String,
        /// For a relative path, " (in DIR)" naming the working directory.
        place: String,
        /// Cause (not found).
        source: std::io::Error,
    },
    /// The scenario's `[demo_selection]` cannot be applied.
    #[error("invalid [demo_selection] in the scenario (selecting from {file}): {source}")]
    Selection {
        /// The demonstrations file.
        file: String,
        /// Cause.
        source: FilterError,
    },
    /// No trace passes the selection.
    #[error("none of the {total} traces in {file} passes the scenario's [demo_selection]")]
    NoneSelected {
        /// Traces in the file.
        total: usize,
        /// The file.
        file: String,
    },
    /// Replaying the demonstrations failed.
    #[error("replaying {file}: {source}")]
    Replay {
        /// The demonstrations file.
        file: String,
        /// Cause.
        source: ReplayError,
    },
    /// The output folder holds a baseline trained with other settings (say
    /// another seed): reusing it would mix two studies in one folder.
    #[error(
        "{dir}: holds a baseline trained with other settings ({what}); use a new --out, or --baseline DIR to \
         reuse it on purpose"
    )]
    BaselineMismatch {
        /// The baseline folder.
        dir: String,
        /// What differs, e.g. "seed 0, asked for 1".
        what: String,
    },
    /// Nothing to learn from.
    #[error("demonstrations {file}: {source}")]
    Demonstrations {
        /// The demonstrations file.
        file: String,
        /// Cause.
        source: IrlError,
    },
    /// IRL settings or model.
    #[error(transparent)]
    Irl(#[from] IrlError),
    /// The IRL run.
    #[error(transparent)]
    IrlRun(#[from] IrlRunError),
    /// The baseline's training.
    #[error(transparent)]
    Baseline(#[from] SessionError),
    /// A Q-function file.
    #[error(transparent)]
    QFunction(#[from] QFunctionError),
    /// Another run holds the directory.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// `--resume` into a directory that does not exist.
    #[error("{dir}: nothing to resume (no such directory); start the study without --resume")]
    NothingToResume {
        /// The output directory.
        dir: String,
    },
    /// No baseline Q-function where the study says it is.
    #[error("no baseline Q-function: neither {recorded} (the run's baseline_dir) nor {local} exists")]
    NoBaseline {
        /// The recorded baseline directory's q.bin.
        recorded: String,
        /// The other places looked in (the recorded directory relative to
        /// the run's, `RUN_DIR/baseline/q.bin`).
        local: String,
    },
    /// Writing comparison rollouts failed.
    #[error("writing {file}: {source}")]
    Rollouts {
        /// The MCAP file.
        file: String,
        /// Cause.
        source: Box<McapError>,
    },
}

impl From<McapError> for StudyError {
    fn from(e: McapError) -> Self {
        Self::Mcap(Box::new(e))
    }
}

impl StudyError {
    fn parse(path: &Path, message: String) -> Self {
        Self::Parse { file: path.display().to_string(), message }
    }
}

/// What a running study reports, in order.
#[derive(Debug, Clone, Copy)]
pub enum StudyEvent<'a> {
    /// The baseline already trained in `dir` is used.
    BaselineReused {
        /// Its directory.
        dir: &'a Path,
    },
    /// The baseline's training starts (or goes on from its checkpoint).
    BaselineStarted {
        /// Episodes to train.
        episodes: u64,
        /// Where.
        dir: &'a Path,
        /// True when it resumes from the checkpoint of an interrupted run.
        resumed: bool,
    },
    /// Baseline episodes done (every 100 episodes).
    BaselineProgress {
        /// Episodes done.
        done: u64,
    },
    /// The baseline's training ended.
    BaselineFinished,
    /// The IRL loop of an interrupted study had finished: its results in
    /// `dir` are used, and the study goes on with the comparison.
    IrlReused {
        /// The run directory.
        dir: &'a Path,
    },
    /// The IRL loop starts.
    IrlStarted {
        /// Iterations.
        iterations: u32,
    },
    /// An IRL iteration finished.
    Iteration {
        /// Iterations done.
        done: u32,
        /// Its record.
        record: &'a IterationRecord,
    },
    /// The IRL loop ended.
    IrlFinished,
    /// Comparison rollouts of one policy start.
    RolloutsStarted {
        /// Rollouts.
        total: u64,
    },
    /// A comparison rollout finished.
    Rollout,
    /// Comparison rollouts of one policy ended.
    RolloutsFinished,
}

/// A study ready to run: checked settings, the scenario, and the replayed
/// demonstrations.
#[derive(Debug)]
pub struct Study {
    config: StudyConfig,
    params: IrlParams,
    scenario: Scenario,
    demos: ReplayedDemonstrations,
    demonstrations: Demonstrations,
}

impl Study {
    /// Checks `config` and loads its scenario and demonstrations. With
    /// `resume`, the prototype count is not checked again (the run's model
    /// is in its checkpoint).
    pub fn new(config: StudyConfig, resume: bool) -> Result<Self, StudyError> {
        let scenario = load_scenario(config.scenario.as_deref())?;
        let params = config.irl_params()?;
        let demos_path = config.demos_path();
        let demos = ReplayedDemonstrations::load(&scenario, &demos_path)?;
        let demonstrations = demos.demonstrations(&scenario);
        // Fail on impossible settings before anything is trained or written.
        let file = demos_path.display().to_string();
        if demonstrations.is_empty() {
            return Err(StudyError::Demonstrations { file, source: IrlError::NoDemonstrations });
        }
        check_folds(params.holdout, &demonstrations, &file)?;
        if !resume {
            let states: Vec<_> = demonstrations.all_states().copied().collect();
            Prototypes::check_count(&states, params.prototypes.count)
                .map_err(|source| StudyError::Demonstrations { file: file.clone(), source })?;
        }
        Ok(Self { config, params, scenario, demos, demonstrations })
    }

    /// The same study holding out `holdout` instead (and using the
    /// baseline trained in `baseline`, when given): one fold of a
    /// cross-validation.
    pub fn with_hold_out(&self, holdout: HoldOut, baseline: Option<PathBuf>) -> Result<Self, StudyError> {
        let mut config = self.config.clone();
        config.irl.holdout = holdout;
        if let Some(dir) = baseline {
            config.baseline.dir = Some(dir);
        }
        let params = config.irl_params()?;
        check_folds(params.holdout, &self.demonstrations, &config.demos_path().display().to_string())?;
        Ok(Self {
            config,
            params,
            scenario: self.scenario.clone(),
            demos: self.demos.clone(),
            demonstrations: self.demonstrations.clone(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &StudyConfig {
        &self.config
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The demonstrations as read and replayed (with their notes).
    pub fn demonstrations(&self) -> &ReplayedDemonstrations {
        &self.demos
    }

    /// The demonstrations IRL learns from (and holds out from).
    pub fn irl_demonstrations(&self) -> &Demonstrations {
        &self.demonstrations
    }

    /// Trains the baseline (or reuses it), runs IRL and compares both on
    /// fresh rollouts into `out`, holding its lock throughout (returned, so
    /// that later steps into `out` stay covered); writes `summary.json`
    /// without a headline.
    pub fn run(
        &self,
        out: &Path,
        resume: bool,
        on_event: &mut dyn FnMut(StudyEvent<'_>),
    ) -> Result<(StudySummary, DirLock), StudyError> {
        let scenario = &self.scenario;
        let files = StudyFiles::new(out);
        if resume && !out.is_dir() {
            return Err(StudyError::NothingToResume { dir: out.display().to_string() });
        }
        std::fs::create_dir_all(out).map_err(|source| StudyError::Write { file: out.display().to_string(), source })?;
        let lock = DirLock::acquire(out)?;
        // Where an interrupted study stopped: in the baseline (its own
        // checkpoint, in `baseline/`), in the IRL loop (`checkpoint.json`),
        // or after it (`irl-finished.json`: the comparison, summary and
        // report are redone, IRL is not).
        let irl_progress = if resume { files.irl().progress_on_disk() } else { IrlProgressOnDisk::NotStarted };
        if irl_progress == IrlProgressOnDisk::Checkpointed {
            // Refuse a checkpoint of another scenario or version before the
            // baseline is trained (the state itself is checked by the run).
            files
                .irl()
                .checkpoint()
                .load::<serde_json::Value, QFunction>(scenario.fingerprint())
                .map_err(IrlRunError::from)?;
        }

        let baseline_dir = match &self.config.baseline.dir {
            Some(dir) => dir.clone(),
            None => {
                let dir = files.baseline_dir();
                let options = &self.config.baseline.training;
                if reusable_baseline(&dir, options)? {
                    on_event(StudyEvent::BaselineReused { dir: &dir });
                } else {
                    // A baseline killed after its first checkpoint goes on
                    // from it; one killed before starts again.
                    let resumed = resume && RunFiles::new(&dir).checkpoint().state_path().is_file();
                    on_event(StudyEvent::BaselineStarted { episodes: options.episodes, dir: &dir, resumed });
                    train_sarsa(scenario, options, &dir, resumed, &mut |done, _, _| {
                        if done % 100 == 0 {
                            on_event(StudyEvent::BaselineProgress { done });
                        }
                    })?;
                    on_event(StudyEvent::BaselineFinished);
                }
                dir
            }
        };
        let baseline_q = load_q(scenario, &baseline_dir.join(files::BASELINE_Q_FILE.name()))?;

        if irl_progress == IrlProgressOnDisk::Finished {
            on_event(StudyEvent::IrlReused { dir: out });
        } else {
            on_event(StudyEvent::IrlStarted { iterations: self.params.iterations });
        }
        let resume_irl = irl_progress != IrlProgressOnDisk::NotStarted;
        // The comparison rollouts start where the learned pedestrian's
        // episodes start (with demonstrated starts: the first states of all
        // demonstrations).
        let world = EpisodeWorld::new(scenario, self.params.episode_start, &self.demonstrations);
        let seed = compare_seed(self.config.seed);
        let rollouts = self.config.compare_rollouts;
        let real = if self.config.iteration_fidelity {
            Some(SelectedTraces::read(scenario, &self.config.demos_path())?)
        } else {
            None
        };
        let mut observer = real.as_ref().map(|real| {
            let path = files.dir.file(ITERATION_FIDELITY_FILE);
            FidelityObserver::new(scenario, &world, &real.set, rollouts, seed, path)
        });
        let irl = run_irl_locked(
            &lock,
            scenario,
            &self.demonstrations,
            &self.params,
            resume_irl,
            &mut |done, _, record| on_event(StudyEvent::Iteration { done, record }),
            observer.as_mut().map(|o| o as &mut dyn IterationObserver),
        )
        .map_err(|e| match e {
            // Fitting the model (K-means on the demonstrations' states)
            // failed: name the demonstrations file.
            IrlRunError::Irl(
                source @ (IrlError::TooManyPrototypes { .. } | IrlError::NoDemonstrations | IrlError::KMeans(_)),
            ) => StudyError::Demonstrations { file: self.config.demos_path().display().to_string(), source },
            other => other.into(),
        })?;
        on_event(StudyEvent::IrlFinished);

        // Compare on fresh rollouts: the baseline acts greedily from the
        // scenario's start rule it was trained from, the IRL pedestrian
        // with its soft policy from `world`; both sets of rollouts are kept
        // as MCAP for analysis and replay.
        let rule = EpisodeWorld::new(scenario, EpisodeStart::Scenario, &self.demonstrations);
        std::fs::create_dir_all(files.baseline_dir())
            .map_err(|source| StudyError::Write { file: files.baseline_dir().display().to_string(), source })?;
        let baseline = record_rollouts(
            scenario,
            &rule,
            &baseline_q,
            &Greedy,
            BASELINE_LABEL,
            rollouts,
            seed,
            &files.baseline_rollouts(),
            on_event,
        )?;
        let learned = LearnedPolicy::load(&files.irl().best_dir(), &scenario.q_spec())?;
        let world = world.with_pace(learned.settings.pace.as_ref());
        let temperature = learned.settings.temperature;
        let (fitted, held_out) = self.demonstrations.split(self.params.holdout, self.params.seed);
        let iteration_0 = files.irl().load_records()?.first().and_then(|r| r.holdout_log_likelihood);
        // The learned pedestrian reads the demonstrations against the
        // walkers' paces, as it learned them; the baseline plainly.
        let pace = learned.settings.pace.as_ref();
        let fidelity = (!held_out.is_empty()).then(|| {
            let (sensed_fitted, sensed_held_out) = (fitted.sensed_by(pace), held_out.sensed_by(pace));
            let irl = (&learned.q, temperature, learned.settings.iteration);
            Fidelity::measure(&sensed_fitted, &sensed_held_out, irl, &baseline_q, &held_out, iteration_0)
        });
        let irl_best = record_rollouts(
            scenario,
            &world,
            &learned.q,
            &learned.policy(),
            &format!("IRL best policy, soft policy T = {temperature}"),
            rollouts,
            seed,
            &files.irl_rollouts(),
            on_event,
        )?;

        let summary = StudySummary {
            irl,
            baseline,
            irl_best,
            demonstrations: self.demonstrations.len(),
            flagged_demonstrations: self.demos.flagged(),
            baseline_dir: baseline_dir.display().to_string(),
            baseline_from_run: relative_to(&baseline_dir, out),
            scenario_file: self.config.scenario.as_ref().map(|p| p.display().to_string()),
            demos_file: self.config.demos_path().display().to_string(),
            fidelity,
            headline: None,
        };
        summary.write(&files.summary())?;
        Ok((summary, lock))
    }
}

/// Refuses a fold hold-out with more folds than demonstrations (a fold
/// would hold out none).
fn check_folds(holdout: HoldOut, demonstrations: &Demonstrations, file: &str) -> Result<(), StudyError> {
    match holdout {
        HoldOut::Fold { folds, .. } if folds > demonstrations.len() => Err(StudyError::Demonstrations {
            file: file.to_string(),
            source: IrlError::TooManyFolds { folds, demonstrations: demonstrations.len() },
        }),
        _ => Ok(()),
    }
}

/// Loads the scenario file at `path` (or, for a bare name, the shipped
/// scenario of that name), or the embedded default maze without one.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario, StudyError> {
    match path {
        Some(p) => Ok(Scenario::load_file_or_shipped(p)?),
        None => Scenario::default_maze().map_err(StudyError::DefaultScenario),
    }
}

/// Loads a Q-function and checks that it fits the scenario.
pub fn load_q(scenario: &Scenario, path: &Path) -> Result<QFunction, StudyError> {
    Ok(QFunction::load_fitting(path, &scenario.q_spec())?)
}

/// Rolls `policy` out `episodes` times in `world` into the MCAP file `out`
/// (with the scenario's scene for Foxglove); returns the evaluation.
#[allow(clippy::too_many_arguments)]
fn record_rollouts(
    scenario: &Scenario,
    world: &EpisodeWorld,
    q: &QFunction,
    policy: &dyn Policy,
    label: &str,
    episodes: u64,
    seed: u64,
    out: &Path,
    on_event: &mut dyn FnMut(StudyEvent<'_>),
) -> Result<Evaluation, StudyError> {
    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    let meta = TrajectorySetMeta {
        frame_rate: Some(1.0 / scenario.simulation.dt),
        description: format!("pedirl rollouts on `{}`: {label}", scenario.name),
    };
    let rollouts_error = |source| StudyError::Rollouts { file: out.display().to_string(), source: Box::new(source) };
    let mut writer = TrajectoryWriter::create(out, meta, Some(&scene))?;
    let mut env = Env::new(&world.world);
    on_event(StudyEvent::RolloutsStarted { total: episodes });
    let evaluation = record_episodes(
        &mut env,
        &world.routes,
        q,
        policy,
        episodes,
        seed,
        label,
        |t| writer.write_trajectory(&t),
        |_| on_event(StudyEvent::Rollout),
    )
    .map_err(rollouts_error)?;
    on_event(StudyEvent::RolloutsFinished);
    writer.finish()?;
    Ok(evaluation)
}

/// Where a finished study's files are read from when they are not where
/// the study recorded them (or to use other ones).
#[derive(Debug, Clone, Default)]
pub struct OpenOptions {
    /// Scenario file (default: the one recorded in summary.json).
    pub scenario: Option<PathBuf>,
    /// Real traces (default: the demonstrations recorded in summary.json).
    pub demos: Option<PathBuf>,
}

/// A finished study read back from its run directory.
#[derive(Debug)]
pub struct StudyRun {
    /// Its files.
    pub files: StudyFiles,
    /// `summary.json`.
    pub summary: StudySummary,
    /// The scenario.
    pub scenario: Scenario,
    /// The scenario file (None: the embedded default maze).
    pub scenario_file: Option<PathBuf>,
    /// The demonstrations file.
    pub demos_file: PathBuf,
    /// The fitted model.
    pub model: IrlModel,
    /// Every iteration's record.
    pub records: Vec<IterationRecord>,
    /// The best iteration's reward.
    pub reward: LearnedReward,
    /// The comparison rollouts of the baseline.
    pub baseline_paths: TrajectorySet,
    /// The comparison rollouts of the best IRL policy.
    pub irl_paths: TrajectorySet,
}

impl StudyRun {
    /// Reads the study in `dir`: its summary, the scenario it recorded
    /// (unless `options` names another), the IRL model, records and reward,
    /// and both sets of comparison rollouts.
    pub fn open(dir: &Path, options: &OpenOptions) -> Result<Self, StudyError> {
        let files = StudyFiles::new(dir);
        let summary = StudySummary::read(&files.summary())?;
        let scenario_file = options.scenario.clone().or(summary.scenario_file.as_ref().map(PathBuf::from));
        let scenario = load_scenario(scenario_file.as_deref())?;
        let demos_file = options.demos.clone().unwrap_or_else(|| PathBuf::from(&summary.demos_file));
        let irl = files.irl();
        Ok(Self {
            model: irl.load_model()?,
            records: irl.load_records()?,
            reward: irl.load_best_reward()?,
            baseline_paths: read_trajectories(&files.baseline_rollouts())?,
            irl_paths: read_trajectories(&files.irl_rollouts())?,
            files,
            summary,
            scenario,
            scenario_file,
            demos_file,
        })
    }

    /// The real traces: the demonstrations file after the scenario's
    /// selection.
    pub fn real(&self) -> Result<SelectedTraces, StudyError> {
        SelectedTraces::read(&self.scenario, &self.demos_file)
    }

    /// The demonstrations replayed in the scenario.
    pub fn replayed_demonstrations(&self) -> Result<ReplayedDemonstrations, StudyError> {
        ReplayedDemonstrations::load(&self.scenario, &self.demos_file)
    }

    /// Where the baseline's files may be, in the order they are looked
    /// for: the baseline directory the study recorded, the same directory
    /// relative to this run's (found when both were moved together), and
    /// `RUN_DIR/baseline`.
    pub fn baseline_dirs(&self) -> Vec<PathBuf> {
        let mut dirs = vec![PathBuf::from(&self.summary.baseline_dir)];
        dirs.extend(self.summary.baseline_from_run.as_ref().map(|relative| self.files.dir.path().join(relative)));
        dirs.push(self.files.baseline_dir());
        dirs
    }

    /// The baseline's Q-function, in the first of [`Self::baseline_dirs`]
    /// that holds one.
    pub fn baseline_q(&self) -> Result<QFunction, StudyError> {
        let candidates: Vec<PathBuf> =
            self.baseline_dirs().into_iter().map(|dir| dir.join(files::BASELINE_Q_FILE.name())).collect();
        match candidates.iter().find(|p| p.is_file()) {
            Some(path) => load_q(&self.scenario, path),
            None => Err(StudyError::NoBaseline {
                recorded: candidates[0].display().to_string(),
                local: candidates[1..].iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" nor "),
            }),
        }
    }

    /// The best iteration's learned policy.
    pub fn learned_policy(&self) -> Result<LearnedPolicy, StudyError> {
        Ok(LearnedPolicy::load(&self.files.irl().best_dir(), &self.scenario.q_spec())?)
    }

    /// Each demonstrated walk's return under the learned reward against
    /// the learned pedestrian's walks from its start (see
    /// [`compare_returns`]), the demonstrations `demos` replayed as
    /// [`Self::replayed_demonstrations`] gives them, split as the fit split
    /// them.
    pub fn walk_returns(
        &self,
        demos: &ReplayedDemonstrations,
        config: ReturnsConfig,
    ) -> Result<ReturnComparison, StudyError> {
        let learned = self.learned_policy()?;
        let irl = &self.summary.irl.config;
        let demonstrations = demos.demonstrations(&self.scenario);
        let world = EpisodeWorld::new(&self.scenario, irl.episode_start, &demonstrations);
        let (_, held_out) = demonstrations.split_indices(irl.holdout, irl.seed);
        let gamma = irl.soft_q.gamma;
        Ok(compare_returns(&world, &learned, &self.reward, &demonstrations, &held_out, gamma, config)?)
    }

    /// The results the analysis and the report work on, with `real` (see
    /// [`Self::real`]).
    pub fn results<'a>(&'a self, real: &'a TrajectorySet) -> StudyResults<'a> {
        StudyResults {
            scenario: &self.scenario,
            real,
            baseline_paths: &self.baseline_paths,
            irl_paths: &self.irl_paths,
            baseline: &self.summary.baseline,
            irl: &self.summary.irl_best,
            fidelity: self.summary.fidelity.as_ref(),
            model: &self.model,
            records: &self.records,
            reward: &self.reward,
            irl_config: &self.summary.irl.config,
            pick_tolerance: self.summary.irl.pick_tolerance,
        }
    }
}

/// Whether the study folder's own baseline in `dir` is finished and was
/// trained with `options`: `false` when it is absent or unfinished (no
/// summary yet: train it), an error when it was trained otherwise.
fn reusable_baseline(dir: &Path, options: &TrainingOptions) -> Result<bool, StudyError> {
    let files = RunFiles::new(dir);
    if !files.q().exists() {
        return Ok(false);
    }
    let Ok(text) = std::fs::read_to_string(files.summary()) else {
        return Ok(false);
    };
    let mismatch = |what: String| StudyError::BaselineMismatch { dir: dir.display().to_string(), what };
    let trained = serde_json::from_str::<TrainingSummary>(&text)
        .map_err(|e| mismatch(format!("its {} does not parse: {e}", files.summary().display())))?
        .options;
    if trained == *options {
        return Ok(true);
    }
    Err(mismatch(if trained.seed != options.seed {
        format!("seed {}, asked for {}", trained.seed, options.seed)
    } else if trained.episodes != options.episodes {
        format!("{} episodes, asked for {}", trained.episodes, options.episodes)
    } else {
        "its training options differ from this study's".to_string()
    }))
}

/// `path` relative to the directory `base` (both existing), for a summary
/// that should survive moving the two together; None when they cannot be
/// resolved.
fn relative_to(path: &Path, base: &Path) -> Option<String> {
    let path = path.canonicalize().ok()?;
    let base = base.canonicalize().ok()?;
    pathdiff::diff_paths(path, base).map(|relative| relative.display().to_string())
}
