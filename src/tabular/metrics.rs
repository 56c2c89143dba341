//! How good a recovered reward is, measured against the true one.

use super::error::{check_len, TabularError};
use super::mdp::Mdp;
use super::policy::Policy;
use super::solve::{expected_return, policy_evaluation, value_iteration, SolverConfig};

/// Policy loss: the expected return (from the start distribution) of an
/// optimal policy minus that of `policy`, both under the TRUE reward.
/// Zero means the learned policy is optimal.
pub fn policy_loss(
    mdp: &Mdp,
    true_reward: &[f64],
    policy: &Policy,
    config: &SolverConfig,
) -> Result<f64, TabularError> {
    let optimal = value_iteration(mdp, true_reward, config)?;
    let learned = policy_evaluation(mdp, true_reward, policy)?;
    Ok(expected_return(mdp, &optimal.values) - expected_return(mdp, &learned))
}

/// A reward shifted to zero mean and scaled to unit Euclidean norm (a
/// constant reward maps to all zeros).
pub fn normalise(reward: &[f64]) -> Vec<f64> {
    let n = reward.len().max(1) as f64;
    let mean = reward.iter().sum::<f64>() / n;
    let centred: Vec<f64> = reward.iter().map(|r| r - mean).collect();
    let norm = centred.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm == 0.0 {
        return centred;
    }
    centred.iter().map(|x| x / norm).collect()
}

/// Reward loss: the Euclidean (L2) norm of the difference of the two
/// [`normalise`]d rewards; 0 for the same reward up to shift and positive
/// scale, at most 2.
pub fn reward_loss(true_reward: &[f64], learned: &[f64]) -> Result<f64, TabularError> {
    check_len("learned reward", true_reward.len(), learned.len())?;
    let a = normalise(true_reward);
    let b = normalise(learned);
    Ok(a.iter().zip(&b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::grid::GridWorld;

    #[test]
    fn losses_vanish_for_the_truth_and_grow_for_a_bad_policy() {
        let grid = GridWorld::default();
        let mdp = grid.mdp().unwrap();
        let r = grid.reward();
        let cfg = SolverConfig::default();
        let best = value_iteration(&mdp, &r, &cfg).unwrap().policy;
        assert!(policy_loss(&mdp, &r, &best, &cfg).unwrap().abs() < 1e-9);
        // Always west: the goal (top right) is reached only by slipping.
        let west = Policy::Deterministic(vec![2; mdp.n_states()]);
        assert!(policy_loss(&mdp, &r, &west, &cfg).unwrap() > 0.1);
        let scaled: Vec<f64> = r.iter().map(|x| 10.0 * x + 3.0).collect();
        assert!(reward_loss(&r, &scaled).unwrap() < 1e-12);
        let flipped: Vec<f64> = r.iter().map(|x| -x).collect();
        assert!((reward_loss(&r, &flipped).unwrap() - 2.0).abs() < 1e-12);
    }
}
