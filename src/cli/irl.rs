//! `pedirl irl`: the baseline, inverse RL from demonstrations, and the
//! comparison of the two on the scenario's route test.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use serde::Serialize;

use pedirl::demos::replay::{replay_trajectories, ReplayOptions, ReplaySet};
use pedirl::irl::run::{run_irl_locked, IrlConfig, IrlFiles, IrlSummary};
use pedirl::irl::Demonstrations;
use pedirl::learners::rollout::{evaluate, EpisodeRecorder};
use pedirl::learners::session::{train_sarsa, TrainingOptions};
use pedirl::learners::{Evaluation, Greedy, Softmax};
use pedirl::output::lock::DirLock;
use pedirl::output::mcap::{read_trajectories, Scene, TrajectorySetMeta, TrajectoryWriter};
use pedirl::qfunction::QFunction;
use pedirl::scenario::Scenario;
use pedirl::world::Env;

/// Demonstrations shipped for the default maze.
pub(crate) const DEFAULT_DEMOS: &str = "data/maze-demos.mcap";

#[derive(Debug, Args)]
pub struct IrlArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Demonstrations (pedirl MCAP, e.g. from `pedirl import` or
    /// `pedirl demos synth`); default data/maze-demos.mcap.
    #[arg(long)]
    demos: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "runs/irl")]
    out: PathBuf,
    /// Run the reference study's protocol (100 iterations x 20,000
    /// episodes from scratch) instead of the fast one.
    #[arg(long)]
    full: bool,
    /// IRL iterations (overrides the protocol).
    #[arg(long)]
    iterations: Option<u32>,
    /// K-means prototypes.
    #[arg(long)]
    prototypes: Option<usize>,
    /// Learning rate of the reward weights.
    #[arg(long)]
    lr: Option<f64>,
    /// Learning-rate decay: lr_i = lr / (1 + decay i).
    #[arg(long)]
    lr_decay: Option<f64>,
    /// Soft Q-learning episodes per iteration (after the first).
    #[arg(long)]
    episodes: Option<u64>,
    /// Soft Q-learning episodes of the first iteration.
    #[arg(long)]
    first_episodes: Option<u64>,
    /// Learn every iteration from scratch instead of from the previous Q.
    #[arg(long)]
    no_warm_start: bool,
    /// Rollouts per iteration for f_pi and the route share.
    #[arg(long)]
    rollouts: Option<u64>,
    /// RBF width (default: derived from the prototype spacing).
    #[arg(long)]
    sigma: Option<f64>,
    /// Soft-max temperature.
    #[arg(long)]
    temperature: Option<f64>,
    /// Reward bonus on reaching the goal.
    #[arg(long)]
    goal_bonus: Option<f64>,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Continue the interrupted run in --out.
    #[arg(long)]
    resume: bool,
    /// Use the Sarsa(lambda) baseline trained in DIR (its q.bin) instead of
    /// training one into OUT/baseline.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Episodes of the baseline when it is trained here.
    #[arg(long, default_value_t = 20_000)]
    baseline_episodes: u64,
    /// Rollouts for the final comparison of baseline and IRL.
    #[arg(long, default_value_t = 200)]
    compare_rollouts: u64,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// `summary.json` of an IRL run.
#[derive(Debug, Serialize)]
struct StudySummary {
    irl: IrlSummary,
    /// The Sarsa(lambda) baseline, greedy policy.
    baseline: Evaluation,
    /// The IRL best iteration, soft policy.
    irl_best: Evaluation,
    /// Demonstrations replayed, and how many of them penetrated a wall.
    demonstrations: usize,
    flagged_demonstrations: usize,
    baseline_dir: String,
}

