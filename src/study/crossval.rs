//! k-fold cross-validation of a study over its demonstrations: the study
//! is run k times, each time holding out one fold of a partition of the
//! demonstrations ([`HoldOut::Fold`]), and the held-out log-likelihoods are
//! pooled over the folds, so that every demonstration is held out exactly
//! once. `pedirl run` holds out a single share; this is the evidence that
//! does not depend on which demonstrations one split happened to hold out.
//!
//! The baseline learns from no trace, so it is trained once (in the first
//! fold's folder) and reused by the others.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::files::StudyFiles;
use super::{Fidelity, Study, StudyError, StudyEvent, StudySummary};
use crate::irl::{uniform_per_step, HoldOut, IrlError};
use crate::store::atomic::write_bytes_atomically;
use crate::store::lock::DirLock;

/// The summary file of a cross-validation, in its output directory.
pub const CROSSVAL_FILE: &str = "crossval.json";

/// What a running cross-validation reports, in order.
#[derive(Debug, Clone, Copy)]
pub enum CrossValidationEvent<'a> {
    /// A fold's study starts.
    FoldStarted {
        /// The fold, from 0.
        fold: usize,
        /// Folds in all.
        folds: usize,
        /// Its study directory.
        dir: &'a Path,
    },
    /// An event of the fold's study.
    Study(StudyEvent<'a>),
    /// A fold's study finished.
    FoldFinished {
        /// What it gave.
        outcome: &'a FoldOutcome,
    },
}

/// One fold's study, as the cross-validation summary keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoldOutcome {
    /// The fold, from 0.
    pub fold: usize,
    /// Its study directory, relative to the cross-validation's.
    pub dir: String,
    /// The best IRL iteration.
    pub best_iteration: u32,
    /// Share of the best policy's fresh rollouts that reach the goal.
    pub success_rate: f64,
    /// Share that reach it by the demonstrated route (by any route when
    /// the demonstrations take none).
    pub route_share: f64,
    /// The held-out log-likelihoods of the fold.
    pub fidelity: Fidelity,
}

impl FoldOutcome {
    fn of(fold: usize, dir: String, summary: &StudySummary) -> Result<Self, StudyError> {
        let fidelity = summary.fidelity.clone().ok_or_else(|| {
            StudyError::Irl(IrlError::Config(format!("fold {fold} ({dir}) held out no demonstrations")))
        })?;
        let route_share = match &summary.irl.demonstrated_route {
            Some(route) => summary.irl_best.route_goal_share(route),
            None => summary.irl_best.success_rate,
        };
        Ok(Self {
            fold,
            dir,
            best_iteration: summary.irl.best.iteration,
            success_rate: summary.irl_best.success_rate,
            route_share,
            fidelity,
        })
    }

    /// Whether the fold's verdict is "learned" ([`Fidelity::irl_learned`]).
    pub fn learned(&self) -> bool {
        self.fidelity.irl_learned()
    }
}

/// `crossval.json`: the folds and their pooled held-out log-likelihoods
/// (per step, each fold weighted by its held-out steps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrossValidationSummary {
    /// The scenario's name.
    pub scenario: String,
    /// Folds (k).
    pub folds: usize,
    /// Demonstrations partitioned.
    pub demonstrations: usize,
    /// Held-out steps over all folds: every demonstrated step once.
    pub held_out_steps: usize,
    /// Choosing uniformly among the 81 actions: `-ln 81`.
    pub uniform: f64,
    /// The best IRL policies at their acting temperature.
    pub irl: Option<f64>,
    /// The same at the temperature calibrated on each fold's fitted
    /// demonstrations: the verdict's measure.
    pub irl_calibrated: Option<f64>,
    /// IRL's first iterations (theta = 0).
    pub irl_iteration_0: Option<f64>,
    /// The baseline's Q-function at its best temperature on each fold.
    pub baseline: Option<f64>,
    /// Every fold.
    pub per_fold: Vec<FoldOutcome>,
}

impl CrossValidationSummary {
    /// Pools `per_fold`.
    pub fn pool(scenario: String, demonstrations: usize, per_fold: Vec<FoldOutcome>) -> Self {
        let held_out_steps = per_fold.iter().map(|f| f.fidelity.held_out_steps).sum();
        let pooled = |value: &dyn Fn(&Fidelity) -> Option<f64>| -> Option<f64> {
            let mut sum = 0.0;
            for fold in &per_fold {
                sum += value(&fold.fidelity)? * fold.fidelity.held_out_steps as f64;
            }
            (held_out_steps > 0).then(|| sum / held_out_steps as f64)
        };
        Self {
            scenario,
            folds: per_fold.len(),
            demonstrations,
            held_out_steps,
            uniform: uniform_per_step(),
            irl: pooled(&|f| f.irl.map(|l| l.per_step)),
            irl_calibrated: pooled(&|f| f.irl_calibrated.map(|l| l.per_step)),
            irl_iteration_0: pooled(&|f| f.irl_iteration_0),
            baseline: pooled(&|f| f.baseline.map(|l| l.per_step)),
            per_fold,
        }
    }

