//! Plain gradient ascent on the feature-matching log-likelihood shared by
//! maximum-entropy and maximum-causal-entropy IRL: `theta += lr (f_demo -
//! Phi^T D(theta))`, with `D` the expected state visitation counts of the
//! model's policy for reward `Phi theta`.

use serde::{Deserialize, Serialize};

use super::error::TabularError;
use super::features::FeatureMap;
use super::irl::{Curve, IrlProblem, IrlSolution};
use super::policy::Policy;

/// Step size, iteration count and start of the ascent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GradientConfig {
    /// Constant learning rate.
    pub learning_rate: f64,
    /// Number of gradient steps.
    pub iterations: usize,
    /// Every weight starts at this value.
    pub initial_weight: f64,
}

impl Default for GradientConfig {
    fn default() -> Self {
        Self { learning_rate: 0.1, iterations: 750, initial_weight: 0.0 }
    }
}

impl GradientConfig {
    fn validate(&self) -> Result<(), TabularError> {
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(TabularError::InvalidConfig(format!(
                "learning_rate must be positive, got {}",
                self.learning_rate
            )));
        }
        if self.iterations == 0 {
            return Err(TabularError::InvalidConfig("iterations must be at least 1".into()));
        }
        if !self.initial_weight.is_finite() {
            return Err(TabularError::InvalidConfig("initial_weight must be finite".into()));
        }
        Ok(())
    }
}

/// Name of the convergence curve: the largest feature-matching error.
pub const GRADIENT_CURVE: &str = "gradient max-norm";

/// The model an entropy IRL method fits: for a reward, its policy and the
/// expected visitation counts that policy produces.
pub(crate) trait VisitationModel {
    /// Policy and expected counts per state for `reward`.
    fn policy_and_counts(&self, reward: &[f64]) -> Result<(Policy, Vec<f64>), TabularError>;
}

/// Runs the ascent; `target` are the demonstrations' visit counts per state.
pub(crate) fn ascend(
    problem: &IrlProblem,
    config: &GradientConfig,
    target: &[f64],
    model: &dyn VisitationModel,
) -> Result<IrlSolution, TabularError> {
    config.validate()?;
    let features: &FeatureMap = problem.features;
    let f_demo = features.expectation(target)?;
    let mut theta = vec![config.initial_weight; features.n_features()];
    let mut curve = Vec::with_capacity(config.iterations);
    for _ in 0..config.iterations {
        let reward = features.reward(&theta)?;
        let (_, counts) = model.policy_and_counts(&reward)?;
        let f_model = features.expectation(&counts)?;
        let mut norm = 0.0f64;
        for ((w, d), m) in theta.iter_mut().zip(&f_demo).zip(&f_model) {
            let g = d - m;
            norm = norm.max(g.abs());
            *w += config.learning_rate * g;
        }
        if !norm.is_finite() {
            return Err(TabularError::NonFinite("IRL gradient"));
        }
        curve.push(norm);
    }
    let reward = features.reward(&theta)?;
    let (policy, _) = model.policy_and_counts(&reward)?;
    Ok(IrlSolution {
        reward,
        weights: Some(theta),
        policy,
        curves: vec![Curve { name: GRADIENT_CURVE.into(), values: curve }],
    })
}
