//! `pedirl grid lp-irl | max-margin | projection-32x32 | birl-vs-al |
//! learned-model`: the experiments of the LP-IRL, apprenticeship, Bayesian
//! IRL and learned-model papers (pedirl::tabular::studies).

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};

use pedirl::tabular::studies::birl_vs_al::BirlVsAlStudy;
use pedirl::tabular::studies::learned::LearnedModelStudy;
use pedirl::tabular::studies::lp_lambda::LpLambdaStudy;
use pedirl::tabular::studies::max_margin::{FeatureChoice, MaxMarginStudy};
use pedirl::tabular::studies::projection::ProjectionStudy;
use pedirl::tabular::{ApprenticeshipMethod, BirlConfig, RewardPrior};

use super::finish_with_sections;

/// Output directory: `--out` or runs/grid/<experiment>.
fn out_dir(out: &Option<PathBuf>, name: &str) -> PathBuf {
    out.clone().unwrap_or_else(|| crate::cli::default_out("grid").join(name))
}

/// Options of `pedirl grid lp-irl`.
#[derive(Debug, Args)]
pub struct LpIrlArgs {
    /// Output directory (default runs/grid/lp-irl).
    #[arg(long)]
    out: Option<PathBuf>,
    /// L1 weights lambda to try, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 0.25, 0.5, 0.75, 1.0, 1.05, 1.5, 2.0])]
    lambdas: Vec<f64>,
    /// Expert demonstrations of the sampled-trajectory version.
    #[arg(long, default_value_t = 200, value_parser = crate::cli::count::<usize, 1, { crate::cli::limits::MAX_GRID_DEMOS }>)]
    demos: usize,
    /// Seed of those demonstrations.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Features of `pedirl grid max-margin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Features {
    /// One indicator per state.
    OneHot,
    /// One indicator per 2x2 macro-cell.
    Macro2,
}

/// Options of `pedirl grid max-margin`.
#[derive(Debug, Args)]
pub struct MaxMarginArgs {
    /// Output directory (default runs/grid/max-margin).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stop once the margin is at most this.
    #[arg(long, default_value_t = 0.01)]
    epsilon: f64,
    /// Reward features of the apprentice.
    #[arg(long, value_enum, default_value_t = Features::OneHot)]
    features: Features,
}

/// Options of `pedirl grid projection-32x32`.
#[derive(Debug, Args)]
pub struct ProjectionArgs {
    /// Output directory (default runs/grid/projection-32x32).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of seeds (random reward weights), 0, 1, ...
    #[arg(long, default_value_t = 5, value_parser = crate::cli::count::<u64, 1, { crate::cli::limits::MAX_GRID_REPEATS }>)]
    seeds: u64,
    /// Iterations per seed.
    #[arg(long, default_value_t = 30, value_parser = crate::cli::count::<usize, 1, { crate::cli::limits::MAX_GRID_ITERATIONS }>)]
    iterations: usize,
}

/// Prior of `pedirl grid birl-vs-al`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Prior {
    /// Flat.
    Uniform,
    /// Normal, standard deviation 0.5.
    Gaussian,
    /// Laplace, scale 0.5.
    Laplace,
    /// Beta(1/2, 1/2) on the rescaled reward.
    Beta,
}

/// Options of `pedirl grid birl-vs-al`.
#[derive(Debug, Args)]
pub struct BirlArgs {
    /// Output directory (default runs/grid/birl-vs-al).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worlds per kind.
    #[arg(long, default_value_t = 10, value_parser = crate::cli::count::<usize, 1, { crate::cli::limits::MAX_GRID_REPEATS }>)]
    runs: usize,
    /// First seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// PolicyWalk steps.
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Steps discarded before the posterior mean.
    #[arg(long, default_value_t = 40_000)]
    burn_in: usize,
    /// Keep every n-th step after the burn-in.
    #[arg(long, default_value_t = 1)]
    thinning: usize,
    /// Confidence alpha in the expert.
    #[arg(long, default_value_t = 10.0)]
    alpha: f64,
    /// Reward prior.
    #[arg(long, value_enum, default_value_t = Prior::Uniform)]
    prior: Prior,
    /// Apprenticeship method to compare with.
    #[arg(long, value_enum, default_value_t = Method::Projection)]
    method: Method,
}

