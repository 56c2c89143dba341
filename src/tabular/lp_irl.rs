//! Linear-programming IRL (Ng and Russell 2000).
//!
//! [`lp_irl`] is the finite-state version with a known expert policy
//! `pi`: it finds the state reward `R` maximising the sum over states of
//! the margin `min_{a != pi(s)} (P_pi(s) - P_a(s)) (I - gamma P_pi)^-1 R`
//! less `lambda ||R||_1`, subject to every such margin being non-negative
//! and `|R(s)| <= R_max`. A larger `lambda` trades margin for sparsity,
//! so the recovered reward becomes simpler.
//!
//! [`sampled_lp_irl`] is the sampled-trajectory version with a linear
//! reward `R = alpha . phi`, `|alpha_i| <= 1`: it keeps a growing set of
//! policies, and each round maximises `sum_k p(alpha . (mu_E - mu_k))`
//! with `p(x) = x` for `x >= 0` and `p(x) = penalty * x` otherwise, then
//! adds the optimal policy of the new reward to the set.

use nalgebra::DMatrix;

use super::demos;
use super::error::{check_len, TabularError};
use super::features::FeatureMap;
use super::irl::{Curve, IrlProblem, IrlSolution, IrlSolver};
use super::mdp::Mdp;
use super::optim::{OptimConfig, Program};
use super::policy::Policy;
use super::solve::{feature_expectations, value_iteration, SolverConfig};

/// Settings of [`lp_irl`].
#[derive(Debug, Clone, PartialEq)]
pub struct LpIrlConfig {
    /// Bound on `|R(s)|`.
    pub r_max: f64,
    /// Weight `lambda` of the L1 penalty.
    pub l1_penalty: f64,
    /// Rewards smaller than this in magnitude are set to 0: the
    /// interior-point solution carries residuals of the order of the
    /// solver's tolerance, which would otherwise decide the greedy policy
    /// of an all-zero reward.
    pub zero_tolerance: f64,
    /// LP solver settings.
    pub solver: OptimConfig,
}

impl Default for LpIrlConfig {
    fn default() -> Self {
        Self { r_max: 1.0, l1_penalty: 0.0, zero_tolerance: 1e-7, solver: OptimConfig::default() }
    }
}

/// The reward [`lp_irl`] recovered.
#[derive(Debug, Clone, PartialEq)]
pub struct LpIrlResult {
    /// `R(s)`.
    pub reward: Vec<f64>,
    /// Optimality margin `min_{a != pi(s)} (P_pi(s) - P_a(s)) V_pi` per
    /// state under the recovered reward, which is `(Q(s, pi(s)) - Q(s, a))
    /// / gamma` (0 where no other action differs).
    pub margins: Vec<f64>,
    /// LP objective: sum of margins minus `lambda ||R||_1`.
    pub objective: f64,
}

/// `(I - gamma P_pi)^-1` of the deterministic policy `actions` (checked
/// by the caller): column `k` holds the discounted visits to state `k`
/// from each start state, so `V_pi = M R`.
pub(crate) fn transfer_matrix(mdp: &Mdp, actions: &[usize]) -> Result<DMatrix<f64>, TabularError> {
    let n = mdp.n_states();
    let mut m = DMatrix::<f64>::identity(n, n);
    for (s, &a) in actions.iter().enumerate() {
        for t in mdp.outcomes(s, a) {
            m[(s, t.next)] -= mdp.gamma() * t.prob;
        }
    }
    m.try_inverse().ok_or(TabularError::Singular("(I - gamma P_pi)"))
}

/// Row `(P_pi(s) - P_a(s)) M` of the margin of action `a` in state `s`.
fn margin_row(mdp: &Mdp, transfer: &DMatrix<f64>, s: usize, pi_s: usize, a: usize) -> Vec<f64> {
    let n = mdp.n_states();
    let mut diff = vec![0.0; n];
    for t in mdp.outcomes(s, pi_s) {
        diff[t.next] += t.prob;
    }
    for t in mdp.outcomes(s, a) {
        diff[t.next] -= t.prob;
    }
    (0..n).map(|k| (0..n).map(|j| diff[j] * transfer[(j, k)]).sum()).collect()
}

