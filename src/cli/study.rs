//! What `pedirl irl` and `pedirl run` share: the study's flags, turned into
//! a [`StudyConfig`] (protocol, then `--config FILE`, then the flags, then
//! `--set`), the progress bars of a running study, and its summary.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use pedirl::learners::ConvergenceRule;
use pedirl::study::config::{set_assignment, set_key};
use pedirl::study::{Protocol, Study, StudyConfig, StudyEvent, StudySummary};

/// Scenario, demonstrations, IRL protocol, baseline and comparison flags.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Study settings file (TOML, see docs/config.md); the flags below
    /// override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Set any study setting, e.g. `--set irl.soft_q.gamma=0.95` or
    /// `--set baseline.training.sarsa.lambda=0.8` (repeatable; applied
    /// after the file and the other flags).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print the resolved settings as TOML (loadable with --config) and
    /// exit without running.
    #[arg(long)]
    pub print_config: bool,
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Demonstrations (pedirl MCAP, e.g. from `pedirl import` or
    /// `pedirl demos synth`); default data/maze-demos.mcap, the shipped
    /// walks embedded in the binary.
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
    /// Master seed [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Continue the interrupted run in --out.
    #[arg(long)]
    pub resume: bool,
    /// Use the Sarsa(lambda) baseline trained in DIR (its q.bin) instead of
    /// training one into OUT/baseline.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Episodes of the baseline when it is trained here [default: 20000].
    #[arg(long)]
    pub baseline_episodes: Option<u64>,
    /// Rollouts for the final comparison of baseline and IRL [default: 200].
    #[arg(long)]
    pub compare_rollouts: Option<u64>,
}

impl StudyArgs {
    /// The study's settings: the protocol's defaults, then the config file,
    /// then the flags, then `--set`.
    pub fn config(&self) -> anyhow::Result<StudyConfig> {
        let protocol = if self.study {
            Some(Protocol::Study)
        } else if self.full {
            Some(Protocol::Full)
        } else {
            None
        };
        let mut overrides = toml::Table::new();
        let numbers: [(&str, Option<toml::Value>); 13] = [
            ("irl.iterations", self.iterations.map(|v| toml::Value::from(i64::from(v)))),
            ("irl.prototypes.count", integer(self.prototypes.map(|v| v as u64), "--prototypes")?),
            ("irl.learning_rate", self.lr.map(toml::Value::from)),
            ("irl.learning_rate_decay", self.lr_decay.map(toml::Value::from)),
            ("irl.episodes", integer(self.episodes, "--episodes")?),
            ("irl.first_episodes", integer(self.first_episodes, "--first-episodes")?),
            ("irl.warm_start", self.no_warm_start.then_some(toml::Value::from(false))),
            ("irl.rollouts", integer(self.rollouts, "--rollouts")?),
            ("irl.sigma", self.sigma.map(toml::Value::from)),
            ("irl.soft_q.temperature", self.temperature.map(toml::Value::from)),
            ("irl.soft_q.goal_bonus", self.goal_bonus.map(toml::Value::from)),
            ("baseline.training.episodes", integer(self.baseline_episodes, "--baseline-episodes")?),
            ("compare_rollouts", integer(self.compare_rollouts, "--compare-rollouts")?),
        ];
        for (key, value) in numbers {
            if let Some(value) = value {
                set_key(&mut overrides, key, value);
            }
        }
        for assignment in &self.set {
            set_assignment(&mut overrides, assignment)?;
        }
        let mut config = match &self.config {
            Some(path) => StudyConfig::load(path, protocol, overrides)?,
            None => StudyConfig::layered(protocol, None, overrides)?,
        };
        // Paths, absent values and the seed (beyond TOML's integers) are
        // set directly.
        if let Some(seed) = self.seed {
            config.set_seed(seed);
        }
        if self.early_stop {
            config.irl.early_stop = Some(ConvergenceRule::default());
        }
        if self.no_early_stop {
            config.irl.early_stop = None;
        }
        if self.scenario.is_some() {
            config.scenario.clone_from(&self.scenario);
        }
        if self.demos.is_some() {
            config.demos.clone_from(&self.demos);
        }
        if self.baseline.is_some() {
            config.baseline.dir.clone_from(&self.baseline);
        }
        Ok(config)
    }

