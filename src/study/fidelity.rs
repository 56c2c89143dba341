//! The study's evidence that IRL learned: how well each policy explains the
//! actions of demonstrations the fit did not see (log-likelihood per step),
//! against choosing uniformly and against the goal-rewarded baseline at its
//! most favourable temperature. Unlike P(f_demo, f_pi), which an untrained
//! policy already scores well on, this is only high for a policy that
//! walks like the held-out people.

use serde::{Deserialize, Serialize};

use crate::irl::{
    best_log_likelihood, calibrated_log_likelihood, log_likelihood, uniform_per_step, Demonstrations, LogLikelihood,
};
use crate::qfunction::QFunction;

/// Held-out log-likelihoods per step of a study's policies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fidelity {
    /// Demonstrations held out of the fit.
    pub held_out_demonstrations: usize,
    /// Their demonstrated steps.
    pub held_out_steps: usize,
    /// Choosing uniformly among the 81 actions: `-ln 81`.
    pub uniform: f64,
    /// The best IRL iteration's soft policy at its temperature.
    pub irl: Option<LogLikelihood>,
    /// The same Q-function at the temperature that explains the fitted
    /// demonstrations best ([`calibrated_log_likelihood`]): the verdict's
    /// measure.
    #[serde(default)]
    pub irl_calibrated: Option<LogLikelihood>,
    /// The soft policy of IRL's first iteration (theta = 0: what the
    /// forward learner alone gives).
    pub irl_iteration_0: Option<f64>,
    /// The baseline's Q-function at its best temperature on the same data.
    pub baseline: Option<LogLikelihood>,
    /// Whether the best iteration is iteration 0 itself (theta = 0), which
    /// learned nothing from the demonstrations whatever its likelihood:
    /// calibrated, it may beat its own value at the acting temperature.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub best_is_iteration_0: bool,
}

impl Fidelity {
    /// The likelihoods of `irl` (the Q-function of iteration
    /// `best_iteration`, at `temperature`, and calibrated on `fitted`) and
    /// `baseline` on `held_out`; `iteration_0` is the first iteration's
    /// recorded value.
    pub fn measure(
        fitted: &Demonstrations,
        held_out: &Demonstrations,
        (irl, temperature, best_iteration): (&QFunction, f64, u32),
        baseline: &QFunction,
        baseline_held_out: &Demonstrations,
        iteration_0: Option<f64>,
    ) -> Self {
        let irl_calibrated = calibrated_log_likelihood(irl, temperature, fitted, held_out);
        let irl = log_likelihood(irl, temperature, held_out);
        Self {
            held_out_demonstrations: held_out.len(),
            held_out_steps: irl.map_or(0, |l| l.steps),
            uniform: uniform_per_step(),
            irl,
            irl_calibrated,
            irl_iteration_0: iteration_0,
            baseline: best_log_likelihood(baseline, baseline_held_out),
            best_is_iteration_0: best_iteration == 0,
        }
    }

    /// Whether IRL learned: its policy (calibrated, when measured) explains
    /// the held-out demonstrations
    /// better than uniform choice, better than the baseline does, and
    /// better than the first iteration's policy (theta = 0: a best iteration
    /// 0 learned nothing from the demonstrations, and is never "learned").
    pub fn irl_learned(&self) -> bool {
        !self.best_is_iteration_0
            && self.irl_calibrated.or(self.irl).is_some_and(|irl| {
                irl.per_step > self.uniform
                    && self.baseline.is_none_or(|b| irl.per_step > b.per_step)
                    && self.irl_iteration_0.is_none_or(|first| irl.per_step > first)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ll(per_step: f64) -> Option<LogLikelihood> {
        Some(LogLikelihood { per_step, steps: 10, temperature: 1.0 })
    }

    fn fidelity(irl: f64, iteration_0: f64, baseline: f64) -> Fidelity {
        Fidelity {
            held_out_demonstrations: 2,
            held_out_steps: 10,
            uniform: uniform_per_step(),
            irl: ll(irl),
            irl_calibrated: None,
            irl_iteration_0: Some(iteration_0),
            baseline: ll(baseline),
            best_is_iteration_0: false,
        }
    }

    #[test]
    fn irl_learned_only_when_it_beats_uniform_the_baseline_and_its_own_start() {
        assert!(fidelity(-2.0, -4.3, -4.0).irl_learned());
        assert!(!fidelity(-4.5, -4.6, -5.0).irl_learned(), "worse than uniform");
        assert!(!fidelity(-3.0, -4.3, -2.5).irl_learned(), "worse than the baseline");
        assert!(!fidelity(-4.3, -4.3, -4.4).irl_learned(), "the best iteration is iteration 0");
    }

    #[test]
    fn the_verdict_takes_the_calibrated_likelihood_when_there_is_one() {
        let sharp = Fidelity { irl_calibrated: ll(-2.0), ..fidelity(-15.0, -4.3, -4.0) };
        assert!(sharp.irl_learned(), "ranks the held-out actions well once calibrated");
        let wrong = Fidelity { irl_calibrated: ll(-4.6), ..fidelity(-2.0, -4.3, -4.0) };
        assert!(!wrong.irl_learned(), "calibrated, it explains them worse than uniform");
        // Calibrated, iteration 0 beats its own value at the acting
        // temperature; it still learned nothing from the demonstrations.
        let first = Fidelity { irl_calibrated: ll(-4.30), best_is_iteration_0: true, ..fidelity(-4.39, -4.39, -4.39) };
        assert!(!first.irl_learned());
        assert!(Fidelity { best_is_iteration_0: false, ..first }.irl_learned());
    }
}
