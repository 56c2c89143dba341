//! `pedirl run`: the whole study in one command: the Sarsa(lambda)
//! baseline and IRL on a scenario and its demonstrations (the default maze
//! and the shipped data/maze-demos.mcap, both embedded, without flags), the report, the rollouts as
//! MCAP and the .rrd replay, with the headline numbers in summary.json.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use pedirl::report::write_study_report;
use pedirl::study::{OpenOptions, ReplayedDemonstrations, StudyRun};

use super::report::print_headline;
use super::study::{StudyArgs, StudyProgress};

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub(super) study: StudyArgs,
    /// Output directory.
    #[arg(long, default_value = "runs/study")]
    pub(super) out: PathBuf,
    /// Print the summary (summary.json, with the headline) as JSON on
    /// stdout instead of the text summary.
    #[arg(long)]
    json: bool,
}

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    if args.study.printed_config()? {
        return Ok(());
    }
    let started = Instant::now();
    let study = args.study.study()?;
    let mut progress = StudyProgress::new();
    let (mut summary, lock) = study.run(&args.out, args.study.resume, &mut |e| progress.show(e))?;
    let finished = StudyRun::open(&args.out, &OpenOptions::default())?;
    let report_dir = finished.files.report_dir();
    noteln!("writing the report into {}", report_dir.display());
    // The demonstrations as the study read and replayed them: the real
    // traces of the report and the demonstrations of the recording.
    let demos = study.demonstrations();
    let headline = write_study_report(&finished, &demos.selected.set, &report_dir)?;
    let replay = write_replay(&finished, demos, study.config().seed)?;
    summary.headline = Some(headline);
    summary.write(&finished.files.summary())?;
    drop(lock);
    let total_s = started.elapsed().as_secs_f64();

    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    let out = args.out.display();
    outln!(
        "study on `{}`: {} IRL iterations, best iteration {}; {:.1} s in all, of which IRL {:.1} s (the rest: \
         demonstrations, baseline, comparison rollouts, report, replay)",
        summary.irl.scenario,
        summary.irl.iterations,
        summary.irl.best.iteration,
        total_s,
        summary.irl.wall_time_s
    );
    if let Some(h) = &summary.headline {
        print_headline(h)?;
    }
    outln!("  report:   {}", report_dir.join("report.md").display());
    outln!("  rollouts: {out}/baseline/rollouts.mcap (Sarsa baseline), {out}/best/rollouts.mcap (IRL)");
    match replay {
        Some(path) => outln!("  replay:   {}", path.display()),
        None => outln!("  replay:   needs the `rerun` feature: `cargo run --release --features rerun -- view {out}`"),
    }
    outln!("  summary:  {out}/summary.json");
    Ok(())
}

/// The .rrd replay of the run (`OUT/replay.rrd`), when this build has the
/// `rerun` feature.
#[cfg(feature = "rerun")]
fn write_replay(run: &StudyRun, demos: &ReplayedDemonstrations, seed: u64) -> anyhow::Result<Option<PathBuf>> {
    Ok(Some(pedirl::view::record_study(run, demos, None, super::view::DEFAULT_EPISODES, seed)?.path))
}

/// Without the `rerun` feature there is no recorder: `run` says so and
/// `pedirl view` (built with the feature) writes the replay later.
#[cfg(not(feature = "rerun"))]
fn write_replay(_run: &StudyRun, _demos: &ReplayedDemonstrations, _seed: u64) -> anyhow::Result<Option<PathBuf>> {
    Ok(None)
}