impl IrlArgs {
    fn config(&self) -> IrlConfig {
        let mut c = if self.full { IrlConfig::full() } else { IrlConfig::fast() };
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
}

pub fn run(args: IrlArgs) -> anyhow::Result<()> {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let config = args.config();
    config.validate()?;
    let demos_path = args.demos.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_DEMOS));
    let (demos, flagged) = load_demonstrations(&scenario, &demos_path)?;
    // Fail on impossible settings before anything is trained or written.
    if demos.states.is_empty() {
        return Err(pedirl::irl::IrlError::NoDemonstrations).with_context(|| format!("demonstrations {}", demos_path.display()));
    }
    if !args.resume {
        let states: Vec<_> = demos.states.iter().flatten().copied().collect();
        pedirl::irl::Prototypes::check_count(&states, config.prototypes.count)?;
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    // Held for the whole command, so the baseline and the final comparison
    // are covered too.
    let lock = DirLock::acquire(&args.out)?;
    if args.resume {
        // Refuse a checkpoint of another scenario or version before the
        // baseline is trained (the state itself is checked by the run).
        IrlFiles { dir: args.out.clone() }.checkpoint().load::<serde_json::Value>(scenario.fingerprint())?;
    }

    // The baseline: trained here (about 10 s) or loaded.
    let baseline_dir = match &args.baseline {
        Some(dir) => dir.clone(),
        None => {
            let dir = args.out.join("baseline");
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
    let baseline_q_path = baseline_dir.join("q.bin");
    let baseline_q = QFunction::load(&baseline_q_path)?;
    baseline_q.check_fits(&scenario, &baseline_q_path.display().to_string())?;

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

    // Compare on fresh rollouts: the baseline acts greedily, the IRL
    // pedestrian with its soft policy; the best IRL policy's rollouts are
    // kept as MCAP for analysis and replay.
    let mut env = Env::new(&scenario);
    let seed = pedirl::qfunction::hash::mix64(args.seed ^ COMPARE_STREAM);
    let baseline = evaluate(&mut env, &baseline_q, &Greedy, args.compare_rollouts, seed, &mut EpisodeRecorder::path_only(), |_, _| {});
    let best_q = QFunction::load(&args.out.join("best").join("q.bin"))?;
    let irl_best = record_rollouts(&scenario, &best_q, config.soft_q.temperature, args.compare_rollouts, seed, &args.out.join("best").join("rollouts.mcap"))?;

    let study = StudySummary {
        irl: summary,
        baseline,
        irl_best,
        demonstrations: demos.states.len(),
        flagged_demonstrations: flagged,
        baseline_dir: baseline_dir.display().to_string(),
    };
    let json = serde_json::to_vec_pretty(&study)?;
    pedirl::output::atomic::write_bytes_atomically(&args.out.join("summary.json"), &json)
        .with_context(|| format!("writing {}", args.out.join("summary.json").display()))?;
    if args.json {
        println!("{}", String::from_utf8_lossy(&json));
    } else {
        print_summary(&study, &args.out);
    }
    Ok(())
}

/// Salt of the comparison's seed stream.
const COMPARE_STREAM: u64 = 0xc0_3a_7e;

/// Reads, replays and converts demonstrations; returns them and how many
/// were flagged for wall penetration.
fn load_demonstrations(scenario: &Scenario, path: &Path) -> anyhow::Result<(Demonstrations, usize)> {
    let replay = replay_demonstrations(scenario, path)?;
    Ok((Demonstrations::from_replay(&replay, scenario), replay.flagged().count()))
}

/// Reads the demonstrations in `path`, selects them by the scenario's
/// `[demo_selection]` and replays them in the scenario, warning on stderr
/// about every one that walks into a wall.
pub(crate) fn replay_demonstrations(scenario: &Scenario, path: &Path) -> anyhow::Result<ReplaySet> {
    let set = read_trajectories(path)?;
    // The scenario's [demo_selection] picks the trajectories of its task
    // (e.g. one direction of travel), as `pedirl replay` does by default.
    let selection = scenario.demo_selection.select(&set).context("invalid [demo_selection] in the scenario")?;
    if selection.set.trajectories.len() < set.trajectories.len() {
        eprintln!(
            "selected {} of {} demonstrations by the scenario's [demo_selection]",
            selection.set.trajectories.len(),
            set.trajectories.len()
        );
    }
    let replay = replay_trajectories(scenario, &selection.set, &ReplayOptions::default())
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

fn record_rollouts(
    scenario: &Scenario,
    q: &QFunction,
    temperature: f64,
    episodes: u64,
    seed: u64,
    out: &Path,
) -> anyhow::Result<Evaluation> {
    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    let meta = TrajectorySetMeta {
        frame_rate: Some(1.0 / scenario.simulation.dt),
        description: format!("pedirl IRL best policy rollouts on `{}` (soft policy, T = {temperature})", scenario.name),
    };
    let mut writer = TrajectoryWriter::create(out, meta, Some(&scene))?;
    let mut env = Env::new(scenario);
    let mut failure = None;
    let evaluation = evaluate(&mut env, q, &Softmax { temperature }, episodes, seed, &mut EpisodeRecorder::full(), |stats, rec| {
        if failure.is_none() {
            if let Some(t) = rec.take_trajectory(stats.episode, "irl best") {
                failure = writer.write_trajectory(&t).err();
            }
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    writer.finish()?;
    Ok(evaluation)
}

fn print_summary(s: &StudySummary, out: &Path) {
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
    println!("  wrote {}/{{summary.json, iterations.csv, iterations.jsonl, model.json, best/}}", out.display());
}