/// Rows that differ from zero by less than this are the same action.
const SAME_ACTION_TOLERANCE: f64 = 1e-12;

/// Finite-state LP-IRL with a known deterministic policy (module docs).
pub fn lp_irl(mdp: &Mdp, policy: &Policy, config: &LpIrlConfig) -> Result<LpIrlResult, TabularError> {
    if !(config.r_max.is_finite() && config.r_max > 0.0) {
        return Err(TabularError::InvalidConfig(format!("r_max must be positive, got {}", config.r_max)));
    }
    if !(config.l1_penalty.is_finite() && config.l1_penalty >= 0.0) {
        return Err(TabularError::InvalidConfig(format!("l1_penalty must be non-negative, got {}", config.l1_penalty)));
    }
    policy.check(mdp)?;
    let n = mdp.n_states();
    // A stochastic policy is read as its most likely action per state.
    let policy: Vec<usize> = (0..n).map(|s| policy.best_action(s)).collect();
    let transfer = transfer_matrix(mdp, &policy)?;
    // Variables: R (0..n), margins t (n..2n), |R| bounds u (2n..3n).
    let (r, t, u) = (0, n, 2 * n);
    let mut lp = Program::new(3 * n);
    let mut rows = Vec::new();
    for (s, &pi_s) in policy.iter().enumerate() {
        lp.add_linear(t + s, -1.0)?;
        lp.add_linear(u + s, config.l1_penalty)?;
        lp.bounds(r + s, -config.r_max, config.r_max)?;
        lp.ge(&[(u + s, 1.0), (r + s, -1.0)], 0.0)?;
        lp.ge(&[(u + s, 1.0), (r + s, 1.0)], 0.0)?;
        let mut any = false;
        for a in (0..mdp.n_actions()).filter(|&a| a != pi_s) {
            let row = margin_row(mdp, &transfer, s, pi_s, a);
            if row.iter().all(|c| c.abs() < SAME_ACTION_TOLERANCE) {
                continue;
            }
            any = true;
            let terms: Vec<(usize, f64)> = row.iter().enumerate().map(|(k, &c)| (r + k, c)).collect();
            lp.ge(&terms, 0.0)?;
            let mut with_t = terms.clone();
            with_t.push((t + s, -1.0));
            lp.ge(&with_t, 0.0)?;
            rows.push((s, row));
        }
        if !any {
            // No alternative action here: the margin is zero.
            lp.le(&[(t + s, 1.0)], 0.0)?;
        }
    }
    let solution = lp.solve(&config.solver)?;
    let reward: Vec<f64> =
        solution.x[r..r + n].iter().map(|&x| if x.abs() < config.zero_tolerance { 0.0 } else { x }).collect();
    let mut margins = vec![f64::INFINITY; n];
    for (s, row) in &rows {
        let m: f64 = row.iter().zip(&reward).map(|(c, x)| c * x).sum();
        margins[*s] = margins[*s].min(m);
    }
    for m in &mut margins {
        if m.is_infinite() {
            *m = 0.0;
        }
    }
    Ok(LpIrlResult { reward, margins, objective: -solution.objective })
}

/// Settings of [`sampled_lp_irl`].
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLpIrlConfig {
    /// Rounds (policies added after the uniform start policy).
    pub rounds: usize,
    /// Bound on `|alpha_i|`.
    pub alpha_max: f64,
    /// Slope of `p(x)` for `x < 0` (Ng and Russell use 2): how much more a
    /// policy that beats the expert counts than one that loses to it.
    pub penalty: f64,
    /// Planner for the optimal policy of each reward and the feature
    /// expectations of the candidate policies.
    pub planning: SolverConfig,
    /// LP solver settings.
    pub solver: OptimConfig,
}

impl Default for SampledLpIrlConfig {
    fn default() -> Self {
        Self {
            rounds: 20,
            alpha_max: 1.0,
            penalty: 2.0,
            planning: SolverConfig::default(),
            solver: OptimConfig::default(),
        }
    }
}

