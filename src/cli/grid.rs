//! `pedirl grid ...`: IRL experiments on finite grid worlds, each writing
//! a report (docs/tabular.md).

use std::path::{Path, PathBuf};

use anyhow::Context;

/// The LP-IRL, apprenticeship, BIRL and learned-model experiments.
mod papers;
use clap::{Args, Subcommand, ValueEnum};

use pedirl::plot::FigureStyle;
use pedirl::tabular::experiment::{self, ExperimentRun};
use pedirl::tabular::metrics::reward_loss;
use pedirl::tabular::report::{write_report_with_sections, Report, Section};
use pedirl::tabular::{
    Cell, DemoConfig, FeatureMap, GradientConfig, GridWorld, IrlSolver, MaxCausalEnt, MaxEnt, MaxEntConfig, MceConfig,
    MceHorizon, SlipModel, SolverConfig, StartCells,
};

#[derive(Debug, Subcommand)]
pub enum GridCommand {
    /// 5x5 grid, sparse positive and negative rewards, 150 expert
    /// demonstrations, 750 gradient steps: does the largest recovered
    /// reward sit on the goal?
    #[command(name = "maxent-5x5")]
    Maxent5x5(EntropyArgs),
    /// 3x3 grid with one terminal reward of 1, then of 10: the recovered
    /// structure is the same, the scale is not.
    #[command(name = "maxent-scale")]
    MaxentScale(EntropyArgs),
    /// LP-IRL (Ng and Russell 2000) on the 5x5 grid with 30% noise: the
    /// recovered reward for several L1 weights lambda, and the
    /// sampled-trajectory version.
    #[command(name = "lp-irl")]
    LpIrl(papers::LpIrlArgs),
    /// Max-margin apprenticeship learning on the 5x5 grid with 30% random
    /// moves: the margin per iteration until it is below epsilon.
    #[command(name = "max-margin")]
    MaxMargin(papers::MaxMarginArgs),
    /// The projection method on a 32x32 grid with 64 macro-cells, 10 of
    /// them rewarded: distance and policy loss per iteration over seeds.
    #[command(name = "projection-32x32")]
    Projection32(papers::ProjectionArgs),
    /// Bayesian IRL (PolicyWalk) against apprenticeship learning on
    /// chaotic and nice 4x4 worlds.
    #[command(name = "birl-vs-al")]
    BirlVsAl(papers::BirlArgs),
    /// Apprenticeship learning with a learned model: value against the
    /// number of expert trials.
    #[command(name = "learned-model")]
    LearnedModel(papers::LearnedArgs),
}

/// The entropy IRL method an experiment runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EntropyMethod {
    /// Maximum entropy (Ziebart et al. 2008).
    Maxent,
    /// Maximum causal entropy, discounted (Ziebart 2010).
    MceDiscounted,
    /// Maximum causal entropy, finite horizon (the longest demonstration).
    MceFinite,
}

/// Options shared by the entropy IRL experiments.
#[derive(Debug, Args)]
pub struct EntropyArgs {
    /// Output directory (default runs/grid/<experiment>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed of the demonstrations: same seed, same report.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of expert demonstrations.
    #[arg(long, default_value_t = 150, value_parser = super::count::<usize, 1, { super::limits::MAX_GRID_DEMOS }>)]
    demos: usize,
    /// Gradient steps.
    #[arg(long, default_value_t = 750, value_parser = super::count::<usize, 1, { super::limits::MAX_GRID_ITERATIONS }>)]
    iterations: usize,
    /// Constant learning rate of the gradient ascent.
    #[arg(long, default_value_t = 0.05)]
    learning_rate: f64,
    /// Actions per demonstration at most.
    #[arg(long, default_value_t = 50)]
    max_steps: usize,
    /// The IRL method.
    #[arg(long, value_enum, default_value_t = EntropyMethod::Maxent)]
    method: EntropyMethod,
}

impl EntropyArgs {
    fn solver(&self) -> Box<dyn IrlSolver> {
        let gradient = GradientConfig {
            learning_rate: self.learning_rate,
            iterations: self.iterations,
            ..GradientConfig::default()
        };
        match self.method {
            EntropyMethod::Maxent => Box::new(MaxEnt { config: MaxEntConfig { gradient, ..MaxEntConfig::default() } }),
            EntropyMethod::MceDiscounted => {
                Box::new(MaxCausalEnt { config: MceConfig { gradient, ..MceConfig::default() } })
            }
            EntropyMethod::MceFinite => Box::new(MaxCausalEnt {
                config: MceConfig { gradient, horizon: MceHorizon::Finite(None), ..MceConfig::default() },
            }),
        }
    }

    fn demo_config(&self) -> DemoConfig {
        DemoConfig { count: self.demos, max_steps: self.max_steps, seed: self.seed }
    }

    fn out(&self, name: &str) -> PathBuf {
        self.out.clone().unwrap_or_else(|| super::default_out("grid").join(name))
    }
}

pub fn run(cmd: GridCommand) -> anyhow::Result<()> {
    match cmd {
        GridCommand::Maxent5x5(args) => maxent_5x5(&args),
        GridCommand::MaxentScale(args) => maxent_scale(&args),
        GridCommand::LpIrl(args) => papers::lp_irl(&args),
        GridCommand::MaxMargin(args) => papers::max_margin(&args),
        GridCommand::Projection32(args) => papers::projection(&args),
        GridCommand::BirlVsAl(args) => papers::birl_vs_al(&args),
        GridCommand::LearnedModel(args) => papers::learned_model(&args),
    }
}

