//! `pedirl view`: an IRL run as a rerun recording (.rrd): the scenario, the
//! demonstrations, and a few fresh episodes of the baseline and the best
//! IRL policy, with the learned reward and the speed along every path.
//!
//! Needs the `rerun` cargo feature; without it the command explains how to
//! build with it.

use std::path::PathBuf;

use clap::Args;

/// Episodes of each learned policy drawn by default.
pub(crate) const DEFAULT_EPISODES: u64 = 5;

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// IRL run directory written by `pedirl irl` (summary.json, best/,
    /// baseline/).
    pub(crate) run_dir: PathBuf,
    /// Output file (default RUN_DIR/replay.rrd).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Open the recording in the rerun viewer (the `rerun` executable on
    /// PATH, from `pip install rerun-sdk==0.36.3`).
    #[arg(long)]
    pub(crate) spawn: bool,
    /// Scenario TOML file of the run (default: the embedded assets/maze.toml).
    #[arg(long)]
    pub(crate) scenario: Option<PathBuf>,
    /// Demonstrations of the run (pedirl MCAP); default data/maze-demos.mcap.
    #[arg(long)]
    pub(crate) demos: Option<PathBuf>,
    /// Episodes of the baseline and of the IRL policy to run and draw.
    #[arg(long, default_value_t = DEFAULT_EPISODES)]
    pub(crate) episodes: u64,
    /// Seed of those episodes' start draws and choices.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
}

pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    #[cfg(feature = "rerun")]
    {
        let recorded = recorded::record_run(&args)?;
        println!(
            "wrote {} ({} bytes): {} demonstrations, {} baseline and {} IRL episodes on `{}`, {} entities",
            recorded.path.display(),
            recorded.bytes,
            recorded.demonstrations,
            recorded.baseline_episodes,
            recorded.irl_episodes,
            recorded.scenario,
            recorded.summary.entities.len()
        );
        let version = pedirl::output::rerun::viewer_version();
        if args.spawn {
            recorded::open_viewer(&recorded.path, &version)?;
        } else {
            println!("open it with `rerun {}` (viewer: pip install rerun-sdk=={version})", recorded.path.display());
        }
        Ok(())
    }
    #[cfg(not(feature = "rerun"))]
    {
        anyhow::bail!(
            "`pedirl view {}` needs the `rerun` feature, which this build of pedirl lacks; \
             rebuild with `cargo build --release --features rerun` \
             (or run `cargo run --release --features rerun -- view RUN_DIR`), see docs/view.md",
            args.run_dir.display()
        )
    }
}

#[cfg(feature = "rerun")]
pub(crate) use recorded::record_run;

#[cfg(feature = "rerun")]
mod recorded {
    use std::path::{Path, PathBuf};

    use anyhow::{bail, Context};
    use serde::Deserialize;

    use pedirl::demos::replay::ReplaySet;
    use pedirl::irl::run::LearnedReward;
    use pedirl::irl::IrlConfig;
    use pedirl::learners::rollout::{run_policy_episode, EpisodeRecorder};
    use pedirl::learners::{Greedy, Policy, Softmax, StateReward};
    use pedirl::output::rerun::{PathGroup, Recording, RecordingConfig, RecordingSummary, Walker};
    use pedirl::qfunction::hash::episode_seed;
    use pedirl::qfunction::QFunction;
    use pedirl::scenario::Scenario;
    use pedirl::trajectory::{Trajectory, TrajectorySample};
    use pedirl::world::Env;

    use super::ViewArgs;

    /// Name of the recording inside the run directory.
    pub(crate) const DEFAULT_FILE: &str = "replay.rrd";

    /// What [`record_run`] wrote.
    #[derive(Debug)]
    pub(crate) struct RecordedRun {
        /// The `.rrd` file.
        pub path: PathBuf,
        /// Its size.
        pub bytes: usize,
        /// Scenario name.
        pub scenario: String,
        /// Demonstrations drawn.
        pub demonstrations: usize,
        /// Baseline episodes drawn.
        pub baseline_episodes: usize,
        /// IRL episodes drawn.
        pub irl_episodes: usize,
        /// Rows per entity of the recording.
        pub summary: RecordingSummary,
    }

