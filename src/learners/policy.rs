//! Action selection from Q-values.

use rand::Rng;
use rand_pcg::Pcg64;

use crate::actions::{Action, NUM_ACTIONS};
use crate::qfunction::ActionValues;

/// A rule that picks an action given Q(s, .).
pub trait Policy {
    /// Picks an action; `rng` breaks ties and drives exploration.
    fn choose(&self, q: &ActionValues, rng: &mut Pcg64) -> Action;
}

/// Greedy with uniformly random tie-breaking (ties are common while the
/// table is still mostly zero, and breaking them by index would bias the
/// agent towards action 0).
#[derive(Debug, Clone, Copy, Default)]
pub struct Greedy;

impl Policy for Greedy {
    fn choose(&self, q: &ActionValues, rng: &mut Pcg64) -> Action {
        argmax_random_ties(q, rng)
    }
}

/// With probability `epsilon` a uniformly random action, else greedy.
#[derive(Debug, Clone, Copy)]
pub struct EpsilonGreedy {
    /// Exploration probability.
    pub epsilon: f64,
}

impl Policy for EpsilonGreedy {
    fn choose(&self, q: &ActionValues, rng: &mut Pcg64) -> Action {
        if self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon {
            random_action(rng)
        } else {
            argmax_random_ties(q, rng)
        }
    }
}

/// Boltzmann policy pi(a|s) proportional to exp(Q(s,a) / temperature): the
/// soft policy of maximum causal entropy.
#[derive(Debug, Clone, Copy)]
pub struct Softmax {
    /// Temperature; 1 gives the soft-Q policy.
    pub temperature: f64,
}

impl Policy for Softmax {
    fn choose(&self, q: &ActionValues, rng: &mut Pcg64) -> Action {
        SoftmaxWeights::new(q, self.temperature).sample(q, rng)
    }
}

/// `exp((Q(s,a) - max) / T)` for every action and their sum: the soft
/// policy's unnormalised probabilities and, from the same exponentials,
/// the soft value `T log sum exp(Q / T)`. Soft Q-learning needs both for
/// every state it visits; computing them once halves its `exp` calls.
#[derive(Debug, Clone, Copy)]
pub struct SoftmaxWeights {
    max: f32,
    weights: ActionValues,
    total: f32,
}

impl SoftmaxWeights {
    /// The weights of `q` at `temperature`.
    #[inline]
    pub fn new(q: &ActionValues, temperature: f64) -> Self {
        let t = temperature as f32;
        let max = q.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut weights = [0.0f32; NUM_ACTIONS];
        let mut total = 0.0f32;
        for (w, &v) in weights.iter_mut().zip(q) {
            *w = ((v - max) / t).exp();
            total += *w;
        }
        Self { max, weights, total }
    }

    /// An action drawn with probability proportional to its weight (the
    /// greedy one, ties random, if the weights are not finite).
    #[inline]
    pub fn sample(&self, q: &ActionValues, rng: &mut Pcg64) -> Action {
        let mut u = rng.random::<f32>() * self.total;
        for (i, w) in self.weights.iter().enumerate() {
            u -= w;
            if u <= 0.0 {
                return action(i);
            }
        }
        argmax_random_ties(q, rng)
    }

    /// `T log sum_a exp(Q(s,a) / T)` of the `q` these weights were made
    /// from, shifted by the maximum for stability; equal to
    /// [`super::soft_q::log_sum_exp`] of the same values, which it defers to
    /// for the cases the f32 weights cannot represent (non-finite values, a
    /// temperature beyond f32's range).
    #[inline]
    pub fn soft_value(&self, q: &ActionValues, temperature: f64) -> f64 {
        if !(self.max.is_finite() && (temperature as f32).is_normal()) {
            return super::soft_q::log_sum_exp(q, temperature);
        }
        f64::from(self.max) + temperature * f64::from(self.total.ln())
    }
}

/// A uniformly random action.
pub fn random_action(rng: &mut Pcg64) -> Action {
    action(rng.random_range(0..NUM_ACTIONS))
}

/// The index of the largest value, ties broken uniformly at random.
pub fn argmax_random_ties(q: &ActionValues, rng: &mut Pcg64) -> Action {
    let mut best = f32::NEG_INFINITY;
    let mut chosen = 0;
    let mut ties = 0u32;
    for (i, &v) in q.iter().enumerate() {
        if v > best {
            best = v;
            chosen = i;
            ties = 1;
        } else if v == best {
            // Reservoir sampling over the tied maxima.
            ties += 1;
            if rng.random_range(0..ties) == 0 {
                chosen = i;
            }
        }
    }
    action(chosen)
}

fn action(index: usize) -> Action {
    // Indices here come from 0..NUM_ACTIONS.
    Action::from_index(index).unwrap_or(Action::KEEP)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn greedy_takes_the_maximum_and_spreads_ties() {
        let mut rng = Pcg64::seed_from_u64(1);
        let mut q = [0.0f32; NUM_ACTIONS];
        q[17] = 1.0;
        assert_eq!(Greedy.choose(&q, &mut rng).index(), 17);
        let q = [0.0f32; NUM_ACTIONS];
        let mut seen = std::collections::HashSet::new();
        for _ in 0..2000 {
            seen.insert(Greedy.choose(&q, &mut rng).index());
        }
        assert!(seen.len() > 70, "ties reached only {} actions", seen.len());
    }

    #[test]
    fn softmax_prefers_higher_values_in_proportion() {
        let mut rng = Pcg64::seed_from_u64(2);
        let mut q = [f32::NEG_INFINITY; NUM_ACTIONS];
        q[0] = 0.0;
        q[1] = (3.0f32).ln();
        let n = 40_000;
        let ones = (0..n).filter(|_| Softmax { temperature: 1.0 }.choose(&q, &mut rng).index() == 1).count();
        let share = ones as f64 / n as f64;
        assert!((share - 0.75).abs() < 0.01, "share {share}");
    }
}
