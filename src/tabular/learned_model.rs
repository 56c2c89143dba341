//! Apprenticeship learning with a learned model (Abbeel and Ng 2005).
//!
//! The reward is known, the transitions are not. From the expert's
//! trials, estimate `P(s' | s, a)` by maximum likelihood (visit counts);
//! plan the optimal policy of the estimated MDP; run it in the true MDP;
//! stop once its value is within `epsilon` of the expert's, otherwise add
//! its trials to the data and repeat. Pairs `(s, a)` never tried are
//! modelled as staying in `s` (the estimate needs some distribution there,
//! and a self-loop neither rewards nor punishes the unknown).
//!
//! The test in the true MDP uses exact policy evaluation (the true MDP
//! stands in for the real system whose returns the paper measures), so
//! the stopping rule is free of Monte Carlo noise; the new trials are
//! still sampled.

use serde::Serialize;

use super::demos::{self, Demo, DemoConfig};
use super::error::TabularError;
use super::mdp::{Mdp, Transition};
use super::policy::Policy;
use super::solve::{expected_return, policy_evaluation, value_iteration, SolverConfig};

/// Settings of [`learn_with_model`].
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedModelConfig {
    /// Stop once the policy's true value is at least the expert's minus
    /// this.
    pub epsilon: f64,
    /// Trials of each new policy added to the data per iteration.
    pub trials_per_iteration: usize,
    /// Steps per trial at most.
    pub max_steps: usize,
    /// Give up after this many iterations.
    pub max_iterations: usize,
    /// Planner.
    pub planning: SolverConfig,
    /// Seed of the first new trials; each later iteration uses the next seed.
    pub seed: u64,
}

impl Default for LearnedModelConfig {
    fn default() -> Self {
        Self {
            epsilon: 0.01,
            trials_per_iteration: 1,
            max_steps: 50,
            max_iterations: 100,
            planning: SolverConfig::default(),
            seed: 0,
        }
    }
}

/// One iteration of [`learn_with_model`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelIteration {
    /// 1-based iteration number.
    pub iteration: usize,
    /// Trials in the data the model was estimated from.
    pub trials: usize,
    /// Value (expected return from the start distribution) of the
    /// planned policy in the true MDP.
    pub true_value: f64,
    /// Its value in the estimated MDP.
    pub model_value: f64,
}

/// What [`learn_with_model`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedModelResult {
    /// The last planned policy.
    pub policy: Policy,
    /// The last estimated MDP.
    pub model: Mdp,
    /// The expert's value in the true MDP.
    pub expert_value: f64,
    /// Per-iteration values.
    pub iterations: Vec<ModelIteration>,
    /// True if the policy came within `epsilon` of the expert.
    pub converged: bool,
}

/// Maximum-likelihood transitions from trials. Terminal flags and the
/// start distribution are taken from `like` (they are observable); an
/// untried pair stays in place.
pub fn estimate_mdp(like: &Mdp, trials: &[Demo]) -> Result<Mdp, TabularError> {
    demos::check(like, trials)?;
    let (n, m) = (like.n_states(), like.n_actions());
    let mut counts = vec![std::collections::BTreeMap::<usize, f64>::new(); n * m];
    for d in trials {
        for (t, &a) in d.actions.iter().enumerate() {
            *counts[d.states[t] * m + a].entry(d.states[t + 1]).or_insert(0.0) += 1.0;
        }
    }
    let transitions = (0..n)
        .map(|s| {
            (0..m)
                .map(|a| {
                    if like.is_terminal(s) {
                        return Vec::new();
                    }
                    let c = &counts[s * m + a];
                    let total: f64 = c.values().sum();
                    if total == 0.0 {
                        return vec![Transition { next: s, prob: 1.0 }];
                    }
                    c.iter().map(|(&next, &k)| Transition { next, prob: k / total }).collect()
                })
                .collect()
        })
        .collect();
    Mdp::new(transitions, like.terminal().to_vec(), like.start().to_vec(), like.gamma())
}

