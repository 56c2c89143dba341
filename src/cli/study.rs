//! What `pedirl irl` and `pedirl run` share: the protocol flags, the
//! baseline, the IRL loop, the comparison rollouts and `summary.json`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use serde::{Deserialize, Serialize};

use pedirl::demos::replay::{replay_trajectories, ReplayOptions, ReplaySet};
use pedirl::irl::run::{run_irl_locked, IrlConfig, IrlFiles, IrlSummary};
use pedirl::irl::Demonstrations;
use pedirl::learners::rollout::record_episodes;
use pedirl::learners::session::{train_sarsa, TrainingOptions};
use pedirl::learners::{Evaluation, Greedy, Policy, Softmax};
use pedirl::output::lock::DirLock;
use pedirl::output::mcap::{read_trajectories, Scene, TrajectorySetMeta, TrajectoryWriter};
use pedirl::output::report::Headline;
use pedirl::qfunction::QFunction;
use pedirl::scenario::Scenario;
use pedirl::trajectory::{Trajectory, TrajectorySet};
use pedirl::world::Env;

/// Demonstrations shipped for the default maze.
pub const DEFAULT_DEMOS: &str = "data/maze-demos.mcap";

/// Salt of the comparison's seed stream.
const COMPARE_STREAM: u64 = 0xc0_3a_7e;

/// Seed of the comparison rollouts of a study with master seed `seed`.
pub fn compare_seed(seed: u64) -> u64 {
    pedirl::qfunction::hash::mix64(seed ^ COMPARE_STREAM)
}

/// Scenario, demonstrations, IRL protocol, baseline and comparison flags.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Demonstrations (pedirl MCAP, e.g. from `pedirl import` or
    /// `pedirl demos synth`); default data/maze-demos.mcap.
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Run the reference study's budget (100 iterations x up to 20,000
    /// episodes, warm-started, each ended by the stop rule) instead of the
    /// fast protocol.
    #[arg(long, conflicts_with = "study")]
    pub full: bool,
    /// Run the reference study's protocol as published: 100 iterations x
    /// 20,000 episodes from scratch, constant learning rate (about 85 min).
    #[arg(long)]
    pub study: bool,
    /// IRL iterations (overrides the protocol).
    #[arg(long)]
    pub iterations: Option<u32>,
    /// K-means prototypes.
    #[arg(long)]
    pub prototypes: Option<usize>,
    /// Learning rate of the reward weights.
    #[arg(long)]
    pub lr: Option<f64>,
    /// Learning-rate decay: lr_i = lr / (1 + decay i).
    #[arg(long)]
    pub lr_decay: Option<f64>,
    /// Soft Q-learning episodes per iteration (after the first).
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Soft Q-learning episodes of the first iteration.
    #[arg(long)]
    pub first_episodes: Option<u64>,
    /// Learn every iteration from scratch instead of from the previous Q.
    #[arg(long)]
    pub no_warm_start: bool,
    /// End each iteration's Soft Q-learning once its learning curve is flat
    /// (see docs/irl.md, "Stop rule").
    #[arg(long, conflicts_with = "no_early_stop")]
    pub early_stop: bool,
    /// Always spend the whole episode budget (turns off the --full
    /// protocol's stop rule).
    #[arg(long)]
    pub no_early_stop: bool,
    /// Rollouts per iteration for f_pi and the route share.
    #[arg(long)]
    pub rollouts: Option<u64>,
    /// RBF width (default: derived from the prototype spacing).
    #[arg(long)]
    pub sigma: Option<f64>,
    /// Soft-max temperature.
    #[arg(long)]
    pub temperature: Option<f64>,
    /// Reward bonus on reaching the goal.
    #[arg(long)]
    pub goal_bonus: Option<f64>,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Continue the interrupted run in --out.
    #[arg(long)]
    pub resume: bool,
    /// Use the Sarsa(lambda) baseline trained in DIR (its q.bin) instead of
    /// training one into OUT/baseline.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Episodes of the baseline when it is trained here.
    #[arg(long, default_value_t = 20_000)]
    pub baseline_episodes: u64,
    /// Rollouts for the final comparison of baseline and IRL.
    #[arg(long, default_value_t = 200)]
    pub compare_rollouts: u64,
}

