//! What an IRL run measures: one record per iteration, the best
//! iteration, and the run's summary.

use serde::{Deserialize, Serialize};

use super::config::IrlConfig;

/// What one iteration measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration index, from 0.
    pub iteration: u32,
    /// Learning rate used for this iteration's step.
    pub learning_rate: f64,
    /// Soft Q-learning episodes run (fewer than the budget when the stop
    /// rule ended the run).
    pub episodes: u64,
    /// Environment steps of the Soft Q-learning.
    pub train_steps: u64,
    /// ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Norm of f_pi's standard error (Monte-Carlo noise).
    pub f_pi_std_error_norm: f64,
    /// Share of rollouts that reached the goal.
    pub success_rate: f64,
    /// Share of rollouts that took the demonstrated route and reached the
    /// goal ("rational" trajectories in the reference study's sense).
    pub route_share: f64,
    /// Mean wall-contact steps per rollout.
    pub mean_wall_contacts: f64,
    /// Mean path length of successful rollouts, metres.
    pub mean_path_length: f64,
    /// ||theta|| used in this iteration.
    pub theta_norm: f64,
    /// Wall time of the iteration, seconds.
    pub wall_time_s: f64,
    /// theta used in this iteration.
    pub theta: Vec<f64>,
    /// f_pi of this iteration.
    pub f_pi: Vec<f64>,
    /// Log-likelihood per step of the fitted demonstrations' actions under
    /// this iteration's soft policy (nats; `-ln 81` is uniform).
    #[serde(default)]
    pub fit_log_likelihood: Option<f64>,
    /// The same for the held-out demonstrations: the criterion of the best
    /// iteration.
    #[serde(default)]
    pub holdout_log_likelihood: Option<f64>,
}

/// The best iteration by the documented criterion: with held-out
/// demonstrations, the highest log-likelihood per step of their actions
/// (data the fit did not see); without, the highest share of the loop's
/// rollouts that take the demonstrated route and reach the goal. Ties go to
/// the smaller ||f_demo - f_pi||.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestIteration {
    /// Iteration index.
    pub iteration: u32,
    /// Its route share.
    pub route_share: f64,
    /// Its ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Its success rate.
    pub success_rate: f64,
    /// Its held-out log-likelihood per step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout_log_likelihood: Option<f64>,
}

impl BestIteration {
    /// The best of `records` by the documented criterion (None if empty).
    pub fn select(records: &[IterationRecord]) -> Option<Self> {
        let mut best: Option<Self> = None;
        for record in records {
            if best.as_ref().is_none_or(|b| b.better(record)) {
                best = Some(Self::of(record));
            }
        }
        best
    }

    pub(crate) fn of(record: &IterationRecord) -> Self {
        Self {
            iteration: record.iteration,
            route_share: record.route_share,
            gradient_norm: record.gradient_norm,
            success_rate: record.success_rate,
            holdout_log_likelihood: record.holdout_log_likelihood,
        }
    }

    pub(crate) fn better(&self, record: &IterationRecord) -> bool {
        let (score, best) = match (record.holdout_log_likelihood, self.holdout_log_likelihood) {
            (Some(score), Some(best)) => (score, best),
            _ => (record.route_share, self.route_share),
        };
        score > best || (score == best && record.gradient_norm < self.gradient_norm)
    }
}

/// What the IRL run leaves in `summary.json` (the study adds the
/// baseline and the comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IrlSummary {
    /// Scenario name.
    pub scenario: String,
    /// Iterations completed.
    pub iterations: u32,
    /// Iteration the run resumed from (0 for a fresh run).
    pub resumed_from: u32,
    /// Best iteration.
    pub best: BestIteration,
    /// Mean route share over the last 10 (or fewer) iterations.
    pub route_share_last_10: f64,
    /// Mean success rate over the last 10 (or fewer) iterations.
    pub success_rate_last_10: f64,
    /// Demonstrated route.
    pub demonstrated_route: Option<String>,
    /// Demonstrations and their states.
    pub demonstrations: usize,
    /// Demonstration states clustered into prototypes.
    pub demonstration_states: usize,
    /// Prototypes.
    pub prototypes: usize,
    /// RBF width.
    pub sigma: f64,
    /// Wall time of this invocation, seconds.
    pub wall_time_s: f64,
    /// Mean wall time per iteration (this invocation), seconds.
    pub seconds_per_iteration: f64,
    /// Settings.
    pub config: IrlConfig,
}
