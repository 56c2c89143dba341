//! `pedirl rollout`.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};

use pedirl::irl::{LearnedPolicy, POLICY_FILE, POLICY_Q_FILE};
use pedirl::learners::rollout::{evaluate, EpisodeRecorder};
use pedirl::learners::{Greedy, Policy, Softmax};
use pedirl::qfunction::QFunction;
use pedirl::store::mcap::{Scene, TrajectorySetMeta, TrajectoryWriter};
use pedirl::study::ReplayedDemonstrations;
use pedirl::world::PaceModel;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PolicyKind {
    /// Always the best action (ties broken at random).
    Greedy,
    /// pi(a|s) proportional to exp(Q(s,a) / temperature).
    Soft,
}

#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Q-function file written by `pedirl train` (DIR/q.bin), or an IRL
    /// run's learned policy (RUN/irl/best/q.bin; with `irl.pace` its
    /// walkers keep the paces saved beside it in policy.json).
    #[arg(long)]
    policy: PathBuf,
    /// How actions are chosen from the Q-values.
    #[arg(long, value_enum, default_value = "greedy")]
    kind: PolicyKind,
    /// Temperature of the soft policy.
    #[arg(long, default_value_t = 1.0)]
    temperature: f64,
    /// Episodes to run.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    /// Seed of the start draws and the policy's choices.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Start each episode from the first state (position, speed, heading)
    /// of one of these demonstrations (pedirl MCAP, selected and replayed
    /// as IRL does), as an IRL policy of the fast and full protocols was
    /// trained and compared; default: the scenario's start rule.
    #[arg(long, value_name = "DEMOS.mcap")]
    starts: Option<PathBuf>,
    /// Output MCAP file.
    #[arg(long)]
    out: PathBuf,
    /// Print the evaluation as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: RolloutArgs) -> anyhow::Result<()> {
    super::check_output(&args.out, &[Some(&args.policy), args.scenario.as_deref(), args.starts.as_deref()])?;
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let (q, pace) = load_policy(&args.policy, &scenario)?;
    if !(args.temperature.is_finite() && args.temperature > 0.0) {
        anyhow::bail!("--temperature must be positive, got {}", args.temperature);
    }
    let policy: Box<dyn Policy> = match args.kind {
        PolicyKind::Greedy => Box::new(Greedy),
        PolicyKind::Soft => Box::new(Softmax { temperature: args.temperature }),
    };

    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    let meta = TrajectorySetMeta {
        frame_rate: Some(1.0 / scenario.simulation.dt),
        description: format!(
            "pedirl rollout of {} on scenario `{}` ({:?} policy, seed {})",
            args.policy.display(),
            scenario.name,
            args.kind,
            args.seed
        ),
    };
    let mut writer = TrajectoryWriter::create(&args.out, meta, Some(&scene))?;
    let world = match &args.starts {
        Some(path) => {
            let starts = ReplayedDemonstrations::load(&scenario, path)?.demonstrations(&scenario).starts();
            if starts.is_empty() {
                anyhow::bail!("{}: no demonstration to start from in scenario `{}`", path.display(), scenario.name);
            }
            scenario.world().starting_from(&starts)
        }
        None => scenario.world(),
    };
    let world = world.with_pace(pace.as_ref());
    let mut env = pedirl::world::Env::new(&world);
    let mut recorder = EpisodeRecorder::full();
    let origin = args.policy.display().to_string();
    let bar = super::progress_bar(args.episodes, "episodes");
    let mut write_error = None;
    let evaluation = evaluate(
        &mut env,
        &scenario.routes(),
        &q,
        policy.as_ref(),
        args.episodes,
        args.seed,
        &mut recorder,
        |stats, rec| {
            bar.inc(1);
            if write_error.is_some() {
                return;
            }
            if let Some(trajectory) = rec.take_trajectory(stats.episode, &origin) {
                if let Err(e) = writer.write_trajectory(&trajectory) {
                    write_error = Some(e);
                }
            }
        },
    );
    bar.finish_and_clear();
    if let Some(e) = write_error {
        // Dropping the writer removes its temporary file: no partial output.
        return Err(e).context("writing the rollout MCAP");
    }
    writer.finish()?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&evaluation)?);
    } else {
        let routes = evaluation
            .route_shares
            .iter()
            .map(|(n, s)| format!("{n} {:.0}%", 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ");
        outln!(
            "{} episodes: success {:.1}%, mean path {:.2} m, wall contacts {:.2}/episode, routes: {routes}",
            evaluation.episodes,
            100.0 * evaluation.success_rate,
            evaluation.mean_success_path_length,
            evaluation.mean_wall_contacts
        );
        outln!("wrote {}", args.out.display());
    }
    Ok(())
}

/// The Q-function at `policy`, fitting `scenario`, with the paces of a
/// learned IRL policy saved with it (`best/q.bin` beside
/// `best/policy.json`); no paces for a Q-function on its own.
fn load_policy(
    policy: &std::path::Path,
    scenario: &pedirl::scenario::Scenario,
) -> anyhow::Result<(QFunction, Option<PaceModel>)> {
    let dir = policy.parent().unwrap_or(std::path::Path::new("."));
    let is_learned = policy.file_name().is_some_and(|n| n == POLICY_Q_FILE) && dir.join(POLICY_FILE).is_file();
    if !is_learned {
        return Ok((QFunction::load_fitting(policy, &scenario.q_spec())?, None));
    }
    let learned = LearnedPolicy::load(dir, &scenario.q_spec())?;
    Ok((learned.q, learned.settings.pace))
}
