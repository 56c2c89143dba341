//! The analysis of a finished study: its paths against the real traces,
//! the best iteration's feature expectations against the demonstrations'
//! (the reference study's P), and the headline numbers the report leads
//! with and `summary.json` keeps.

use serde::{Deserialize, Serialize};

use super::fidelity::Fidelity;
use crate::analysis::compare::{
    compare_paths, FeatureComparison, PathComparison, Stats, DEFAULT_POINTS, DEFAULT_RANDOM_DRAWS,
};
use crate::analysis::AnalysisError;
use crate::irl::{BestIteration, IrlConfig, IrlModel, IterationRecord, LearnedReward};
use crate::learners::Evaluation;
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;

/// Settings of the analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisConfig {
    /// Points per path after arc-length resampling (path metrics).
    pub points: usize,
    /// Random vectors averaged for P_random.
    pub random_draws: usize,
    /// Seed of those vectors.
    pub seed: u64,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self { points: DEFAULT_POINTS, random_draws: DEFAULT_RANDOM_DRAWS, seed: 0 }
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
    /// Held-out log-likelihoods (absent without a hold-out).
    pub fidelity: Option<&'a Fidelity>,
    /// The fitted model (features, f_demo, demonstrated route).
    pub model: &'a IrlModel,
    /// Every iteration's record.
    pub records: &'a [IterationRecord],
    /// The best iteration's reward.
    pub reward: &'a LearnedReward,
    /// The IRL settings the run used (how its best iteration was picked).
    pub irl_config: &'a IrlConfig,
    /// Walk scores this close tied when the best iteration was picked
    /// (`None` without a hold-out, or from a run before it was recorded).
    pub pick_tolerance: Option<f64>,
}

/// The numbers a study is summed up by.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// Whether IRL learned: its policy explains held-out demonstrations
    /// better than uniform choice and than the baseline (`None`: no
    /// hold-out, no verdict).
    #[serde(default)]
    pub irl_learned: Option<bool>,
    /// Held-out log-likelihood per step of the IRL policy (nats).
    #[serde(default)]
    pub log_likelihood_irl: Option<f64>,
    /// The same at the temperature calibrated on the fitted
    /// demonstrations (the verdict's measure), with that temperature.
    #[serde(default)]
    pub log_likelihood_irl_calibrated: Option<f64>,
    /// The calibrated temperature.
    #[serde(default)]
    pub calibrated_temperature: Option<f64>,
    /// The same for the baseline at its best temperature.
    #[serde(default)]
    pub log_likelihood_baseline: Option<f64>,
    /// The same for uniform choice, `-ln 81`.
    #[serde(default)]
    pub log_likelihood_uniform: Option<f64>,
    /// P(f_demo, f_pi) of iteration 0 (theta = 0), beside the best
    /// iteration's P: what P is worth without any learning.
    #[serde(default)]
    pub p_iteration_0: Option<f64>,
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
    /// Share of the IRL paths unlike any real walk (see
    /// [`crate::analysis::compare::LearnedSummary::unlike_any_real_share`]):
    /// how many strays the mean Procrustes disparity above carries
    /// (absent in summaries written before it was measured).
    #[serde(default)]
    pub unlike_any_real_irl: Option<f64>,
    /// The same for the baseline's paths.
    #[serde(default)]
    pub unlike_any_real_baseline: Option<f64>,
}

/// How a set of paths compares with the real traces, in the measures the
/// fidelity criteria read (ratios are the paths' over the real traces').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FidelityMeasures {
    /// Mean path length of the paths over the mean real length.
    pub length_ratio: Option<f64>,
    /// Mean pooled speed of the paths over the real traces'.
    pub speed_ratio: Option<f64>,
    /// Mean time to goal of the paths over the real traces'.
    pub time_ratio: Option<f64>,
    /// KS statistic of the pooled speeds, paths against real.
    pub speed_ks: Option<f64>,
    /// Smallest wall clearance of any path, metres.
    pub min_clearance: Option<f64>,
    /// Share of the paths' samples clear of every wall (clearance >= 0).
    #[serde(default)]
    pub clear_steps: Option<f64>,
    /// KS statistic of the pooled wall clearances, paths against real
    /// (absent in results written before it was measured).
    #[serde(default)]
    pub clearance_ks: Option<f64>,
    /// Energy distance in shape, paths against real traces (absent in
    /// results written before it was measured).
    #[serde(default)]
    pub shape_energy: Option<f64>,
    /// Share of the paths unlike any real walk (see
    /// [`crate::analysis::compare::LearnedSummary::unlike_any_real_share`];
    /// absent in results written before it was measured).
    #[serde(default)]
    pub unlike_any_real: Option<f64>,
}

impl FidelityMeasures {
    /// The measures of `comparison`'s learned paths.
    pub fn of(comparison: &PathComparison) -> Self {
        let ratio = |learned: Option<Stats>, real: Option<Stats>| match (learned, real) {
            (Some(l), Some(r)) if r.mean != 0.0 => Some(l.mean / r.mean),
            _ => None,
        };
        let learned = &comparison.learned;
        Self {
            length_ratio: learned.path_length_ratio.map(|s| s.mean),
            speed_ratio: learned.mean_speed_ratio,
            time_ratio: ratio(learned.time_to_goal, comparison.real_spread.time_to_goal),
            speed_ks: learned.speed_ks_pooled,
            min_clearance: learned.min_wall_clearance.map(|s| s.min),
            clear_steps: learned.clear_sample_share,
            clearance_ks: learned.clearance_ks_pooled,
            shape_energy: learned.shape_energy,
            unlike_any_real: learned.unlike_any_real_share,
        }
    }
}