/// Runs the learned-model loop (module docs): `expert_trials` are the
/// expert's demonstrations in `true_mdp`, `expert` its policy (used only
/// to measure the expert's value), `reward` the known reward.
pub fn learn_with_model(
    true_mdp: &Mdp,
    reward: &[f64],
    expert: &Policy,
    expert_trials: &[Demo],
    config: &LearnedModelConfig,
) -> Result<LearnedModelResult, TabularError> {
    if !(config.epsilon.is_finite() && config.epsilon >= 0.0) {
        return Err(TabularError::InvalidConfig(format!("epsilon must be non-negative, got {}", config.epsilon)));
    }
    if config.max_iterations == 0 {
        return Err(TabularError::InvalidConfig("max_iterations must be at least 1".into()));
    }
    let expert_value = expected_return(true_mdp, &policy_evaluation(true_mdp, reward, expert)?);
    let mut trials = expert_trials.to_vec();
    let mut iterations = Vec::new();
    let mut seed = config.seed;
    for iteration in 1..=config.max_iterations {
        let model = estimate_mdp(true_mdp, &trials)?;
        let plan = value_iteration(&model, reward, &config.planning)?;
        let true_value = expected_return(true_mdp, &policy_evaluation(true_mdp, reward, &plan.policy)?);
        let model_value = expected_return(&model, &plan.values);
        iterations.push(ModelIteration { iteration, trials: trials.len(), true_value, model_value });
        let converged = true_value >= expert_value - config.epsilon;
        if converged || iteration == config.max_iterations {
            return Ok(LearnedModelResult { policy: plan.policy, model, expert_value, iterations, converged });
        }
        let demo_config = DemoConfig { count: config.trials_per_iteration, max_steps: config.max_steps, seed };
        trials.extend(demos::generate(true_mdp, &plan.policy, &demo_config)?);
        seed = seed.wrapping_add(1);
    }
    Err(TabularError::InvalidConfig("max_iterations must be at least 1".into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::grid::{Cell, GridWorld};

    fn world() -> (Mdp, Vec<f64>, Policy) {
        let goal = Cell { x: 3, y: 3 };
        let grid =
            GridWorld { width: 4, height: 4, terminal: vec![goal], rewards: vec![(goal, 1.0)], ..GridWorld::default() };
        let mdp = grid.mdp().unwrap();
        let reward = grid.reward();
        let expert = value_iteration(&mdp, &reward, &SolverConfig::default()).unwrap().policy;
        (mdp, reward, expert)
    }

    #[test]
    fn estimate_converges_to_the_true_transitions() {
        let (mdp, _, _) = world();
        let uniform = Policy::uniform(mdp.n_states(), mdp.n_actions());
        let trials = demos::generate(&mdp, &uniform, &DemoConfig { count: 3_000, max_steps: 40, seed: 5 }).unwrap();
        let model = estimate_mdp(&mdp, &trials).unwrap();
        let (truth, est) = (mdp.dense_transitions(), model.dense_transitions());
        let worst = truth
            .iter()
            .flatten()
            .flatten()
            .zip(est.iter().flatten().flatten())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "largest error {worst}");
    }

    #[test]
    fn untried_pairs_stay_in_place() {
        let (mdp, _, _) = world();
        let one = Demo { states: vec![0, 1], actions: vec![0] };
        let model = estimate_mdp(&mdp, &[one]).unwrap();
        assert_eq!(model.outcomes(0, 0), &[Transition { next: 1, prob: 1.0 }]);
        assert_eq!(model.outcomes(5, 2), &[Transition { next: 5, prob: 1.0 }]);
    }

    fn one_hot_start(n: usize, s: usize) -> Vec<f64> {
        let mut p = vec![0.0; n];
        p[s] = 1.0;
        p
    }

    #[test]
    fn loop_comes_within_epsilon_of_the_expert_with_enough_trials() {
        let (mdp, reward, expert) = world();
        let start = one_hot_start(mdp.n_states(), 0);
        let mdp = mdp.with_start(start).unwrap();
        let trials = demos::generate(&mdp, &expert, &DemoConfig { count: 12, max_steps: 40, seed: 2 }).unwrap();
        let cfg = LearnedModelConfig { seed: 100, ..LearnedModelConfig::default() };
        let result = learn_with_model(&mdp, &reward, &expert, &trials, &cfg).unwrap();
        assert!(result.converged);
        let last = &result.iterations[result.iterations.len() - 1];
        assert!(last.true_value >= result.expert_value - cfg.epsilon);
    }

    #[test]
    fn new_trials_correct_the_model_where_the_policy_goes() {
        // Two expert trials from a fixed start: the model overrates the
        // planned policy; its own trials bring the estimate down to the truth.
        let (mdp, reward, expert) = world();
        let start = one_hot_start(mdp.n_states(), 0);
        let mdp = mdp.with_start(start).unwrap();
        let trials = demos::generate(&mdp, &expert, &DemoConfig { count: 2, max_steps: 40, seed: 9 }).unwrap();
        let cfg = LearnedModelConfig { seed: 100, max_iterations: 60, ..LearnedModelConfig::default() };
        let result = learn_with_model(&mdp, &reward, &expert, &trials, &cfg).unwrap();
        let gap = |it: &ModelIteration| (it.model_value - it.true_value).abs();
        let (first, last) = (&result.iterations[0], &result.iterations[result.iterations.len() - 1]);
        assert!(gap(last) < gap(first) / 2.0, "gap {} -> {}", gap(first), gap(last));
        assert!(result.iterations.windows(2).all(|w| w[1].trials == w[0].trials + cfg.trials_per_iteration));
    }
}
