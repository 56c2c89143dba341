//! `pedirl run`: the whole study in one command: the Sarsa(lambda)
//! baseline and IRL on a scenario and its demonstrations (the default maze
//! and data/maze-demos.mcap without flags), the report, the rollouts as
//! MCAP and the .rrd replay, with the headline numbers in summary.json.

use std::path::{Path, PathBuf};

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
    let replay = write_replay(&args.out);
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
        None => println!("  replay:   not written by this build; `pedirl view {out}` makes it (see docs/report.md)"),
    }
    println!("  summary:  {out}/summary.json");
    Ok(())
}

/// The .rrd replay of the run in `out`, if this build can write one.
///
/// The rerun recording comes from `pedirl view` (a separate branch, behind
/// the `rerun` cargo feature); until it is merged, `run` writes none and
/// says so.
fn write_replay(_out: &Path) -> Option<PathBuf> {
    None
}
