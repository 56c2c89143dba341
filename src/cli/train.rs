//! `pedirl train`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use pedirl::learners::session::{train_sarsa, TrainingOptions, TrainingSummary};
use pedirl::learners::SarsaConfig;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Algo {
    /// Sarsa(lambda), rewarded only for reaching the goal.
    Sarsa,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Learning algorithm.
    #[arg(long, value_enum, default_value = "sarsa")]
    algo: Algo,
    /// Training episodes.
    #[arg(long, default_value_t = 20_000)]
    episodes: u64,
    /// Master seed: same seed, same result.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Episodes per learning-curve window.
    #[arg(long, default_value_t = 100)]
    window: u64,
    /// Checkpoint every N episodes (0: never).
    #[arg(long, default_value_t = 2_000)]
    checkpoint_every: u64,
    /// Continue the interrupted run in --out from its checkpoint.
    #[arg(long)]
    resume: bool,
    /// Greedy evaluation episodes after training.
    #[arg(long, default_value_t = 200)]
    eval_episodes: u64,
    /// Discount per control step.
    #[arg(long, default_value_t = SarsaConfig::default().gamma)]
    gamma: f64,
    /// Trace decay lambda.
    #[arg(long, default_value_t = SarsaConfig::default().lambda)]
    lambda: f64,
    /// Total step size (divided among the tilings).
    #[arg(long, default_value_t = SarsaConfig::default().alpha)]
    alpha: f64,
    /// Exploration rate at the start (decays linearly).
    #[arg(long, default_value_t = SarsaConfig::default().epsilon_start)]
    epsilon: f64,
}

pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let out = args.out.clone().unwrap_or_else(|| super::default_out("train-sarsa"));
    let options = TrainingOptions {
        episodes: args.episodes,
        seed: args.seed,
        window: args.window,
        checkpoint_every: args.checkpoint_every,
        eval_episodes: args.eval_episodes,
        sarsa: SarsaConfig {
            gamma: args.gamma,
            lambda: args.lambda,
            alpha: args.alpha,
            epsilon_start: args.epsilon,
            ..SarsaConfig::default()
        },
        ..TrainingOptions::default()
    };
    let Algo::Sarsa = args.algo;
    let bar = super::progress_bar(args.episodes, "episodes");
    let mut successes = std::collections::VecDeque::new();
    let summary = train_sarsa(&scenario, &options, &out, args.resume, &mut |done, _, stats| {
        successes.push_back(stats.reached_goal());
        if successes.len() > 100 {
            successes.pop_front();
        }
        if done % 50 == 0 || done == args.episodes {
            let rate = successes.iter().filter(|s| **s).count() as f64 / successes.len() as f64;
            bar.set_position(done);
            bar.set_message(format!("success {:.0}% (last 100)", 100.0 * rate));
        }
    })?;
    bar.finish_and_clear();
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_summary(&summary, &out)?;
    }
    Ok(())
}

fn print_summary(s: &TrainingSummary, out: &std::path::Path) -> Result<(), super::StdoutError> {
    let shares = |e: &pedirl::learners::Evaluation| {
        e.route_shares
            .iter()
            .map(|(name, share)| format!("{name} {:.0}%", 100.0 * share))
            .collect::<Vec<_>>()
            .join(", ")
    };
    outln!(
        "trained {} on `{}`: {} episodes, {} steps in {:.1} s ({:.0} steps/s)",
        s.algo,
        s.scenario,
        s.episodes,
        s.env_steps,
        s.wall_time_s,
        s.steps_per_second
    );
    outln!(
        "  last {} episodes: success {:.1}%, mean path {:.2} m, routes: {}",
        s.last_window.episodes,
        100.0 * s.last_window.success_rate,
        s.mean_path_length,
        shares(&s.last_window)
    );
    outln!(
        "  greedy evaluation ({} episodes): success {:.1}%, mean path {:.2} m, wall contacts {:.2}/episode, routes: {}",
        s.greedy_evaluation.episodes,
        100.0 * s.greedy_evaluation.success_rate,
        s.greedy_evaluation.mean_success_path_length,
        s.greedy_evaluation.mean_wall_contacts,
        shares(&s.greedy_evaluation)
    );
    outln!("  wrote {}/{{q.bin, curve.csv, summary.json}}", out.display());
    Ok(())
}