    /// The fields of the run's `summary.json` the view needs.
    #[derive(Debug, Deserialize)]
    struct RunSummary {
        irl: RunIrl,
        baseline_dir: PathBuf,
    }

    #[derive(Debug, Deserialize)]
    struct RunIrl {
        config: IrlConfig,
    }

    /// Writes the rerun recording of the IRL run in `args.run_dir` (to
    /// `args.out`, default `RUN_DIR/replay.rrd`): the demonstrations, and
    /// `args.episodes` fresh episodes each of the baseline (greedy) and of
    /// the best IRL iteration (soft policy at the run's temperature), all
    /// with the learned reward `R_theta` along the path.
    pub(crate) fn record_run(args: &ViewArgs) -> anyhow::Result<RecordedRun> {
        let scenario = crate::cli::load_scenario(args.scenario.as_deref())?;
        let dir = &args.run_dir;
        let summary_path = dir.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).with_context(|| {
            format!("reading {} (is {} a finished `pedirl irl` run?)", summary_path.display(), dir.display())
        })?;
        let summary: RunSummary = serde_json::from_str(&text)
            .with_context(|| format!("{}: not the summary of a `pedirl irl` run", summary_path.display()))?;
        let reward = LearnedReward::load(&dir.join("best").join("reward.json"))?;
        let best_q = load_q(&dir.join("best").join("q.bin"), &scenario)?;
        let baseline_q = load_q(&baseline_q_path(dir, &summary.baseline_dir)?, &scenario)?;

        let demos_path = args.demos.clone().unwrap_or_else(|| PathBuf::from(crate::cli::study::DEFAULT_DEMOS));
        let replay = crate::cli::study::replay_demonstrations(&scenario, &demos_path)?;
        let demos = demonstration_paths(&replay, &scenario, &reward);
        let temperature = summary.irl.config.soft_q.temperature;
        let runner = EpisodeRunner { scenario: &scenario, reward: &reward, episodes: args.episodes, seed: args.seed };
        let baseline = runner.paths(&baseline_q, &Greedy, "baseline (greedy)");
        let irl = runner.paths(&best_q, &Softmax { temperature }, "irl best (soft policy)");