    /// Whether IRL learned, on the pooled likelihoods: the calibrated one
    /// (or the acting one, when not calibrated) beats uniform choice, the
    /// baseline and iteration 0, as [`Fidelity::irl_learned`] asks of one
    /// split, and no fold's best iteration is iteration 0 itself.
    pub fn irl_learned(&self) -> bool {
        !self.per_fold.iter().any(|f| f.fidelity.best_is_iteration_0)
            && self.irl_calibrated.or(self.irl).is_some_and(|irl| {
                irl > self.uniform
                    && self.baseline.is_none_or(|b| irl > b)
                    && self.irl_iteration_0.is_none_or(|first| irl > first)
            })
    }

    /// Folds whose own verdict is "learned".
    pub fn folds_learned(&self) -> usize {
        self.per_fold.iter().filter(|f| f.learned()).count()
    }

    /// Writes the summary to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), StudyError> {
        let json = serde_json::to_vec_pretty(self).map_err(|e| StudyError::parse(path, e.to_string()))?;
        write_bytes_atomically(path, &json)
            .map_err(|source| StudyError::Write { file: path.display().to_string(), source })
    }

    /// Reads a summary written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| StudyError::Read { file: path.display().to_string(), source })?;
        serde_json::from_str(&text)
            .map_err(|e| StudyError::parse(path, format!("not the summary of a cross-validation: {e}")))
    }
}

/// A k-fold cross-validation of a study, ready to run.
#[derive(Debug)]
pub struct CrossValidation<'a> {
    study: &'a Study,
    folds: usize,
}

impl<'a> CrossValidation<'a> {
    /// Cross-validates `study` over `folds` folds of its demonstrations;
    /// refuses fewer than 2 folds or more folds than demonstrations.
    pub fn new(study: &'a Study, folds: usize) -> Result<Self, StudyError> {
        // The first fold's settings are checked as every fold's will be.
        study.with_hold_out(HoldOut::Fold { fold: 0, folds }, None)?;
        Ok(Self { study, folds })
    }

    /// The study directory of fold `fold` in `out`.
    pub fn fold_dir(out: &Path, fold: usize) -> PathBuf {
        out.join(format!("fold-{fold}"))
    }

    /// Runs every fold's study into `out/fold-J` (with `resume`, each goes
    /// on from where it stopped) and writes `out/crossval.json`.
    pub fn run(
        &self,
        out: &Path,
        resume: bool,
        on_event: &mut dyn FnMut(CrossValidationEvent<'_>),
    ) -> Result<CrossValidationSummary, StudyError> {
        if resume && !out.is_dir() {
            return Err(StudyError::NothingToResume { dir: out.display().to_string() });
        }
        std::fs::create_dir_all(out).map_err(|source| StudyError::Write { file: out.display().to_string(), source })?;
        let _lock = DirLock::acquire(out)?;
        // The baseline learns from no demonstration: every fold uses the
        // one trained in the first fold (or the study's --baseline).
        let shared_baseline = self
            .study
            .config()
            .baseline
            .dir
            .clone()
            .unwrap_or_else(|| StudyFiles::new(&Self::fold_dir(out, 0)).baseline_dir());
        let mut per_fold = Vec::with_capacity(self.folds);
        for fold in 0..self.folds {
            let dir = Self::fold_dir(out, fold);
            on_event(CrossValidationEvent::FoldStarted { fold, folds: self.folds, dir: &dir });
            let baseline = (fold > 0).then(|| shared_baseline.clone());
            let study = self.study.with_hold_out(HoldOut::Fold { fold, folds: self.folds }, baseline)?;
            let (summary, _fold_lock) =
                study.run(&dir, resume && dir.is_dir(), &mut |e| on_event(CrossValidationEvent::Study(e)))?;
            let outcome = FoldOutcome::of(fold, format!("fold-{fold}"), &summary)?;
            on_event(CrossValidationEvent::FoldFinished { outcome: &outcome });
            per_fold.push(outcome);
        }
        let summary = CrossValidationSummary::pool(
            self.study.scenario().name.clone(),
            self.study.irl_demonstrations().len(),
            per_fold,
        );
        summary.write(&out.join(CROSSVAL_FILE))?;
        Ok(summary)
    }
}
