//! The numbers a finished task is summed up by (`result.json`): the
//! study's headline and the best IRL iteration's paths against the real
//! traces (ratios are IRL over real), read from its run folder.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::plan::PlannedTask;
use super::task::TaskFiles;
use super::SweepError;
use crate::analysis::compare::Stats;
use crate::store::atomic::write_bytes_atomically;
use crate::study::{AnalysisConfig, Fidelity, OpenOptions, StudyAnalysis, StudyRun};

/// The measures of one finished task. Everything but the wall times
/// depends only on the task's plan entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// Share of IRL rollouts reaching the goal.
    pub success_irl: f64,
    /// Share of IRL rollouts taking the demonstrated route to the goal.
    pub route_irl: f64,
    /// The same two for the Sarsa(lambda) baseline.
    pub success_baseline: f64,
    /// Share of baseline rollouts taking the demonstrated route to the goal.
    pub route_baseline: f64,
    /// Mean path length of IRL paths over the mean real length.
    pub length_ratio: Option<f64>,
    /// Mean pooled speed of IRL paths over the real traces'.
    pub speed_ratio: Option<f64>,
    /// Mean time to goal of IRL paths over the real traces'.
    pub time_ratio: Option<f64>,
    /// KS statistic of the pooled speeds, IRL against real.
    pub speed_ks: Option<f64>,
    /// Smallest wall clearance of any IRL path, metres.
    pub min_clearance: Option<f64>,
    /// Share of the IRL paths' samples clear of every wall (clearance >= 0).
    #[serde(default)]
    pub clear_steps: Option<f64>,
    /// KS statistic of the pooled wall clearances, IRL against real
    /// (absent in results written before it was measured).
    #[serde(default)]
    pub clearance_ks: Option<f64>,
    /// Energy distance in shape, IRL paths against real traces (absent in
    /// results written before it was measured).
    #[serde(default)]
    pub shape_energy: Option<f64>,
    /// Mean Procrustes disparity of IRL paths to their nearest real trace.
    pub procrustes_irl: Option<f64>,
    /// The same for the baseline's paths.
    pub procrustes_baseline: Option<f64>,
    /// Real traces to their nearest other real trace.
    pub procrustes_real: Option<f64>,
    /// The study's P(f_demo, f_pi) of the best iteration.
    pub p: f64,
    /// P_random.
    pub p_random: f64,
    /// Held-out log-likelihood per step at the calibrated temperature.
    pub log_likelihood_calibrated: Option<f64>,
    /// The verdict: IRL learned (absent without a hold-out).
    pub irl_learned: Option<bool>,
    /// Best iteration.
    pub best_iteration: u32,
    /// IRL iterations run.
    pub iterations: u32,
}

/// `result.json`: a task's measures and how it ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// Plan index.
    pub index: usize,
    /// Task name (its folder).
    pub name: String,
    /// The sweep file's task.
    pub task: String,
    /// Setting.
    pub setting: String,
    /// Seed.
    pub seed: u64,
    /// The fold it held out (a sweep with `folds`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold: Option<usize>,
    /// The measures.
    pub measures: Measures,
    /// The held-out log-likelihoods of the study (what the folds of a
    /// cross-validation pool).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fidelity: Option<Fidelity>,
    /// Iteration the last attempt's IRL resumed from (0: it ran from the
    /// start).
    pub resumed_from: u32,
    /// Wall time of the attempt that finished the task, seconds.
    pub wall_time_s: f64,
    /// Host that finished it.
    pub host: String,
}

fn ratio(learned: Option<Stats>, real: Option<Stats>) -> Option<f64> {
    match (learned, real) {
        (Some(l), Some(r)) if r.mean != 0.0 => Some(l.mean / r.mean),
        _ => None,
    }
}

impl Measures {
    /// Computes the measures of the finished study in `run_dir`.
    pub fn of_run(run_dir: &Path, task: &str) -> Result<Self, SweepError> {
        let study = |e| SweepError::Study { task: task.to_string(), source: Box::new(e) };
        let run = StudyRun::open(run_dir, &OpenOptions::default()).map_err(study)?;
        let real = run.real().map_err(study)?;
        let analysis = StudyAnalysis::compute(&run.results(&real.set), &AnalysisConfig::default())
            .map_err(|e| SweepError::Analysis { task: task.to_string(), message: e.to_string() })?;
        let h = &analysis.headline;
        let irl = &analysis.irl_vs_real;
        Ok(Self {
            success_irl: h.success_irl,
            route_irl: h.route_share_irl,
            success_baseline: h.success_baseline,
            route_baseline: h.route_share_baseline,
            length_ratio: irl.learned.path_length_ratio.map(|s| s.mean),
            speed_ratio: irl.learned.mean_speed_ratio,
            time_ratio: ratio(irl.learned.time_to_goal, irl.real_spread.time_to_goal),
            speed_ks: irl.learned.speed_ks_pooled,
            min_clearance: irl.learned.min_wall_clearance.map(|s| s.min),
            clear_steps: irl.learned.clear_sample_share,
            clearance_ks: irl.learned.clearance_ks_pooled,
            shape_energy: irl.learned.shape_energy,
            procrustes_irl: h.procrustes_irl_vs_real,
            procrustes_baseline: h.procrustes_baseline_vs_real,
            procrustes_real: h.procrustes_real_vs_real,
            p: h.p,
            p_random: h.p_random,
            log_likelihood_calibrated: h.log_likelihood_irl_calibrated,
            irl_learned: h.irl_learned,
            best_iteration: h.best_iteration,
            iterations: run.summary.irl.iterations,
        })
    }
}

impl TaskResult {
    /// The result of `task`, whose run has finished, after an attempt of
    /// `wall_time_s` seconds on `host`.
    pub fn compute(task: &PlannedTask, files: &TaskFiles, wall_time_s: f64, host: &str) -> Result<Self, SweepError> {
        let measures = Measures::of_run(&files.run_dir(), &task.name)?;
        let summary = crate::study::StudySummary::read(&files.run_dir().join(crate::study::files::SUMMARY_FILE.name()))
            .map_err(|e| SweepError::Study { task: task.name.clone(), source: Box::new(e) })?;
        Ok(Self {
            index: task.index,
            name: task.name.clone(),
            task: task.task.clone(),
            setting: task.setting.clone(),
            seed: task.seed,
            fold: task.fold,
            measures,
            fidelity: summary.fidelity.clone(),
            resumed_from: summary.irl.resumed_from,
            wall_time_s,
            host: host.to_string(),
        })
    }

    /// Writes `result.json` atomically: from then on the task is done.
    pub fn write(&self, files: &TaskFiles) -> Result<(), SweepError> {
        let path = files.result();
        let json = serde_json::to_vec_pretty(self)
            .map_err(|e| SweepError::Parse { path: path.clone(), message: e.to_string() })?;
        write_bytes_atomically(&path, &json).map_err(|source| SweepError::Write { path, source })
    }

    /// Reads a task's `result.json`.
    pub fn read(files: &TaskFiles) -> Result<Self, SweepError> {
        let path = files.result();
        let text = std::fs::read_to_string(&path).map_err(|source| SweepError::Read { path: path.clone(), source })?;
        serde_json::from_str(&text).map_err(|e| SweepError::Parse { path, message: e.to_string() })
    }
}
