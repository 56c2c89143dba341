//! The report of an IRL study: figures (SVG, drawn with [`super::plot`])
//! and a Markdown page with the headline numbers and the metrics table.
//!
//! [`Report::build`] computes everything from a run's results (the
//! comparisons of [`crate::analysis`], the reward map, the curves);
//! [`Report::write`] writes `report.md` and `figures/*.svg` atomically.

mod figures;
mod markdown;
mod reward_map;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::compare::{compare_paths, FeatureComparison, PathComparison, DEFAULT_POINTS, DEFAULT_RANDOM_DRAWS};
use crate::analysis::{feature_curve_fit, AnalysisError, ProcrustesFit};
use crate::irl::run::{BestIteration, LearnedReward};
use crate::irl::{IrlModel, IterationRecord};
use crate::learners::Evaluation;
use crate::output::atomic::write_bytes_atomically;
use crate::output::plot::{FigureStyle, Grid, PlotError};
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;

pub use markdown::number as format_metric;
pub use reward_map::{reward_grid, RewardMapConfig};

/// Settings of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportConfig {
    /// Points per path after arc-length resampling (path metrics).
    pub points: usize,
    /// Random vectors averaged for P_random.
    pub random_draws: usize,
    /// Seed of those vectors.
    pub seed: u64,
    /// Bins of the speed histogram.
    pub speed_bins: usize,
    /// Most paths of one group drawn in the arena figure (all are measured).
    pub max_drawn_paths: usize,
    /// The reward heat map.
    pub reward_map: RewardMapConfig,
    /// Figure layout.
    pub style: FigureStyle,
}

impl Default for ReportConfig {
    fn default() -> Self {
        Self {
            points: DEFAULT_POINTS,
            random_draws: DEFAULT_RANDOM_DRAWS,
            seed: 0,
            speed_bins: 30,
            max_drawn_paths: 100,
            reward_map: RewardMapConfig::default(),
            style: FigureStyle::default(),
        }
    }
}

/// What a finished study produced, as read from its run directory.
#[derive(Debug, Clone, Copy)]
pub struct StudyResults<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Real traces (the demonstrations after the scenario's selection).
    pub real: &'a TrajectorySet,
    /// Rollouts of the Sarsa(lambda) baseline's greedy policy.
    pub baseline_paths: &'a TrajectorySet,
    /// Rollouts of the best IRL iteration's soft policy.
    pub irl_paths: &'a TrajectorySet,
    /// The baseline's evaluation on the comparison rollouts.
    pub baseline: &'a Evaluation,
    /// The IRL policy's evaluation on the comparison rollouts.
    pub irl: &'a Evaluation,
    /// The fitted model (features, f_demo, demonstrated route).
    pub model: &'a IrlModel,
    /// Every iteration's record.
    pub records: &'a [IterationRecord],
    /// The best iteration's reward.
    pub reward: &'a LearnedReward,
}

/// The numbers a study is summed up by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Headline {
    /// Demonstrated route (the route test).
    pub route: Option<String>,
    /// Share of baseline rollouts taking the route to the goal.
    pub route_share_baseline: f64,
    /// Share of IRL rollouts taking the route to the goal.
    pub route_share_irl: f64,
    /// Baseline success rate.
    pub success_baseline: f64,
    /// IRL success rate.
    pub success_irl: f64,
    /// Best IRL iteration (its f_pi gives P).
    pub best_iteration: u32,
    /// The study's P: Procrustes disparity of the f_pi curve onto f_demo.
    pub p: f64,
    /// P_random.
    pub p_random: f64,
    /// Mean Procrustes disparity of IRL paths to their nearest real trace.
    pub procrustes_irl_vs_real: Option<f64>,
    /// The same for the baseline's paths.
    pub procrustes_baseline_vs_real: Option<f64>,
    /// Mean disparity of each real trace to its nearest other real trace.
    pub procrustes_real_vs_real: Option<f64>,
}

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A comparison failed.
    #[error("{what}: {source}")]
    Analysis {
        /// Which comparison.
        what: String,
        /// Cause.
        source: AnalysisError,
    },
    /// A figure failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The run has no iteration records.
    #[error("the run has no IRL iterations to report")]
    NoIterations,
    /// The best iteration's f_pi does not match f_demo.
    #[error("iteration {iteration} has {got} features but f_demo has {expected}")]
    FeatureCount {
        /// Iteration.
        iteration: u32,
        /// f_pi length.
        got: usize,
        /// f_demo length.
        expected: usize,
    },
    /// A report file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