/// Apprenticeship method of `pedirl grid birl-vs-al`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Max-margin (second-order-cone program).
    MaxMargin,
    /// Projection.
    Projection,
}

/// Options of `pedirl grid learned-model`.
#[derive(Debug, Args)]
pub struct LearnedArgs {
    /// Output directory (default runs/grid/learned-model).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Numbers of expert trials, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1, 2, 3, 5, 10, 20, 50])]
    trials: Vec<usize>,
    /// Seeds per number of trials.
    #[arg(long, default_value_t = 5, value_parser = crate::cli::count::<usize, 1, { crate::cli::limits::MAX_GRID_REPEATS }>)]
    seeds: usize,
    /// Stop once within this of the expert's value.
    #[arg(long, default_value_t = 0.01)]
    epsilon: f64,
}

pub fn lp_irl(args: &LpIrlArgs) -> anyhow::Result<()> {
    let mut study = LpLambdaStudy { lambdas: args.lambdas.clone(), ..LpLambdaStudy::default() };
    study.demos.count = args.demos;
    study.demos.seed = args.seed;
    let bar = crate::cli::progress_bar(study.lambdas.len() as u64 + 1, "LPs");
    let (report, sections) = study.run(&mut || bar.inc(1)).context("LP-IRL experiment failed")?;
    bar.finish_and_clear();
    finish_with_sections(&out_dir(&args.out, &report.name), &report, &sections)
}

pub fn max_margin(args: &MaxMarginArgs) -> anyhow::Result<()> {
    let mut study = MaxMarginStudy::default();
    study.apprenticeship.epsilon = args.epsilon;
    study.features = match args.features {
        Features::OneHot => FeatureChoice::OneHot,
        Features::Macro2 => FeatureChoice::MacroCells(2),
    };
    let (report, sections) = study.run().context("max-margin experiment failed")?;
    finish_with_sections(&out_dir(&args.out, &report.name), &report, &sections)
}

pub fn projection(args: &ProjectionArgs) -> anyhow::Result<()> {
    let mut study = ProjectionStudy { seeds: (0..args.seeds).collect(), ..ProjectionStudy::default() };
    study.apprenticeship.max_iterations = args.iterations;
    let bar = crate::cli::progress_bar(args.seeds, "seeds");
    let (report, sections) = study.run(&mut || bar.inc(1)).context("projection experiment failed")?;
    bar.finish_and_clear();
    finish_with_sections(&out_dir(&args.out, &report.name), &report, &sections)
}

pub fn birl_vs_al(args: &BirlArgs) -> anyhow::Result<()> {
    let prior = match args.prior {
        Prior::Uniform => RewardPrior::Uniform,
        Prior::Gaussian => RewardPrior::Gaussian { std: 0.5 },
        Prior::Laplace => RewardPrior::Laplace { scale: 0.5 },
        Prior::Beta => RewardPrior::Beta { a: 0.5, b: 0.5 },
    };
    let mut study = BirlVsAlStudy {
        runs: args.runs,
        seed: args.seed,
        birl: BirlConfig {
            samples: args.samples,
            burn_in: args.burn_in,
            thinning: args.thinning,
            alpha: args.alpha,
            prior,
            ..BirlConfig::default()
        },
        ..BirlVsAlStudy::default()
    };
    study.apprenticeship.method = match args.method {
        Method::MaxMargin => ApprenticeshipMethod::MaxMargin,
        Method::Projection => ApprenticeshipMethod::Projection,
    };
    let bar = crate::cli::progress_bar(4 * args.runs as u64, "fits");
    let (report, sections) = study.run(&mut || bar.inc(1)).context("BIRL experiment failed")?;
    bar.finish_and_clear();
    finish_with_sections(&out_dir(&args.out, &report.name), &report, &sections)
}

pub fn learned_model(args: &LearnedArgs) -> anyhow::Result<()> {
    let mut study =
        LearnedModelStudy { expert_trials: args.trials.clone(), seeds: args.seeds, ..LearnedModelStudy::default() };
    study.config.epsilon = args.epsilon;
    let bar = crate::cli::progress_bar((args.trials.len() * args.seeds) as u64, "runs");
    let (report, sections) = study.run(&mut || bar.inc(1)).context("learned-model experiment failed")?;
    bar.finish_and_clear();
    finish_with_sections(&out_dir(&args.out, &report.name), &report, &sections)
}