    /// With `--print-config`, prints the resolved settings and returns
    /// true: the command has nothing more to do.
    pub fn printed_config(&self) -> anyhow::Result<bool> {
        if self.print_config {
            out!("{}", self.config()?.to_toml()?);
        }
        Ok(self.print_config)
    }

    /// Loads the study these flags describe, printing what reading the
    /// demonstrations had to say.
    pub fn study(&self) -> anyhow::Result<Study> {
        let study = Study::new(self.config()?, self.resume)?;
        for note in study.demonstrations().notes() {
            noteln!("{note}");
        }
        Ok(study)
    }
}

/// A count flag as a TOML integer (which stops at `i64::MAX`).
fn integer(value: Option<u64>, flag: &str) -> anyhow::Result<Option<toml::Value>> {
    value
        .map(|v| i64::try_from(v).map(toml::Value::from).with_context(|| format!("{flag} {v} is too large")))
        .transpose()
}

/// Progress bars for a running study's events.
pub struct StudyProgress {
    bar: Option<super::progress::Progress>,
}

impl StudyProgress {
    /// No bar shown yet.
    pub fn new() -> Self {
        Self { bar: None }
    }

    /// Shows `event`.
    pub fn show(&mut self, event: StudyEvent<'_>) {
        match event {
            StudyEvent::BaselineReused { dir } => {
                noteln!("using the Sarsa(lambda) baseline already trained in {}", dir.display());
            }
            StudyEvent::BaselineStarted { episodes, dir, resumed } => {
                let what = if resumed { "resuming" } else { "training" };
                noteln!("{what} the Sarsa(lambda) baseline ({episodes} episodes) in {}", dir.display());
                self.bar = Some(super::progress_bar(episodes, "baseline episodes"));
            }
            StudyEvent::BaselineProgress { done } => self.with_bar(|b| b.set_position(done)),
            StudyEvent::IrlReused { dir } => {
                noteln!("IRL had finished in {}; redoing the comparison, summary and report", dir.display());
            }
            StudyEvent::IrlStarted { iterations } => {
                self.bar = Some(super::progress_bar(u64::from(iterations), "iterations"));
            }
            StudyEvent::Iteration { done, record: r } => self.with_bar(|b| {
                b.set_position(u64::from(done));
                b.set_message(format!(
                    "|f_demo - f_pi| {:.3}, success {:.0}%, route {:.0}%",
                    r.gradient_norm,
                    100.0 * r.success_rate,
                    100.0 * r.route_share
                ));
            }),
            StudyEvent::RolloutsStarted { total } => self.bar = Some(super::progress_bar(total, "rollouts")),
            StudyEvent::Rollout => self.with_bar(|b| b.inc(1)),
            StudyEvent::BaselineFinished | StudyEvent::IrlFinished | StudyEvent::RolloutsFinished => {
                if let Some(bar) = self.bar.take() {
                    bar.finish_and_clear();
                }
            }
        }
    }

    fn with_bar(&self, f: impl FnOnce(&super::progress::Progress)) {
        if let Some(bar) = &self.bar {
            f(bar);
        }
    }
}

/// The run's summary in a few lines.
pub fn print_summary(s: &StudySummary, out: &std::path::Path) -> Result<(), super::StdoutError> {
    let route = s.irl.demonstrated_route.as_deref().unwrap_or("none");
    outln!(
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
    outln!(
        "  best iteration {}: route `{route}` {:.0}%, success {:.0}%; last 10 iterations: route {:.0}%, success {:.0}%",
        s.irl.best.iteration,
        100.0 * s.irl.best.route_share,
        100.0 * s.irl.best.success_rate,
        100.0 * s.irl.route_share_last_10,
        100.0 * s.irl.success_rate_last_10
    );
    for (name, e) in [("baseline (Sarsa, greedy)", &s.baseline), ("IRL best (soft policy)", &s.irl_best)] {
        outln!(
            "  {name}: route `{route}` to the goal {:.0}% of {} rollouts, success {:.0}%, wall contacts {:.2}/episode, mean path {:.2} m",
            100.0 * e.route_goal_share(route),
            e.episodes,
            100.0 * e.success_rate,
            e.mean_wall_contacts,
            e.mean_success_path_length
        );
    }
    outln!(
        "  wrote {}/{{summary.json, iterations.csv, iterations.jsonl, model.json, best/, baseline/rollouts.mcap}}",
        out.display()
    );
    Ok(())
}