        let groups = [
            PathGroup { walker: Walker::Demonstration, trajectories: &demos },
            PathGroup { walker: Walker::Baseline, trajectories: &baseline },
            PathGroup { walker: Walker::Irl, trajectories: &irl },
        ];
        let name = format!("pedirl view {}", dir.display());
        let recording = Recording::build(&scenario, &groups, &RecordingConfig::default(), &name)?;
        let path = args.out.clone().unwrap_or_else(|| dir.join(DEFAULT_FILE));
        let bytes = recording.save(&path)?;
        Ok(RecordedRun {
            path,
            bytes,
            scenario: scenario.name.clone(),
            demonstrations: demos.len(),
            baseline_episodes: baseline.len(),
            irl_episodes: irl.len(),
            summary: recording.summary()?,
        })
    }

    /// Starts the `rerun` viewer on `path` without waiting for it.
    pub(crate) fn open_viewer(path: &Path, version: &str) -> anyhow::Result<()> {
        match std::process::Command::new("rerun").arg(path).spawn() {
            Ok(_viewer) => {
                println!("opened {} in the rerun viewer", path.display());
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
                "--spawn: no `rerun` executable on PATH; install the viewer with `pip install rerun-sdk=={version}` \
                 and open the recording (already written) with `rerun {}`",
                path.display()
            ),
            Err(e) => Err(e).context("starting the rerun viewer"),
        }
    }

    fn load_q(path: &Path, scenario: &Scenario) -> anyhow::Result<QFunction> {
        let q = QFunction::load(path)?;
        q.check_fits(scenario, &path.display().to_string())?;
        Ok(q)
    }

    /// `RUN_DIR/baseline/q.bin` when the run trained its baseline there,
    /// else the `--baseline` directory the run recorded.
    fn baseline_q_path(dir: &Path, recorded: &Path) -> anyhow::Result<PathBuf> {
        let candidates = [dir.join("baseline").join("q.bin"), recorded.join("q.bin")];
        match candidates.iter().find(|p| p.is_file()) {
            Some(p) => Ok(p.clone()),
            None => bail!(
                "no baseline Q-function: neither {} nor {} (the run's baseline_dir) exists",
                candidates[0].display(),
                candidates[1].display()
            ),
        }
    }

    /// The replayed demonstrations up to where they first enter the goal (a
    /// simulated episode ends there, and IRL cuts demonstrations the same
    /// way), with their observed speed and the learned reward of each step.
    fn demonstration_paths(replay: &ReplaySet, scenario: &Scenario, reward: &LearnedReward) -> Vec<Trajectory> {
        let r = reward.reward();
        replay
            .demos
            .iter()
            .map(|demo| {
                let steps = demo.agents.len().min(demo.times.len());
                let end = demo.agents[..steps]
                    .iter()
                    .position(|a| scenario.goal.contains(a.position))
                    .map_or(steps, |k| k + 1);
                let samples = (0..end)
                    .map(|k| {
                        let agent = demo.agents[k];
                        // Step k-1 -> k is paid R(s_{k-1}), plus the goal
                        // bonus when it enters the goal.
                        let step_reward = k.checked_sub(1).and_then(|j| demo.state_vector(j)).map(|s| {
                            let bonus = if scenario.goal.contains(agent.position) { reward.goal_bonus } else { 0.0 };
                            r.reward(&s) + bonus
                        });
                        TrajectorySample {
                            heading: Some(agent.heading),
                            velocity: Some(agent.desired_velocity()),
                            reward: step_reward,
                            ..TrajectorySample::at(demo.times[k], agent.position)
                        }
                    })
                    .collect();
                Trajectory { id: demo.trajectory_id, samples, source: demo.source.clone() }
            })
            .collect()
    }

    /// Runs fresh episodes of a learned policy for the view.
    struct EpisodeRunner<'a> {
        scenario: &'a Scenario,
        reward: &'a LearnedReward,
        episodes: u64,
        seed: u64,
    }

    impl EpisodeRunner<'_> {
        /// `episodes` episodes of `policy` on `q` (episode seeds as
        /// [`pedirl::learners::evaluate`] draws them, so the baseline and
        /// the IRL policy start from the same positions), each sample
        /// carrying the learned reward of the step that ended there.
        fn paths(&self, q: &QFunction, policy: &dyn Policy, origin: &str) -> Vec<Trajectory> {
            let mut env = Env::new(self.scenario);
            let routes = self.scenario.routes();
            let mut recorder = EpisodeRecorder::full();
            let r = self.reward.reward();
            let mut paths = Vec::new();
            for episode in 0..self.episodes {
                let mut rewards = Vec::new();
                let seed = episode_seed(self.seed, episode);
                let stats =
                    run_policy_episode(&mut env, q, policy, episode, seed, &routes, &mut recorder, &mut |s| {
                        rewards.push(r.reward(s));
                    });
                let Some(mut trajectory) = recorder.take_trajectory(episode, origin) else {
                    continue;
                };
                if stats.reached_goal() {
                    if let Some(last) = rewards.last_mut() {
                        *last += self.reward.goal_bonus;
                    }
                }
                // Sample k + 1 ends the step taken from s_k, which pays R(s_k);
                // the environment's own reward is replaced by the learned one.
                if let Some(start) = trajectory.samples.first_mut() {
                    start.reward = None;
                }
                for (sample, value) in trajectory.samples.iter_mut().skip(1).zip(&rewards) {
                    sample.reward = Some(*value);
                }
                paths.push(trajectory);
            }
            paths
        }
    }
}
