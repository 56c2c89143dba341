//! Command definitions and dispatch.

// First, so that its macros are in scope in every command module.
#[macro_use]
mod output;
mod progress;

mod bench;
mod compare;
mod crossval;
mod demos;
mod export;
mod grid;
mod import;
mod irl;
mod replay;
mod report;
mod returns;
mod rollout;
mod run;
mod scenario;
mod study;
mod sweep;
mod train;
mod view;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

pub use output::{stderr_line, stdout_error, StdoutError};

use pedirl::scenario::Scenario;

/// pedirl: learn trustworthy pedestrian walking behaviour from real
/// trajectories with inverse reinforcement learning.
#[derive(Debug, Parser)]
#[command(name = "pedirl", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Scenario tools.
    #[command(subcommand)]
    Scenario(scenario::ScenarioCommand),
    /// Import a recording (Juelich, CSV, ETH, JuPedSim SQLite, or pedirl
    /// MCAP) into pedirl MCAP.
    Import(import::ImportArgs),
    /// Export trajectories (pedirl MCAP) for PedPy and JuPedSim: PedPy's
    /// text format or JuPedSim's SQLite trajectory file.
    Export(export::ExportArgs),
    /// Replay trajectories in a scenario: sensed states, fitted actions,
    /// wall penetration.
    Replay(replay::ReplayArgs),
    /// Demonstration tools.
    #[command(subcommand)]
    Demos(demos::DemosCommand),
    /// Train a learner (Sarsa(lambda) baseline) on a scenario.
    Train(train::TrainArgs),
    /// Run a trained policy and record its episodes into MCAP.
    Rollout(rollout::RolloutArgs),
    /// Inverse RL from demonstrations, compared with the Sarsa baseline.
    Irl(irl::IrlArgs),
    /// Compare learned paths with real traces (Procrustes, speed, Frechet,
    /// DTW, ...) and an IRL run's feature expectations with f_demo.
    Compare(compare::CompareArgs),
    /// Each demonstrated walk's return under an IRL run's learned reward
    /// against the learned pedestrian's walks from the same start.
    Returns(returns::ReturnsArgs),
    /// The whole study: baseline, IRL, report, rollouts and replay, with
    /// the headline numbers (default maze and demonstrations).
    Run(run::RunArgs),
    /// k-fold cross-validation of a study over its demonstrations: IRL
    /// fitted k times, each without one fold, and the held-out
    /// log-likelihood pooled so that every demonstration is held out once.
    Crossval(crossval::CrossvalArgs),
    /// Figures and a Markdown report for an IRL run directory.
    Report(report::ReportArgs),
    /// Log an IRL run into a rerun recording (.rrd): walls, goal,
    /// demonstrations and learned paths, reward and speed plots (needs the
    /// `rerun` feature).
    View(view::ViewArgs),
    /// Sweeps of studies over recordings, settings and seeds, locally or
    /// as a Slurm job array, and their aggregate (docs/sweeps.md).
    #[command(subcommand)]
    Sweep(sweep::SweepCommand),
    /// IRL experiments on finite grid worlds with known rewards.
    #[command(subcommand)]
    Grid(grid::GridCommand),
    /// Measure steps per second of the hot loops and peak memory.
    Bench(bench::BenchArgs),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Scenario(cmd) => scenario::run(cmd),
        Command::Import(args) => import::run(args),
        Command::Export(args) => export::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Demos(cmd) => demos::run(cmd),
        Command::Train(args) => train::run(args),
        Command::Rollout(args) => rollout::run(args),
        Command::Irl(args) => irl::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Returns(args) => returns::run(args),
        Command::Run(args) => run::run(args),
        Command::Crossval(args) => crossval::run(args),
        Command::Report(args) => report::run(args),
        Command::View(args) => view::run(args),
        Command::Sweep(cmd) => sweep::run(cmd),
        Command::Grid(cmd) => grid::run(cmd),
        Command::Bench(args) => bench::run(args),
    }
}

/// Loads `--scenario FILE`, or the embedded default maze without it.
fn load_scenario(path: Option<&Path>) -> anyhow::Result<Scenario> {
    Ok(pedirl::study::load_scenario(path)?)
}