/// What [`sampled_lp_irl`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLpIrlResult {
    /// Reward weights `alpha` of the last round.
    pub weights: Vec<f64>,
    /// `R = alpha . phi`.
    pub reward: Vec<f64>,
    /// The candidate policies, the uniform start policy first.
    pub policies: Vec<Policy>,
    /// LP objective `sum_k p(alpha . (mu_E - mu_k))` per round.
    pub objectives: Vec<f64>,
    /// True if a round's optimal policy was already a candidate (the set,
    /// and so the LP, can no longer change).
    pub converged: bool,
}

/// Sampled-trajectory LP-IRL with a linear reward (module docs);
/// `expert_mu` are the expert's feature expectations estimated from its
/// trajectories.
pub fn sampled_lp_irl(
    mdp: &Mdp,
    features: &FeatureMap,
    expert_mu: &[f64],
    config: &SampledLpIrlConfig,
) -> Result<SampledLpIrlResult, TabularError> {
    features.check_states(mdp.n_states())?;
    check_len("expert feature expectations", features.n_features(), expert_mu.len())?;
    if !(config.alpha_max.is_finite() && config.alpha_max > 0.0) {
        return Err(TabularError::InvalidConfig(format!("alpha_max must be positive, got {}", config.alpha_max)));
    }
    if !(config.penalty.is_finite() && config.penalty >= 1.0) {
        return Err(TabularError::InvalidConfig(format!("penalty must be at least 1, got {}", config.penalty)));
    }
    let d = features.n_features();
    let start = Policy::uniform(mdp.n_states(), mdp.n_actions());
    let mut mus = vec![feature_expectations(mdp, &start, features, &config.planning)?];
    let mut policies = vec![start];
    let mut objectives = Vec::new();
    let mut weights = vec![0.0; d];
    let mut converged = false;
    for _ in 0..config.rounds {
        // Variables: alpha (0..d), z_k (d..d+k) with z_k <= p(alpha . diff_k).
        let k = mus.len();
        let mut lp = Program::new(d + k);
        for i in 0..d {
            lp.bounds(i, -config.alpha_max, config.alpha_max)?;
        }
        for (j, mu) in mus.iter().enumerate() {
            lp.add_linear(d + j, -1.0)?;
            for slope in [1.0, config.penalty] {
                let mut terms: Vec<(usize, f64)> = (0..d).map(|i| (i, slope * (expert_mu[i] - mu[i]))).collect();
                terms.push((d + j, -1.0));
                lp.ge(&terms, 0.0)?;
            }
        }
        let solution = lp.solve(&config.solver)?;
        weights = solution.x[..d].to_vec();
        objectives.push(-solution.objective);
        let policy = value_iteration(mdp, &features.reward(&weights)?, &config.planning)?.policy;
        if policies.contains(&policy) {
            converged = true;
            break;
        }
        mus.push(feature_expectations(mdp, &policy, features, &config.planning)?);
        policies.push(policy);
    }
    let reward = features.reward(&weights)?;
    Ok(SampledLpIrlResult { weights, reward, policies, objectives, converged })
}

/// Sampled-trajectory LP-IRL as an [`IrlSolver`]: `mu_E` comes from the
/// demonstrations.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampledLpIrl {
    /// Settings.
    pub config: SampledLpIrlConfig,
}

