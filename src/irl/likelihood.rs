//! How well a policy explains demonstrated walking: the mean log-likelihood
//! per step of the demonstrated actions under the soft-max policy of a
//! Q-function, `log pi(a_t | s_t)` with `pi(a|s) ~ exp(Q(s,a) / T)`. The
//! maximum-causal-entropy objective is this likelihood; on demonstrations
//! the fit did not see, it is the evidence that a learned pedestrian walks
//! like the real ones. Uniform choice scores `-ln 81` per step.

use serde::{Deserialize, Serialize};

use super::demonstrations::Demonstrations;
use crate::actions::NUM_ACTIONS;
use crate::qfunction::QFunction;

/// Temperatures tried when a Q-function has no temperature of its own
/// (the Sarsa baseline): log-spaced, spanning Q-value scales from a
/// hundredth of a unit to a thousand (the baseline's goal reward is 100).
pub const TEMPERATURE_GRID: [f64; 11] = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0];

/// A log-likelihood per step and how many steps it averages.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogLikelihood {
    /// Mean `log pi(a|s)` per demonstrated step, nats.
    pub per_step: f64,
    /// Demonstrated steps.
    pub steps: usize,
    /// The soft-max temperature it was computed at.
    pub temperature: f64,
}

/// `-ln 81`: the log-likelihood per step of choosing uniformly.
pub fn uniform_per_step() -> f64 {
    -(NUM_ACTIONS as f64).ln()
}

/// The mean log-likelihood per step of the demonstrated actions of `demos`
/// under the soft-max policy of `q` at `temperature` (`None` when the
/// demonstrations have no actions).
pub fn log_likelihood(q: &QFunction, temperature: f64, demos: &Demonstrations) -> Option<LogLikelihood> {
    let mut total = 0.0;
    let mut steps = 0usize;
    for (state, action) in demos.steps() {
        let values = q.action_values(state);
        let scaled = values.map(|v| f64::from(v) / temperature);
        let max = scaled.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let log_sum = max + scaled.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
        total += scaled[action.index()] - log_sum;
        steps += 1;
    }
    (steps > 0).then(|| LogLikelihood { per_step: total / steps as f64, steps, temperature })
}

/// The best log-likelihood of `q` over [`TEMPERATURE_GRID`]: how well a
/// policy with no temperature of its own (the greedy baseline) can explain
/// the demonstrations at its most favourable temperature.
pub fn best_log_likelihood(q: &QFunction, demos: &Demonstrations) -> Option<LogLikelihood> {
    TEMPERATURE_GRID
        .iter()
        .filter_map(|&t| log_likelihood(q, t, demos))
        .filter(|l| l.per_step.is_finite())
        .max_by(|a, b| a.per_step.total_cmp(&b.per_step))
}

/// The log-likelihood on `evaluated` of `q` at the temperature that
/// explains `fitted` best, among `acting` and [`TEMPERATURE_GRID`]: how
/// well the learned values rank the actions of demonstrations the fit did
/// not see, once the policy's sharpness is calibrated on data it did see
/// (a policy that prefers the demonstrated actions but more decisively than
/// real walkers choose them scores far below uniform at its own
/// temperature).
pub fn calibrated_log_likelihood(
    q: &QFunction,
    acting: f64,
    fitted: &Demonstrations,
    evaluated: &Demonstrations,
) -> Option<LogLikelihood> {
    let temperature = std::iter::once(acting)
        .chain(TEMPERATURE_GRID)
        .filter_map(|t| log_likelihood(q, t, fitted))
        .filter(|l| l.per_step.is_finite())
        .max_by(|a, b| a.per_step.total_cmp(&b.per_step))?
        .temperature;
    log_likelihood(q, temperature, evaluated)
}