impl StudyArgs {
    /// The IRL settings: the protocol with the flags' overrides.
    pub fn config(&self) -> IrlConfig {
        let mut c = if self.study {
            IrlConfig::study()
        } else if self.full {
            IrlConfig::full()
        } else {
            IrlConfig::fast()
        };
        if let Some(v) = self.iterations {
            c.iterations = v;
        }
        if let Some(v) = self.prototypes {
            c.prototypes.count = v;
        }
        if let Some(v) = self.lr {
            c.learning_rate = v;
        }
        if let Some(v) = self.lr_decay {
            c.learning_rate_decay = v;
        }
        if let Some(v) = self.episodes {
            c.episodes = v;
        }
        if let Some(v) = self.first_episodes {
            c.first_episodes = v;
        }
        if self.no_warm_start {
            c.warm_start = false;
        }
        if self.early_stop {
            c.early_stop = Some(pedirl::learners::ConvergenceRule::default());
        }
        if self.no_early_stop {
            c.early_stop = None;
        }
        if let Some(v) = self.rollouts {
            c.rollouts = v;
        }
        if let Some(v) = self.temperature {
            c.soft_q.temperature = v;
        }
        if let Some(v) = self.goal_bonus {
            c.soft_q.goal_bonus = v;
        }
        c.sigma = self.sigma.or(c.sigma);
        c.seed = self.seed;
        c
    }

    /// The demonstrations file.
    pub fn demos_path(&self) -> PathBuf {
        self.demos.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_DEMOS))
    }
}

/// `summary.json` of an IRL run.
#[derive(Debug, Serialize)]
pub struct StudySummary {
    pub irl: IrlSummary,
    /// The Sarsa(lambda) baseline, greedy policy.
    pub baseline: Evaluation,
    /// The IRL best iteration, soft policy.
    pub irl_best: Evaluation,
    /// Demonstrations replayed, and how many of them penetrated a wall.
    pub demonstrations: usize,
    pub flagged_demonstrations: usize,
    pub baseline_dir: String,
    /// Scenario file (absent: the embedded default maze).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario_file: Option<String>,
    /// Demonstrations file.
    pub demos_file: String,
    /// Headline numbers (`pedirl run`, after the report).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub headline: Option<Headline>,
}

/// The parts of `summary.json` that `pedirl report` reads back.
#[derive(Debug, Deserialize)]
pub struct SummaryFile {
    pub irl: SummaryIrl,
    pub baseline: Evaluation,
    pub irl_best: Evaluation,
    pub baseline_dir: String,
    #[serde(default)]
    pub scenario_file: Option<String>,
    #[serde(default)]
    pub demos_file: Option<String>,
}

/// The IRL part of [`SummaryFile`].
#[derive(Debug, Deserialize)]
pub struct SummaryIrl {
    pub config: IrlConfig,
}

/// Writes `summary.json` into `out` atomically.
pub fn write_summary(summary: &StudySummary, out: &Path) -> anyhow::Result<Vec<u8>> {
    let json = serde_json::to_vec_pretty(summary)?;
    let path = out.join("summary.json");
    pedirl::output::atomic::write_bytes_atomically(&path, &json).with_context(|| format!("writing {}", path.display()))?;
    Ok(json)
}

