//! `pedirl replay`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use pedirl::demos::replay::{
    replay_trajectories_with_progress, ReplayOptions, ReplaySummary, REPLAY_FILE, SUMMARY_FILE,
};
use pedirl::store::mcap::read_trajectories;
use pedirl::trajectory::select::TrajectoryFilter;

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Trajectories in the scenario's frame (pedirl MCAP, e.g. from
    /// `pedirl import --scenario`).
    #[arg(long)]
    traces: PathBuf,
    /// Output directory for replay.json and summary.json.
    #[arg(long)]
    out: PathBuf,
    /// Selection (TOML, a trajectory filter as in docs/import.md) used
    /// instead of the scenario's [demo_selection].
    #[arg(long, conflicts_with = "all")]
    select: Option<PathBuf>,
    /// Replay every trajectory, ignoring the scenario's [demo_selection].
    #[arg(long)]
    all: bool,
    /// Replay options (TOML, see docs/replay.md); --tolerance overrides it.
    #[arg(long)]
    options: Option<PathBuf>,
    /// Penetration into a wall above which a trajectory is flagged, metres.
    #[arg(long)]
    tolerance: Option<f64>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ReplayArgs) -> anyhow::Result<()> {
    let inputs =
        [Some(args.traces.as_path()), args.scenario.as_deref(), args.select.as_deref(), args.options.as_deref()];
    for name in [REPLAY_FILE, SUMMARY_FILE] {
        super::check_output(&args.out.join(name), &inputs)?;
    }
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let mut options: ReplayOptions = match &args.options {
        Some(path) => read_toml(path, "replay options")?,
        None => ReplayOptions::default(),
    };
    if let Some(t) = args.tolerance {
        options.penetration_tolerance = t;
    }
    let filter: Option<TrajectoryFilter> = match (&args.select, args.all) {
        (Some(path), _) => Some(read_toml(path, "selection")?),
        (None, true) => None,
        (None, false) => Some(scenario.demo_selection),
    };

    let traces = read_trajectories(&args.traces)?;
    let (to_replay, selection) = match filter {
        Some(filter) => {
            let selection = filter.select(&traces).with_context(|| "invalid selection")?;
            (selection.set.clone(), Some(selection))
        }
        None => (traces, None),
    };

    let bar = super::progress_bar(to_replay.trajectories.len() as u64, "trajectories");
    let replay =
        replay_trajectories_with_progress(&scenario, &to_replay, &options, |done| bar.set_position(done as u64));
    bar.finish_and_clear();
    let mut replay = replay?;
    if let Some(selection) = &selection {
        replay = replay.with_selection(selection);
    }

    // Loud, on stderr, one line per problem.
    for demo in replay.flagged() {
        noteln!(
            "warning: trajectory {} ({}) penetrates a wall by {:.3} m at t = {:.2} s (tolerance {} m)",
            demo.trajectory_id,
            demo.source.origin,
            demo.stats.max_penetration,
            demo.stats.max_penetration_time.unwrap_or(0.0),
            options.penetration_tolerance
        );
    }
    for demo in replay.demos.iter().filter(|d| d.stats.samples_outside_walls > 0) {
        noteln!(
            "warning: trajectory {} has {} samples outside the walls' bounding box; are the traces in this scenario's frame (pedirl import --scenario)?",
            demo.trajectory_id, demo.stats.samples_outside_walls
        );
    }
    for skip in &replay.skipped {
        noteln!("warning: trajectory {} ({}) skipped: {}", skip.trajectory_id, skip.origin, skip.reason);
    }

    let summary = replay.write(&args.out)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_summary(&summary, &args.out)?;
    }
    Ok(())
}

fn read_toml<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {what} {}", path.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("{what} {}: {e}", path.display()))
}

fn print_summary(s: &ReplaySummary, out: &Path) -> Result<(), super::StdoutError> {
    if let Some(sel) = &s.selection {
        let rejected: Vec<String> = sel.rejected.iter().map(|(r, n)| format!("{n} {r}")).collect();
        let rejected = if rejected.is_empty() { "none".to_string() } else { rejected.join(", ") };
        outln!("selected {} of {} trajectories (rejected: {rejected})", sel.selected, sel.considered);
    }
    outln!(
        "replayed {} trajectories ({} states) in `{}`, {} skipped",
        s.replayed,
        s.states,
        s.scenario,
        s.skipped.len()
    );
    outln!(
        "  without wall penetration above {} m: {} of {} ({:.1}%); deepest {:.3} m",
        s.penetration_tolerance,
        s.penetration_free,
        s.replayed,
        100.0 * s.penetration_free_share,
        s.max_penetration
    );
    let r = &s.residuals;
    outln!(
        "  action fit over {} actions: speed residual mean {:.4} max {:.4} v_max, heading residual mean {:.4} max {:.4} rad",
        r.actions, r.speed_mean, r.speed_max, r.heading_mean, r.heading_max
    );
    let routes: Vec<String> = s.routes.iter().map(|(name, n)| format!("{name} {n}")).collect();
    outln!(
        "  routes: {}; reached goal: {}; states above max speed: {}",
        routes.join(", "),
        s.reached_goal,
        s.steps_above_max_speed
    );
    outln!("  wrote {}/{{{REPLAY_FILE}, {SUMMARY_FILE}}}", out.display());
    Ok(())
}