impl IrlSolver for SampledLpIrl {
    fn name(&self) -> &'static str {
        "lp-irl-sampled"
    }

    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError> {
        let expert_mu = demos::feature_expectations(problem.demos, problem.features, problem.mdp.gamma())?;
        let result = sampled_lp_irl(problem.mdp, problem.features, &expert_mu, &self.config)?;
        let policy = value_iteration(problem.mdp, &result.reward, &self.config.planning)?.policy;
        Ok(IrlSolution {
            reward: result.reward,
            weights: Some(result.weights),
            policy,
            curves: vec![Curve { name: "LP objective".into(), values: result.objectives }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::grid::{GridWorld, SlipModel};
    use crate::tabular::metrics::policy_loss;
    use crate::tabular::solve::policy_evaluation;

    /// Ng and Russell's 5x5 grid: 30% random moves, reward 1 top right.
    fn world() -> (Mdp, Vec<f64>, Policy) {
        let grid = GridWorld { success: 0.7, slip: SlipModel::UniformRandom, ..GridWorld::default() };
        let mdp = grid.mdp().unwrap();
        let reward = grid.reward();
        let expert = value_iteration(&mdp, &reward, &SolverConfig::default()).unwrap().policy;
        (mdp, reward, expert)
    }

    #[test]
    fn recovered_reward_makes_the_expert_optimal() {
        let (mdp, reward, expert) = world();
        let cfg = SolverConfig::default();
        for l1_penalty in [0.0, 0.5] {
            let result = lp_irl(&mdp, &expert, &LpIrlConfig { l1_penalty, ..LpIrlConfig::default() }).unwrap();
            assert!(result.reward.iter().all(|r| r.abs() <= 1.0 + 1e-6));
            assert!(result.margins.iter().all(|&m| m >= -1e-7), "{:?}", result.margins);
            // The expert is optimal under the recovered reward ...
            assert!(policy_loss(&mdp, &result.reward, &expert, &cfg).unwrap() < 1e-6);
            // ... and planning on it is optimal under the true one.
            let planned = value_iteration(&mdp, &result.reward, &cfg).unwrap().policy;
            assert!(policy_loss(&mdp, &reward, &planned, &cfg).unwrap() < 1e-6, "lambda {l1_penalty}");
            // The goal carries the largest reward.
            let goal = mdp.n_states() - 1;
            assert!((0..goal).all(|s| result.reward[s] <= result.reward[goal] + 1e-9));
        }
    }

    #[test]
    fn larger_lambda_gives_a_simpler_reward() {
        let (mdp, _, expert) = world();
        let l1 = |lambda: f64| {
            let r =
                lp_irl(&mdp, &expert, &LpIrlConfig { l1_penalty: lambda, ..LpIrlConfig::default() }).unwrap().reward;
            r.iter().map(|x| x.abs()).sum::<f64>()
        };
        let norms: Vec<f64> = [0.0, 0.2, 1.0, 100.0].iter().map(|&l| l1(l)).collect();
        assert!(norms.windows(2).all(|w| w[1] <= w[0] + 1e-6), "{norms:?}");
        assert!(norms[0] > 1.0 && norms[3] < 1e-6, "{norms:?}");
    }

    #[test]
    fn transfer_matrix_gives_policy_values() {
        let (mdp, reward, expert) = world();
        let actions: Vec<usize> = (0..mdp.n_states()).map(|s| expert.best_action(s)).collect();
        let m = transfer_matrix(&mdp, &actions).unwrap();
        let exact = policy_evaluation(&mdp, &reward, &expert).unwrap();
        for (s, v) in exact.iter().enumerate() {
            let mv: f64 = (0..mdp.n_states()).map(|k| m[(s, k)] * reward[k]).sum();
            assert!((mv - v).abs() < 1e-9);
        }
    }

    #[test]
    fn sampled_version_finds_a_near_optimal_linear_reward() {
        let (mdp, reward, expert) = world();
        let features = FeatureMap::one_hot(mdp.n_states());
        let trials = demos::generate(&mdp, &expert, &demos::DemoConfig { count: 500, max_steps: 60, seed: 3 }).unwrap();
        let problem = IrlProblem::new(&mdp, &features, &trials).unwrap();
        let solution = SampledLpIrl::default().fit(&problem).unwrap();
        let loss = policy_loss(&mdp, &reward, &solution.policy, &SolverConfig::default()).unwrap();
        assert!(loss < 0.05, "policy loss {loss}");
        assert!(solution.weights.unwrap().iter().all(|w| w.abs() <= 1.0 + 1e-6));
    }

    #[test]
    fn bad_settings_are_rejected() {
        let (mdp, _, expert) = world();
        let bad = LpIrlConfig { r_max: 0.0, ..LpIrlConfig::default() };
        assert!(matches!(lp_irl(&mdp, &expert, &bad), Err(TabularError::InvalidConfig(_))));
        let short = Policy::Deterministic(vec![0; 3]);
        assert!(matches!(lp_irl(&mdp, &short, &LpIrlConfig::default()), Err(TabularError::Length { .. })));
    }
}
