//! The report of an IRL study: figures (SVG, drawn with [`super::plot`])
//! and a Markdown page with the headline numbers and the metrics table.
//!
//! [`Report::build`] computes everything from a study's results (the
//! study's analysis, the reward map, the curves);
//! [`Report::write`] writes `report.md` and `figures/*.svg` atomically.

mod figures;
mod markdown;
mod reward_map;

use std::path::{Path, PathBuf};

use crate::analysis::compare::{FeatureComparison, PathComparison};
use crate::analysis::{feature_curve_fit, AnalysisError};
use crate::plot::{FigureStyle, Grid, PlotError};
use crate::store::atomic::write_bytes_atomically;
use crate::study::{AnalysisConfig, Headline, StudyAnalysis, StudyAnalysisError, StudyResults, StudyRun};
use crate::trajectory::TrajectorySet;

pub use markdown::number as format_metric;
pub use reward_map::{reward_grid, RewardMapConfig};

/// Settings of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportConfig {
    /// The comparisons behind the numbers.
    pub analysis: AnalysisConfig,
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
            analysis: AnalysisConfig::default(),
            speed_bins: 30,
            max_drawn_paths: 100,
            reward_map: RewardMapConfig::default(),
            style: FigureStyle::default(),
        }
    }
}

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The analysis of the study.
    #[error(transparent)]
    Analysis(#[from] StudyAnalysisError),
    /// Fitting the f_pi curve onto f_demo for Figure 7.
    #[error("fitting f_pi onto f_demo: {0}")]
    FeatureFit(AnalysisError),
    /// A figure failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A report file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// The report of a study directory failed.
    #[error("reporting on {dir}: {source}")]
    Run {
        /// The run directory.
        dir: String,
        /// Cause.
        source: Box<ReportError>,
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
    pub feature_fit: crate::analysis::ProcrustesFit,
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
    /// Computes the study's analysis, the Figure 7 fit and the reward map
    /// of `results`.
    pub fn build(results: StudyResults<'a>, config: ReportConfig) -> Result<Self, ReportError> {
        let StudyAnalysis { best, baseline_vs_real, irl_vs_real, features, headline } =
            StudyAnalysis::compute(&results, &config.analysis)?;
        let f_pi = results.records.iter().find(|r| r.iteration == best.iteration).map(|r| r.f_pi.as_slice());
        let feature_fit = feature_curve_fit(&results.model.f_demo.mean, f_pi.unwrap_or_default(), false)
            .map_err(ReportError::FeatureFit)?;
        let reward_map = reward_grid(results.scenario, results.model, results.reward, &config.reward_map);
        Ok(Self { results, config, headline, baseline_vs_real, irl_vs_real, features, feature_fit, reward_map })
    }

    /// Writes `dir/report.md` and `dir/figures/*.svg`; returns the report
    /// file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ReportError> {
        let figures_dir = dir.join("figures");
        std::fs::create_dir_all(&figures_dir)
            .map_err(|source| ReportError::Io { path: figures_dir.clone(), source })?;
        figures::write_all(self, &figures_dir)?;
        let path = dir.join("report.md");
        write_bytes_atomically(&path, markdown::render(self).as_bytes())
            .map_err(|source| ReportError::Io { path: path.clone(), source })?;
        Ok(path)
    }
}

/// Writes the report of the finished study `run`, compared with the real
/// traces `real` (see [`StudyRun::real`]), into `out` (`RUN_DIR/report` by
/// convention); returns the headline numbers.
pub fn write_study_report(run: &StudyRun, real: &TrajectorySet, out: &Path) -> Result<Headline, ReportError> {
    let report = Report::build(run.results(real), ReportConfig::default())
        .map_err(|e| ReportError::Run { dir: run.files.dir.path().display().to_string(), source: Box::new(e) })?;
    report.write(out)?;
    Ok(report.headline)
}
