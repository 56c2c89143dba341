//! Tabular policies and action-value tables.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::error::{check_len, TabularError};
use super::mdp::Mdp;

/// Tolerance on a policy row's sum.
const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// `Q(s, a)` for every state and action, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QValues {
    n_actions: usize,
    values: Vec<f64>,
}

impl QValues {
    /// All zeros.
    pub fn zeros(n_states: usize, n_actions: usize) -> Self {
        Self { n_actions, values: vec![0.0; n_states * n_actions] }
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.values.len() / self.n_actions
    }

    /// `Q(s, .)`.
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.n_actions..(s + 1) * self.n_actions]
    }

    /// `Q(s, .)`, mutable.
    pub fn row_mut(&mut self, s: usize) -> &mut [f64] {
        &mut self.values[s * self.n_actions..(s + 1) * self.n_actions]
    }

    /// `Q(s, a)`.
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.n_actions + a]
    }
}

/// A policy: one action per state, or a distribution over actions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// `pi(s)`.
    Deterministic(Vec<usize>),
    /// `pi(a | s)` at `probs[s * n_actions + a]`.
    Stochastic {
        /// Number of actions.
        n_actions: usize,
        /// Row-major probabilities.
        probs: Vec<f64>,
    },
}

impl Policy {
    /// The greedy policy of `q` (the lowest action index among ties, so the
    /// result is deterministic).
    pub fn greedy(q: &QValues) -> Self {
        Policy::Deterministic((0..q.n_states()).map(|s| argmax(q.row(s))).collect())
    }

    /// The uniform policy.
    pub fn uniform(n_states: usize, n_actions: usize) -> Self {
        Policy::Stochastic { n_actions, probs: vec![1.0 / n_actions as f64; n_states * n_actions] }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        match self {
            Policy::Deterministic(a) => a.len(),
            Policy::Stochastic { n_actions, probs } => probs.len() / n_actions,
        }
    }

    /// `pi(a | s)`.
    pub fn prob(&self, s: usize, a: usize) -> f64 {
        match self {
            Policy::Deterministic(actions) => f64::from(u8::from(actions[s] == a)),
            Policy::Stochastic { n_actions, probs } => probs[s * n_actions + a],
        }
    }

    /// The most likely action in `s` (lowest index among ties).
    pub fn best_action(&self, s: usize) -> usize {
        match self {
            Policy::Deterministic(actions) => actions[s],
            Policy::Stochastic { n_actions, probs } => argmax(&probs[s * n_actions..(s + 1) * n_actions]),
        }
    }

    /// Draws an action in `s`.
    pub fn sample<R: Rng>(&self, s: usize, rng: &mut R) -> usize {
        match self {
            Policy::Deterministic(actions) => actions[s],
            Policy::Stochastic { n_actions, probs } => {
                sample_discrete(probs[s * n_actions..(s + 1) * n_actions].iter().copied().enumerate(), rng)
            }
        }
    }

    /// Checks that the policy fits the MDP and its rows are distributions.
    pub fn check(&self, mdp: &Mdp) -> Result<(), TabularError> {
        check_len("policy", mdp.n_states(), self.n_states())?;
        match self {
            Policy::Deterministic(actions) => {
                if let Some(s) = actions.iter().position(|&a| a >= mdp.n_actions()) {
                    return Err(TabularError::InvalidConfig(format!(
                        "policy picks action {} in state {s}, the MDP has {}",
                        actions[s],
                        mdp.n_actions()
                    )));
                }
            }
            Policy::Stochastic { n_actions, probs } => {
                check_len("policy actions", mdp.n_actions(), *n_actions)?;
                for (s, row) in probs.chunks(*n_actions).enumerate() {
                    let sum: f64 = row.iter().sum();
                    if row.iter().any(|p| !(p.is_finite() && *p >= 0.0)) || (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
                        return Err(TabularError::InvalidConfig(format!(
                            "policy row of state {s} is not a distribution (sums to {sum})"
                        )));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Draws an item from `(item, probability)` pairs (probabilities summing
/// to 1); if rounding leaves the sum a hair under 1 and the draw beyond it,
/// the last item of positive probability.
pub fn sample_discrete<R: Rng>(items: impl IntoIterator<Item = (usize, f64)>, rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut last = 0;
    for (item, p) in items {
        if p > 0.0 {
            last = item;
        }
        acc += p;
        if u < acc {
            return item;
        }
    }
    last
}

/// Index of the largest value, the lowest among ties.
pub fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate() {
        if v > x[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    #[test]
    fn greedy_breaks_ties_low_and_sampling_follows_probabilities() {
        let mut q = QValues::zeros(2, 3);
        q.row_mut(0).copy_from_slice(&[1.0, 2.0, 2.0]);
        assert_eq!(Policy::greedy(&q), Policy::Deterministic(vec![1, 0]));
        let p = Policy::Stochastic { n_actions: 2, probs: vec![0.25, 0.75, 1.0, 0.0] };
        let mut rng = Pcg64::seed_from_u64(1);
        let draws = 20_000;
        let ones = (0..draws).filter(|_| p.sample(0, &mut rng) == 1).count();
        assert!((ones as f64 / draws as f64 - 0.75).abs() < 0.02);
        assert!((0..100).all(|_| p.sample(1, &mut rng) == 0));
        assert_eq!(p.best_action(0), 1);
    }
}
