//! The numbers a finished task is summed up by (`result.json`): the
//! study's headline and the best IRL iteration's paths against the real
//! traces (ratios are IRL over real), read from its run folder.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::plan::PlannedTask;
use super::task::TaskFiles;
use super::SweepError;
use crate::store::atomic::write_bytes_atomically;
use crate::study::{
    read_iteration_fidelity, AnalysisConfig, Criterion, Fidelity, FidelityCriteria, FidelityMeasures, FidelityOutcome,
    IterationFidelity, OpenOptions, StudyAnalysis, StudyError, StudyRun, ITERATION_FIDELITY_FILE,
};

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
    /// The IRL paths against the real traces (length, speed and time
    /// ratios, speed KS, wall clearances, shape energy).
    #[serde(flatten)]
    pub paths: FidelityMeasures,
    /// Mean Procrustes disparity of IRL paths to their nearest real trace.
    pub procrustes_irl: Option<f64>,
    /// The same for the baseline's paths.
    pub procrustes_baseline: Option<f64>,
    /// Real traces to their nearest other real trace.
    pub procrustes_real: Option<f64>,
    /// The real walkers' own spread in the speed KS: two halves of them
    /// (alternately in file order) against each other (absent in results
    /// written before it was recorded).
    #[serde(default)]
    pub speed_ks_real: Option<f64>,
    /// The same for the clearance KS.
    #[serde(default)]
    pub clearance_ks_real: Option<f64>,
    /// The same for the shape energy.
    #[serde(default)]
    pub shape_energy_real: Option<f64>,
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
    /// The demonstrated route the route shares count (absent without one,
    /// and in results written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demonstrated_route: Option<String>,
    /// Every iteration's policy against the real traces, with what the
    /// pick saw of it (a study run with `iteration_fidelity`; absent
    /// otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iteration_outcomes: Option<Vec<IterationOutcome>>,
}

/// One iteration of a task's run: what the pick of the best iteration saw
/// of it (its record's held-out measures) and what it would have delivered
/// (its policy on the comparison rollouts against the real traces).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationOutcome {
    /// Whether the run picked it as its best.
    pub picked: bool,
    /// Its walk score against the held-out demonstrations.
    pub holdout_walk_score: Option<f64>,
    /// Its rollouts' shape distance to the held-out demonstrations.
    pub holdout_procrustes: Option<f64>,
    /// Its held-out log-likelihood per step.
    pub holdout_log_likelihood: Option<f64>,
    /// Its rollouts' speed KS against the held-out demonstrations.
    pub holdout_speed_ks: Option<f64>,
    /// Its ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Its policy against the real traces.
    pub fidelity: IterationFidelity,
    /// The criteria it misses ([`FidelityCriteria`]'s defaults, its shape
    /// held against the task's baseline).
    pub criteria_failed: Vec<Criterion>,
}

impl Measures {
    /// The best iteration's outcome, for the criteria.
    pub fn outcome(&self) -> FidelityOutcome<'_> {
        FidelityOutcome {
            success: self.success_irl,
            route: self.demonstrated_route.as_ref().map(|_| self.route_irl),
            paths: &self.paths,
            procrustes: self.procrustes_irl,
            procrustes_baseline: self.procrustes_baseline,
        }
    }

    /// The criteria the best iteration misses.
    pub fn criteria_failed(&self) -> Vec<Criterion> {
        FidelityCriteria::default().failed(&self.outcome())
    }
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

impl Measures {
    /// Computes the measures of the finished study in `run_dir`.
    pub fn of_run(run_dir: &Path, task: &str) -> Result<Self, SweepError> {
        let study = |e| SweepError::Study { task: task.to_string(), source: Box::new(e) };
        let run = StudyRun::open(run_dir, &OpenOptions::default()).map_err(study)?;
        let real = run.real().map_err(study)?;
        let analysis = StudyAnalysis::compute(&run.results(&real.set), &AnalysisConfig::default())
            .map_err(|e| SweepError::Analysis { task: task.to_string(), message: e.to_string() })?;
        let h = &analysis.headline;
        let real = &analysis.irl_vs_real.real_spread;
        Ok(Self {
            success_irl: h.success_irl,
            route_irl: h.route_share_irl,
            success_baseline: h.success_baseline,
            route_baseline: h.route_share_baseline,
            paths: FidelityMeasures::of(&analysis.irl_vs_real),
            procrustes_irl: h.procrustes_irl_vs_real,
            procrustes_baseline: h.procrustes_baseline_vs_real,
            procrustes_real: h.procrustes_real_vs_real,
            speed_ks_real: real.speed_ks_halves,
            clearance_ks_real: real.clearance_ks_halves,
            shape_energy_real: real.shape_energy_halves,
            p: h.p,
            p_random: h.p_random,
            log_likelihood_calibrated: h.log_likelihood_irl_calibrated,
            irl_learned: h.irl_learned,
            best_iteration: h.best_iteration,
            iterations: run.summary.irl.iterations,
            demonstrated_route: h.route.clone(),
            iteration_outcomes: iteration_outcomes(&run, h.procrustes_baseline_vs_real, h.route.is_some())
                .map_err(study)?,
        })
    }
}

/// The iterations of `run` with their fidelity, when the run measured it.
fn iteration_outcomes(
    run: &StudyRun,
    procrustes_baseline: Option<f64>,
    has_route: bool,
) -> Result<Option<Vec<IterationOutcome>>, StudyError> {
    let path = run.files.dir.file(ITERATION_FIDELITY_FILE);
    let Some(rows) = read_iteration_fidelity(&path)? else {
        return Ok(None);
    };
    let iterations: Vec<u32> = rows.iter().map(|r| r.iteration).collect();
    if !iterations.iter().copied().eq(run.records.iter().map(|r| r.iteration)) {
        return Err(StudyError::Parse {
            file: path.display().to_string(),
            message: format!("it measures iterations {iterations:?}, the run recorded {}", run.records.len()),
        });
    }
    let criteria = FidelityCriteria::default();
    let best = run.summary.irl.best.iteration;
    let outcomes = run
        .records
        .iter()
        .zip(rows)
        .map(|(record, fidelity)| {
            let outcome = FidelityOutcome {
                success: fidelity.success,
                route: has_route.then_some(fidelity.route),
                paths: &fidelity.paths,
                procrustes: fidelity.procrustes,
                procrustes_baseline,
            };
            IterationOutcome {
                picked: record.iteration == best,
                holdout_walk_score: record.holdout_walk_score,
                holdout_procrustes: record.holdout_procrustes,
                holdout_log_likelihood: record.holdout_log_likelihood,
                holdout_speed_ks: record.holdout_speed_ks,
                gradient_norm: record.gradient_norm,
                criteria_failed: criteria.failed(&outcome),
                fidelity,
            }
        })
        .collect();
    Ok(Some(outcomes))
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
