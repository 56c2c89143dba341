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
    /// IRL run directory written by `pedirl irl` or `pedirl run`
    /// (summary.json, best/, baseline/).
    run_dir: PathBuf,
    /// Output file (default RUN_DIR/replay.rrd).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Open the recording in the rerun viewer (the `rerun` executable on
    /// PATH, from `pip install rerun-sdk==0.36.3`).
    #[arg(long)]
    spawn: bool,
    #[command(flatten)]
    inputs: super::StudyInputs,
    /// Episodes of the baseline and of the IRL policy to run and draw.
    #[arg(long, default_value_t = DEFAULT_EPISODES)]
    episodes: u64,
    /// Seed of those episodes' start draws and choices.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[cfg(feature = "rerun")]
pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    use pedirl::study::StudyRun;

    if let Some(out) = &args.out {
        check_not_a_run_input(out, &args)?;
    }
    let run = StudyRun::open(&args.run_dir, &args.inputs.open_options())?;
    // The default recording goes into the run directory: locked, so that a
    // run still writing there is refused and what a killed one left is
    // removed.
    let lock = match &args.out {
        None => Some(pedirl::store::lock::DirLock::acquire(&args.run_dir)?),
        Some(_) => None,
    };
    let demos = run.replayed_demonstrations()?;
    let recorded = pedirl::view::record_study(&run, &demos, args.out.as_deref(), args.episodes, args.seed)?;
    drop(lock);
    for note in demos.notes() {
        noteln!("{note}");
    }
    outln!(
        "wrote {} ({} bytes): {} demonstrations, {} baseline and {} IRL episodes on `{}`, {} entities",
        recorded.path.display(),
        recorded.bytes,
        recorded.demonstrations,
        recorded.baseline_episodes,
        recorded.irl_episodes,
        recorded.scenario,
        recorded.summary.entities.len()
    );
    let version = pedirl::view::viewer_version();
    if args.spawn {
        open_viewer(&recorded.path, &version)
    } else {
        outln!("open it with `rerun {}` (viewer: pip install rerun-sdk=={version})", recorded.path.display());
        Ok(())
    }
}

/// Refuses `--out` onto a file the recording is made from: the scenario,
/// the demonstrations, or a file of the run directory (or of its `best/`
/// and `baseline/`) other than its own `replay.rrd`.
#[cfg(feature = "rerun")]
fn check_not_a_run_input(out: &std::path::Path, args: &ViewArgs) -> anyhow::Result<()> {
    let replay = pedirl::study::StudyFiles::new(&args.run_dir).replay();
    super::check_not_a_study_input(out, &args.run_dir, &args.inputs.paths(), Some(&replay))
}

#[cfg(not(feature = "rerun"))]
pub fn run(args: ViewArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "`pedirl view {}` needs the `rerun` feature, which this build of pedirl lacks; \
         rebuild with `cargo build --release --features rerun` \
         (or run `cargo run --release --features rerun -- view RUN_DIR`), see docs/view.md",
        args.run_dir.display()
    )
}

/// Starts the `rerun` viewer on `path` without waiting for it.
#[cfg(feature = "rerun")]
fn open_viewer(path: &std::path::Path, version: &str) -> anyhow::Result<()> {
    use anyhow::Context;

    match std::process::Command::new("rerun").arg(path).spawn() {
        Ok(_viewer) => {
            outln!("opened {} in the rerun viewer", path.display());
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => anyhow::bail!(
            "--spawn: no `rerun` executable on PATH; install the viewer with `pip install rerun-sdk=={version}` \
             and open the recording (already written) with `rerun {}`",
            path.display()
        ),
        Err(e) => Err(e).context("starting the rerun viewer"),
    }
}