/// Everything the report shows, computed.
#[derive(Debug, Clone)]
pub struct Report<'a> {
    /// The inputs.
    pub results: StudyResults<'a>,
    /// The settings.
    pub config: ReportConfig,
    /// The headline numbers.
    pub headline: Headline,
    /// Baseline paths against the real traces.
    pub baseline_vs_real: PathComparison,
    /// IRL paths against the real traces.
    pub irl_vs_real: PathComparison,
    /// P and P_random of the best iteration.
    pub features: FeatureComparison,
    /// The f_pi curve fitted onto the f_demo curve (Figure 7).
    pub feature_fit: ProcrustesFit,
    /// The learned reward over the arena.
    pub reward_map: Grid,
}

/// Names of the figure files, in report order.
pub const FIGURES: [&str; 6] = [
    "paths.svg",
    "convergence-gradient.svg",
    "convergence-behaviour.svg",
    "feature-curves.svg",
    "reward.svg",
    "speeds.svg",
];

impl<'a> Report<'a> {
    /// Computes the comparisons, curves and reward map of `results`.
    pub fn build(results: StudyResults<'a>, config: ReportConfig) -> Result<Self, ReportError> {
        let best = BestIteration::select(results.records).ok_or(ReportError::NoIterations)?;
        let f_demo = &results.model.f_demo.mean;
        let f_pi = results
            .records
            .iter()
            .find(|r| r.iteration == best.iteration)
            .map(|r| r.f_pi.as_slice())
            .unwrap_or_default();
        if f_pi.len() != f_demo.len() {
            return Err(ReportError::FeatureCount { iteration: best.iteration, got: f_pi.len(), expected: f_demo.len() });
        }
        let analysis = |what: &str| {
            let what = what.to_string();
            move |source| ReportError::Analysis { what, source }
        };
        let features = FeatureComparison::compute(f_demo, f_pi, best.iteration, config.random_draws, config.seed)
            .map_err(analysis("P and P_random"))?;
        let feature_fit = feature_curve_fit(f_demo, f_pi, false).map_err(analysis("fitting f_pi onto f_demo"))?;
        let scenario = results.scenario;
        let baseline_vs_real = compare_paths(scenario, results.real, results.baseline_paths, config.points)
            .map_err(analysis("comparing the baseline's paths with the real traces"))?;
        let irl_vs_real = compare_paths(scenario, results.real, results.irl_paths, config.points)
            .map_err(analysis("comparing the IRL paths with the real traces"))?;
        let reward_map = reward_grid(scenario, results.model, results.reward, &config.reward_map);
        let route = results.model.demonstrated_route.clone();
        let share = |e: &Evaluation| route.as_deref().map_or(0.0, |r| e.route_goal_share(r));
        let headline = Headline {
            route_share_baseline: share(results.baseline),
            route_share_irl: share(results.irl),
            route: route.clone(),
            success_baseline: results.baseline.success_rate,
            success_irl: results.irl.success_rate,
            best_iteration: best.iteration,
            p: features.p,
            p_random: features.p_random,
            procrustes_irl_vs_real: irl_vs_real.learned.procrustes_nearest_real.map(|s| s.mean),
            procrustes_baseline_vs_real: baseline_vs_real.learned.procrustes_nearest_real.map(|s| s.mean),
            procrustes_real_vs_real: irl_vs_real.real_spread.procrustes_nearest_other.map(|s| s.mean),
        };
        Ok(Self { results, config, headline, baseline_vs_real, irl_vs_real, features, feature_fit, reward_map })
    }

    /// Writes `dir/report.md` and `dir/figures/*.svg`; returns the report
    /// file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ReportError> {
        let figures_dir = dir.join("figures");
        std::fs::create_dir_all(&figures_dir).map_err(|source| ReportError::Io { path: figures_dir.clone(), source })?;
        figures::write_all(self, &figures_dir)?;
        let path = dir.join("report.md");
        write_bytes_atomically(&path, markdown::render(self).as_bytes())
            .map_err(|source| ReportError::Io { path: path.clone(), source })?;
        Ok(path)
    }
}