/// Progress over `total` units: a bar on a terminal, plain lines otherwise.
fn progress_bar(total: u64, unit: &str) -> progress::Progress {
    progress::Progress::new(total, unit)
}

/// Refuses an output file that is one of the command's inputs, a device, a
/// FIFO or a directory (`pedirl::store::output`), before any work is done.
fn check_output(out: &Path, inputs: &[Option<&Path>]) -> anyhow::Result<()> {
    let inputs: Vec<&Path> = inputs.iter().flatten().copied().collect();
    Ok(pedirl::store::output::check_not_input(out, &inputs)?)
}

/// Where a command that reads a finished study finds its scenario and
/// demonstrations when they are not where its summary.json recorded them.
#[derive(Debug, clap::Args)]
struct StudyInputs {
    /// Scenario TOML file (default: the one recorded in summary.json).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Demonstrations (pedirl MCAP; default: the ones recorded in
    /// summary.json).
    #[arg(long)]
    demos: Option<PathBuf>,
}

impl StudyInputs {
    /// The files given, for [`check_not_a_study_input`].
    fn paths(&self) -> [Option<&Path>; 2] {
        [self.scenario.as_deref(), self.demos.as_deref()]
    }

    /// How [`pedirl::study::StudyRun::open`] reads them.
    fn open_options(&self) -> pedirl::study::OpenOptions {
        pedirl::study::OpenOptions { scenario: self.scenario.clone(), demos: self.demos.clone() }
    }
}

/// [`check_output`] for a command that reads a finished study in
/// `run_dir`: `out` may be none of `inputs` and no file of the run
/// directory, its `best/` or its `baseline/`, but for `own` (the file the
/// command writes there by default).
fn check_not_a_study_input(
    out: &Path,
    run_dir: &Path,
    inputs: &[Option<&Path>],
    own: Option<&Path>,
) -> anyhow::Result<()> {
    let files = pedirl::study::StudyFiles::new(run_dir);
    let mut study_files = Vec::new();
    for dir in [run_dir.to_path_buf(), files.irl().best_dir(), files.baseline_dir()] {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        study_files.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file() && Some(p.as_path()) != own));
    }
    let all: Vec<Option<&Path>> = inputs.iter().copied().chain(study_files.iter().map(|p| Some(p.as_path()))).collect();
    check_output(out, &all)
}

/// Limits of the command line's count and duration flags (library limits
/// live with their validators); each is far above any real use and far
/// below what exhausts memory or time. Listed in docs/robustness.md.
pub(crate) mod limits {
    /// `demos synth --walkers`: every walk is held until the file is
    /// written (about 10 kB each); 10,000 walkers are 100 MB.
    pub const MAX_WALKERS: u64 = 10_000;
    /// `grid --demos`: demonstrations are held in memory and each gradient
    /// step visits them all.
    pub const MAX_GRID_DEMOS: u64 = 100_000;
    /// `grid --iterations`: gradient or apprenticeship steps; a million
    /// take hours on the largest grid.
    pub const MAX_GRID_ITERATIONS: u64 = 1_000_000;
    /// `grid --runs`, `--seeds`: repetitions of a whole experiment.
    pub const MAX_GRID_REPEATS: u64 = 1_000;
    /// `bench --seconds`: per mode and thread count (eight measurements);
    /// an hour each is already a working day, and 1e20 s overflowed the
    /// timer.
    pub const MAX_BENCH_SECONDS: f64 = 3600.0;
    /// `returns --rollouts-per-start`: every rollout may run to the step
    /// limit, and 10,000 from each of a few hundred starts take hours.
    pub const MAX_ROLLOUTS_PER_START: u64 = 10_000;
}

/// clap parser of a whole number in `[MIN, MAX]`, naming the range.
fn count<T: TryFrom<u64>, const MIN: u64, const MAX: u64>(text: &str) -> Result<T, String> {
    let value: u64 = text.trim().parse().map_err(|_| format!("expected a whole number in [{MIN}, {MAX}]"))?;
    if !(MIN..=MAX).contains(&value) {
        return Err(format!("{value} is outside [{MIN}, {MAX}]"));
    }
    T::try_from(value).map_err(|_| format!("{value} does not fit this machine"))
}

/// Default output directory under `runs/`.
fn default_out(name: &str) -> PathBuf {
    PathBuf::from("runs").join(name)
}
