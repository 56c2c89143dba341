//! `pedirl demos ...`.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};

use pedirl::demos::synth::{synthesize_with_progress, WalkerConfig};
use pedirl::store::mcap::{write_trajectories, Scene};

#[derive(Debug, Subcommand)]
pub enum DemosCommand {
    /// Generate seeded synthetic reference walks along the scenario's first
    /// route (not real people; see docs/replay.md).
    Synth(SynthArgs),
}

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Number of walkers (1 to 10,000).
    #[arg(long, default_value_t = 50, value_parser = super::count::<usize, 1, { super::limits::MAX_WALKERS }>)]
    walkers: usize,
    /// Master seed: same seed, same walks.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Walker parameters (TOML, see docs/replay.md); defaults otherwise.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output MCAP file.
    #[arg(long)]
    out: PathBuf,
    /// Print the summary (with per-walker draws) as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(cmd: DemosCommand) -> anyhow::Result<()> {
    match cmd {
        DemosCommand::Synth(args) => synth(args),
    }
}

fn synth(args: SynthArgs) -> anyhow::Result<()> {
    super::check_output(&args.out, &[args.scenario.as_deref(), args.config.as_deref()])?;
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let config: WalkerConfig = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read walker config {}", path.display()))?;
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("walker config {}: {e}", path.display()))?
        }
        None => WalkerConfig::default(),
    };
    let bar = super::progress_bar(args.walkers as u64, "walkers");
    let output =
        synthesize_with_progress(&scenario, args.walkers, args.seed, &config, |done| bar.set_position(done as u64));
    bar.finish_and_clear();
    let output = output?;
    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    write_trajectories(&args.out, &output.set, Some(&scene))?;
    let s = &output.summary;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(s)?);
    } else {
        outln!(
            "{} synthetic walkers on `{}` along route `{}` (seed {}): {} samples at {} Hz",
            s.walkers,
            s.scenario,
            s.route,
            s.seed,
            s.samples,
            s.config.sample_rate
        );
        outln!(
            "  preferred speed mean {:.3} sd {:.3} m/s; walked mean {:.3} m/s; mean duration {:.1} s; closest to a wall {:.3} m",
            s.mean_preferred_speed, s.sd_preferred_speed, s.mean_speed, s.mean_duration, s.min_clearance
        );
        outln!("wrote {}", args.out.display());
    }
    Ok(())
}