/// The baseline, the IRL loop and the comparison into `out`, holding its
/// lock throughout; writes `summary.json` (without a headline).
pub fn run_study(args: &StudyArgs, out: &Path) -> anyhow::Result<(StudySummary, DirLock)> {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let config = args.config();
    config.validate()?;
    let demos_path = args.demos_path();
    let (demos, flagged) = load_demonstrations(&scenario, &demos_path)?;
    // Fail on impossible settings before anything is trained or written.
    if demos.states.is_empty() {
        return Err(pedirl::irl::IrlError::NoDemonstrations).with_context(|| format!("demonstrations {}", demos_path.display()));
    }
    if !args.resume {
        let states: Vec<_> = demos.states.iter().flatten().copied().collect();
        pedirl::irl::Prototypes::check_count(&states, config.prototypes.count)?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // Held for the whole command, so the baseline and the final comparison
    // are covered too.
    let lock = DirLock::acquire(out)?;
    if args.resume {
        // Refuse a checkpoint of another scenario or version before the
        // baseline is trained (the state itself is checked by the run).
        IrlFiles { dir: out.to_path_buf() }.checkpoint().load::<serde_json::Value>(scenario.fingerprint())?;
    }

    // The baseline: trained here (about 10 s) or loaded.
    let baseline_dir = match &args.baseline {
        Some(dir) => dir.clone(),
        None => {
            let dir = out.join("baseline");
            if dir.join("q.bin").exists() {
                eprintln!("using the Sarsa(lambda) baseline already trained in {}", dir.display());
            } else {
                eprintln!("training the Sarsa(lambda) baseline ({} episodes) into {}", args.baseline_episodes, dir.display());
                let options = TrainingOptions { episodes: args.baseline_episodes, seed: args.seed, ..Default::default() };
                let bar = super::progress_bar(args.baseline_episodes, "baseline episodes");
                train_sarsa(&scenario, &options, &dir, false, &mut |done, _, _| {
                    if done % 100 == 0 {
                        bar.set_position(done);
                    }
                })?;
                bar.finish_and_clear();
            }
            dir
        }
    };
    let baseline_q = load_policy(&scenario, &baseline_dir.join("q.bin"))?;

    let bar = super::progress_bar(u64::from(config.iterations), "iterations");
    let summary = run_irl_locked(&lock, &scenario, &demos, &config, args.resume, &mut |done, _, r| {
        bar.set_position(u64::from(done));
        bar.set_message(format!(
            "|f_demo - f_pi| {:.3}, success {:.0}%, route {:.0}%",
            r.gradient_norm,
            100.0 * r.success_rate,
            100.0 * r.route_share
        ));
    })?;
    bar.finish_and_clear();

    // Compare on fresh rollouts from the same start draws: the baseline
    // acts greedily, the IRL pedestrian with its soft policy; both sets of
    // rollouts are kept as MCAP for analysis and replay.
    let seed = compare_seed(args.seed);
    let baseline_out = out.join("baseline").join("rollouts.mcap");
    std::fs::create_dir_all(out.join("baseline")).with_context(|| format!("creating {}", out.join("baseline").display()))?;
    let baseline = record_rollouts(&scenario, &baseline_q, &Greedy, "Sarsa(lambda) baseline, greedy policy", args.compare_rollouts, seed, &baseline_out)?;
    let best_q = load_policy(&scenario, &out.join("best").join("q.bin"))?;
    let temperature = config.soft_q.temperature;
    let irl_best = record_rollouts(
        &scenario,
        &best_q,
        &Softmax { temperature },
        &format!("IRL best policy, soft policy T = {temperature}"),
        args.compare_rollouts,
        seed,
        &out.join("best").join("rollouts.mcap"),
    )?;

    let study = StudySummary {
        irl: summary,
        baseline,
        irl_best,
        demonstrations: demos.states.len(),
        flagged_demonstrations: flagged,
        baseline_dir: baseline_dir.display().to_string(),
        scenario_file: args.scenario.as_ref().map(|p| p.display().to_string()),
        demos_file: demos_path.display().to_string(),
        headline: None,
    };
    write_summary(&study, out)?;
    Ok((study, lock))
}

/// Loads a Q-function and checks that it fits the scenario.
pub fn load_policy(scenario: &Scenario, path: &Path) -> anyhow::Result<QFunction> {
    let q = QFunction::load(path)?;
    q.check_fits(scenario, &path.display().to_string())?;
    Ok(q)
}

/// Applies the scenario's [demo_selection] to real traces read from `path`
/// (the demonstrations `pedirl replay`, `irl` and `compare` use); fails
/// when none is left.
pub fn select_real(scenario: &Scenario, real: TrajectorySet, path: &Path) -> anyhow::Result<TrajectorySet> {
    let total = real.trajectories.len();
    let selected = select_demonstrations(scenario, real, path)?;
    if selected.trajectories.is_empty() {
        anyhow::bail!("none of the {total} traces in {} passes the scenario's [demo_selection]", path.display());
    }
    Ok(selected)
}

/// The scenario's [demo_selection] applied to `set` (read from `path`),
/// saying on stderr how many were kept.
fn select_demonstrations(scenario: &Scenario, set: TrajectorySet, path: &Path) -> anyhow::Result<TrajectorySet> {
    let selection = scenario
        .demo_selection
        .select(&set)
        .with_context(|| format!("invalid [demo_selection] in the scenario (selecting from {})", path.display()))?;
    if selection.set.trajectories.len() < set.trajectories.len() {
        eprintln!(
            "selected {} of {} demonstrations by the scenario's [demo_selection]",
            selection.set.trajectories.len(),
            set.trajectories.len()
        );
    }
    Ok(selection.set)
}

/// Reads, selects, replays and converts demonstrations; returns them and
/// how many were flagged for wall penetration.
fn load_demonstrations(scenario: &Scenario, path: &Path) -> anyhow::Result<(Demonstrations, usize)> {
    let replay = replay_demonstrations(scenario, path)?;
    Ok((Demonstrations::from_replay(&replay, scenario), replay.flagged().count()))
}

/// Reads the demonstrations in `path`, selects them by the scenario's
/// `[demo_selection]` and replays them in the scenario, warning on stderr
/// about every one that walks into a wall.
pub(crate) fn replay_demonstrations(scenario: &Scenario, path: &Path) -> anyhow::Result<ReplaySet> {
    // An empty selection is refused after replay, as no demonstrations.
    let set = select_demonstrations(scenario, read_trajectories(path)?, path)?;
    let replay = replay_trajectories(scenario, &set, &ReplayOptions::default())
        .with_context(|| format!("replaying {}", path.display()))?;
    for demo in replay.flagged() {
        eprintln!(
            "warning: demonstration {} of {} walks {:.3} m into a wall{}",
            demo.trajectory_id,
            path.display(),
            demo.stats.max_penetration,
            demo.stats.max_penetration_time.map(|t| format!(" at t = {t:.2} s")).unwrap_or_default()
        );
    }
    Ok(replay)
}

/// Rolls `policy` out `episodes` times and hands every trajectory to
/// `sink`; `label` describes the policy.
pub fn roll_out(
    scenario: &Scenario,
    q: &QFunction,
    policy: &dyn Policy,
    label: &str,
    episodes: u64,
    seed: u64,
    sink: impl FnMut(Trajectory) -> anyhow::Result<()>,
) -> anyhow::Result<Evaluation> {
    let mut env = Env::new(scenario);
    let bar = super::progress_bar(episodes, "rollouts");
    let evaluation = record_episodes(&mut env, q, policy, episodes, seed, label, sink, |_| bar.inc(1));
    bar.finish_and_clear();
    evaluation
}

/// [`roll_out`] into an MCAP file with the scenario's scene.
fn record_rollouts(
    scenario: &Scenario,
    q: &QFunction,
    policy: &dyn Policy,
    label: &str,
    episodes: u64,
    seed: u64,
    out: &Path,
) -> anyhow::Result<Evaluation> {
    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    let meta = TrajectorySetMeta {
        frame_rate: Some(1.0 / scenario.simulation.dt),
        description: format!("pedirl rollouts on `{}`: {label}", scenario.name),
    };
    let mut writer = TrajectoryWriter::create(out, meta, Some(&scene))?;
    let evaluation = roll_out(scenario, q, policy, label, episodes, seed, |t| Ok(writer.write_trajectory(&t)?))
        .with_context(|| format!("writing {}", out.display()))?;
    writer.finish()?;
    Ok(evaluation)
}

/// The run's summary in a few lines.
pub fn print_summary(s: &StudySummary, out: &Path) {
    let route = s.irl.demonstrated_route.as_deref().unwrap_or("none");
    println!(
        "IRL on `{}`: {} iterations in {:.1} s ({:.1} s per iteration), {} demonstrations ({} states), {} prototypes, sigma {:.3}",
        s.irl.scenario,
        s.irl.iterations,
        s.irl.wall_time_s,
        s.irl.seconds_per_iteration,
        s.demonstrations,
        s.irl.demonstration_states,
        s.irl.prototypes,
        s.irl.sigma
    );
    println!(
        "  best iteration {}: route `{route}` {:.0}%, success {:.0}%; last 10 iterations: route {:.0}%, success {:.0}%",
        s.irl.best.iteration,
        100.0 * s.irl.best.route_share,
        100.0 * s.irl.best.success_rate,
        100.0 * s.irl.route_share_last_10,
        100.0 * s.irl.success_rate_last_10
    );
    for (name, e) in [("baseline (Sarsa, greedy)", &s.baseline), ("IRL best (soft policy)", &s.irl_best)] {
        println!(
            "  {name}: route `{route}` to the goal {:.0}% of {} rollouts, success {:.0}%, wall contacts {:.2}/episode, mean path {:.2} m",
            100.0 * e.route_goal_share(route),
            e.episodes,
            100.0 * e.success_rate,
            e.mean_wall_contacts,
            e.mean_success_path_length
        );
    }
    println!(
        "  wrote {}/{{summary.json, iterations.csv, iterations.jsonl, model.json, best/, baseline/rollouts.mcap}}",
        out.display()
    );
}