/// Why a study could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum StudyAnalysisError {
    /// A comparison failed.
    #[error("{what}: {source}")]
    Analysis {
        /// Which comparison.
        what: String,
        /// Cause.
        source: AnalysisError,
    },
    /// The best iteration (the one `best/` holds) has no record.
    #[error("the best iteration {iteration} (best/reward.json) is not among the run's iteration records")]
    MissingBest {
        /// The best iteration.
        iteration: u32,
    },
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
}

/// The comparisons of a study and its headline.
#[derive(Debug, Clone)]
pub struct StudyAnalysis {
    /// The best iteration.
    pub best: BestIteration,
    /// Baseline paths against the real traces.
    pub baseline_vs_real: PathComparison,
    /// IRL paths against the real traces.
    pub irl_vs_real: PathComparison,
    /// P and P_random of the best iteration.
    pub features: FeatureComparison,
    /// The headline numbers.
    pub headline: Headline,
}

/// The record of the run's best iteration (the one `best/` holds, as the
/// run picked it) and its f_pi, checked against f_demo.
pub fn best_f_pi<'a>(
    model: &IrlModel,
    records: &'a [IterationRecord],
    best_iteration: u32,
) -> Result<(BestIteration, &'a [f64]), StudyAnalysisError> {
    let record = records
        .iter()
        .find(|r| r.iteration == best_iteration)
        .ok_or(StudyAnalysisError::MissingBest { iteration: best_iteration })?;
    let (best, f_pi) = (BestIteration::of(record), record.f_pi.as_slice());
    let expected = model.f_demo.mean.len();
    if f_pi.len() != expected {
        return Err(StudyAnalysisError::FeatureCount { iteration: best.iteration, got: f_pi.len(), expected });
    }
    Ok((best, f_pi))
}

/// P and P_random of the best iteration of `records` (the reference
/// study's comparison of f_pi with f_demo).
pub fn best_feature_comparison(
    model: &IrlModel,
    records: &[IterationRecord],
    best_iteration: u32,
    random_draws: usize,
    seed: u64,
) -> Result<FeatureComparison, StudyAnalysisError> {
    let (best, f_pi) = best_f_pi(model, records, best_iteration)?;
    FeatureComparison::compute(&model.f_demo.mean, f_pi, best.iteration, random_draws, seed)
        .map_err(|source| StudyAnalysisError::Analysis { what: "P and P_random".into(), source })
}

impl StudyAnalysis {
    /// Compares the study's paths and feature expectations.
    pub fn compute(results: &StudyResults<'_>, config: &AnalysisConfig) -> Result<Self, StudyAnalysisError> {
        let best_iteration = results.reward.iteration;
        let (best, _) = best_f_pi(results.model, results.records, best_iteration)?;
        let analysis = |what: &str| {
            let what = what.to_string();
            move |source| StudyAnalysisError::Analysis { what, source }
        };
        let features =
            best_feature_comparison(results.model, results.records, best_iteration, config.random_draws, config.seed)?;
        let scenario = results.scenario;
        let baseline_vs_real = compare_paths(scenario, results.real, results.baseline_paths, config.points)
            .map_err(analysis("comparing the baseline's paths with the real traces"))?;
        let irl_vs_real = compare_paths(scenario, results.real, results.irl_paths, config.points)
            .map_err(analysis("comparing the IRL paths with the real traces"))?;
        let p_iteration_0 = results
            .records
            .first()
            .filter(|r| r.f_pi.len() == results.model.f_demo.mean.len())
            .and_then(|r| {
                FeatureComparison::compute(
                    &results.model.f_demo.mean,
                    &r.f_pi,
                    r.iteration,
                    config.random_draws,
                    config.seed,
                )
                .ok()
            })
            .map(|c| c.p);
        let fidelity = results.fidelity;
        let route = results.model.demonstrated_route.clone();
        let share = |e: &Evaluation| route.as_deref().map_or(0.0, |r| e.route_goal_share(r));
        let headline = Headline {
            irl_learned: fidelity.map(Fidelity::irl_learned),
            log_likelihood_irl: fidelity.and_then(|f| f.irl).map(|l| l.per_step),
            log_likelihood_irl_calibrated: fidelity.and_then(|f| f.irl_calibrated).map(|l| l.per_step),
            calibrated_temperature: fidelity.and_then(|f| f.irl_calibrated).map(|l| l.temperature),
            log_likelihood_baseline: fidelity.and_then(|f| f.baseline).map(|l| l.per_step),
            log_likelihood_uniform: fidelity.map(|f| f.uniform),
            p_iteration_0,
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
            unlike_any_real_irl: irl_vs_real.learned.unlike_any_real_share,
            unlike_any_real_baseline: baseline_vs_real.learned.unlike_any_real_share,
        };
        Ok(Self { best, baseline_vs_real, irl_vs_real, features, headline })
    }
}
