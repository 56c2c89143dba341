//! `pedirl run`: the whole study in one command: the Sarsa(lambda)
//! baseline and IRL on a scenario and its demonstrations (the default maze
//! and data/maze-demos.mcap without flags), the report, the rollouts as
//! MCAP and the .rrd replay, with the headline numbers in summary.json.

use std::path::PathBuf;

use clap::Args;

use super::report::{print_headline, write_report};
use super::study::{run_study, write_summary, StudyArgs};

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Output directory.
    #[arg(long, default_value = "runs/study")]
    out: PathBuf,
}

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let (mut study, lock) = run_study(&args.study, &args.out)?;
    let report_dir = args.out.join("report");
    eprintln!("writing the report into {}", report_dir.display());
    let headline = write_report(&args.out, &report_dir, args.study.scenario.as_deref(), args.study.demos.as_deref())?;
    let replay = write_replay(&args)?;
    study.headline = Some(headline);
    write_summary(&study, &args.out)?;
    drop(lock);

    let out = args.out.display();
    println!(
        "study on `{}`: {} IRL iterations, best iteration {}, {:.1} s",
        study.irl.scenario, study.irl.iterations, study.irl.best.iteration, study.irl.wall_time_s
    );
    if let Some(h) = &study.headline {
        print_headline(h);
    }
    println!("  report:   {}", report_dir.join("report.md").display());
    println!("  rollouts: {out}/baseline/rollouts.mcap (Sarsa baseline), {out}/best/rollouts.mcap (IRL)");
    match replay {
        Some(path) => println!("  replay:   {}", path.display()),
        None => println!("  replay:   needs the `rerun` feature: `cargo run --release --features rerun -- view {out}`"),
    }
    println!("  summary:  {out}/summary.json");
    Ok(())
}

/// The .rrd replay of the run (`OUT/replay.rrd`, written by `pedirl
/// view`'s recorder), when this build has the `rerun` feature.
#[cfg(feature = "rerun")]
fn write_replay(args: &RunArgs) -> anyhow::Result<Option<PathBuf>> {
    let view = super::view::ViewArgs {
        run_dir: args.out.clone(),
        out: None,
        spawn: false,
        scenario: args.study.scenario.clone(),
        demos: args.study.demos.clone(),
        episodes: super::view::DEFAULT_EPISODES,
        seed: args.study.seed,
    };
    Ok(Some(super::view::record_run(&view)?.path))
}

/// Without the `rerun` feature there is no recorder: `run` says so and
/// `pedirl view` (built with the feature) writes the replay later.
#[cfg(not(feature = "rerun"))]
fn write_replay(_args: &RunArgs) -> anyhow::Result<Option<PathBuf>> {
    Ok(None)
}