/// The 5x5 world: a terminal goal (+1) in the top right, a lesser
/// terminal exit (+0.3) in the top left and two pits (-1); 80 % success,
/// perpendicular slips. (A positive non-terminal cell would make the
/// expert circle there forever, never ending a demonstration.)
fn five_by_five() -> GridWorld {
    let goal = Cell { x: 4, y: 4 };
    let exit = Cell { x: 0, y: 4 };
    GridWorld {
        width: 5,
        height: 5,
        success: 0.8,
        slip: SlipModel::Perpendicular,
        terminal: vec![goal, exit],
        absorbing: vec![],
        rewards: vec![(goal, 1.0), (exit, 0.3), (Cell { x: 2, y: 2 }, -1.0), (Cell { x: 3, y: 1 }, -1.0)],
        gamma: 0.9,
        start: StartCells::UniformNonTerminal,
    }
}

/// The 3x3 world with a terminal goal of reward `goal` in the top right.
fn three_by_three(goal_reward: f64) -> GridWorld {
    let goal = Cell { x: 2, y: 2 };
    GridWorld { width: 3, height: 3, terminal: vec![goal], rewards: vec![(goal, goal_reward)], ..five_by_five() }
}

fn one_run(label: &str, grid: &GridWorld, args: &EntropyArgs) -> anyhow::Result<ExperimentRun> {
    let features = FeatureMap::one_hot(grid.n_states());
    let solver = args.solver();
    experiment::run(label, grid, &features, &args.demo_config(), solver.as_ref(), &SolverConfig::default())
        .with_context(|| format!("experiment run '{label}' failed"))
}

fn finish(dir: &Path, report: &Report) -> anyhow::Result<()> {
    finish_with_sections(dir, report, &[])
}

/// Writes the report with extra sections and prints its summary.
fn finish_with_sections(dir: &Path, report: &Report, sections: &[Section]) -> anyhow::Result<()> {
    let files = write_report_with_sections(dir, report, sections, &FigureStyle::default())
        .with_context(|| format!("cannot write the report into {}", dir.display()))?;
    for run in &report.runs {
        let (t, r) = (run.true_peak(), run.recovered_peak());
        outln!(
            "{}: {} — policy loss {:.4}, reward loss {:.4}, true peak ({}, {}), recovered peak ({}, {})",
            report.name,
            run.label,
            run.policy_loss,
            run.reward_loss,
            t.cell.x,
            t.cell.y,
            r.cell.x,
            r.cell.y
        );
    }
    for f in &report.findings {
        outln!("  {f}");
    }
    outln!("wrote {} files into {}", files.len(), dir.display());
    Ok(())
}

fn maxent_5x5(args: &EntropyArgs) -> anyhow::Result<()> {
    let name = "maxent-5x5";
    let run = one_run("5x5 sparse rewards", &five_by_five(), args)?;
    let (t, r) = (run.true_peak(), run.recovered_peak());
    let verdict = if t.cell == r.cell { "sits on" } else { "misses" };
    let findings = vec![format!(
        "The largest recovered reward ({:.3} at ({}, {})) {verdict} the true goal ({}, {}).",
        r.reward, r.cell.x, r.cell.y, t.cell.x, t.cell.y
    )];
    let report = Report {
        name: name.into(),
        description: format!(
            "{} IRL with one-hot features on a 5x5 grid (terminal goal +1, terminal exit +0.3, pits -1), {} demonstrations of a value-iteration expert, {} gradient steps.",
            run.solver, args.demos, args.iterations
        ),
        runs: vec![run],
        findings,
    };
    finish(&args.out(name), &report)
}

fn maxent_scale(args: &EntropyArgs) -> anyhow::Result<()> {
    let name = "maxent-scale";
    let small = one_run("goal reward 1", &three_by_three(1.0), args)?;
    let large = one_run("goal reward 10", &three_by_three(10.0), args)?;
    let structure = reward_loss(&small.solution.reward, &large.solution.reward)?;
    let spread = |r: &[f64]| {
        r.iter().copied().fold(f64::NEG_INFINITY, f64::max) - r.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let true_ratio = spread(&large.true_reward) / spread(&small.true_reward);
    let recovered_ratio = spread(&large.solution.reward) / spread(&small.solution.reward);
    let findings = vec![
        format!("Structure: the normalised recovered rewards differ by {structure:.4} (L2); the peaks are at ({}, {}) and ({}, {}).",
            small.recovered_peak().cell.x, small.recovered_peak().cell.y, large.recovered_peak().cell.x, large.recovered_peak().cell.y),
        format!("Scale: the true rewards' ranges differ by a factor {true_ratio:.2}, the recovered ones by {recovered_ratio:.2} (the expert behaves the same at both scales, so demonstrations cannot reveal it)."),
    ];
    let report = Report {
        name: name.into(),
        description: format!(
            "{} IRL on a 3x3 grid whose only reward is a terminal goal of 1, then of 10; {} demonstrations each, {} gradient steps.",
            small.solver, args.demos, args.iterations
        ),
        runs: vec![small, large],
        findings,
    };
    finish(&args.out(name), &report)
}
