//! Planning on a known MDP and reward: value iteration, policy iteration,
//! exact policy evaluation, soft value iteration (discounted and finite
//! horizon), state visitation and feature expectations.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::error::TabularError;
use super::features::FeatureMap;
use super::mdp::Mdp;
use super::policy::{Policy, QValues};

/// Stopping rule of the iterative solvers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolverConfig {
    /// Stop when no value changes by more than this in one sweep.
    pub tolerance: f64,
    /// Give up (with [`TabularError::NotConverged`]) after this many sweeps.
    pub max_iterations: usize,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self { tolerance: 1e-10, max_iterations: 100_000 }
    }
}

impl SolverConfig {
    fn validate(&self) -> Result<(), TabularError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(TabularError::InvalidConfig(format!("tolerance must be positive, got {}", self.tolerance)));
        }
        if self.max_iterations == 0 {
            return Err(TabularError::InvalidConfig("max_iterations must be at least 1".into()));
        }
        Ok(())
    }
}

/// Values, action values and the greedy policy of a solved MDP.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueSolution {
    /// `V(s)`.
    pub values: Vec<f64>,
    /// `Q(s, a) = R(s) + gamma E[V(s')]`.
    pub q: QValues,
    /// The greedy (optimal) policy.
    pub policy: Policy,
    /// Sweeps (value iteration) or improvement steps (policy iteration).
    pub iterations: usize,
}

/// `Q(s, a) = R(s) + gamma sum_s' P(s'|s,a) V(s')` (just `R(s)` at a
/// terminal state).
fn backup_q(mdp: &Mdp, reward: &[f64], v: &[f64], q: &mut QValues) {
    for (s, &r) in reward.iter().enumerate() {
        for a in 0..mdp.n_actions() {
            q.row_mut(s)[a] = r + mdp.gamma() * mdp.expected(s, a, v);
        }
    }
}

/// Iterates `V(s) = value(s, Q(s, .))` with `Q` from [`backup_q`] to the
/// tolerance; returns `V`, the `Q` of the final `V` and the sweeps.
fn bellman_fixed_point(
    mdp: &Mdp,
    reward: &[f64],
    config: &SolverConfig,
    what: &'static str,
    value: impl Fn(usize, &[f64]) -> f64,
) -> Result<(Vec<f64>, QValues, usize), TabularError> {
    config.validate()?;
    mdp.check_reward(reward)?;
    let mut v = vec![0.0; mdp.n_states()];
    let mut q = QValues::zeros(mdp.n_states(), mdp.n_actions());
    let mut change = f64::INFINITY;
    for iteration in 1..=config.max_iterations {
        backup_q(mdp, reward, &v, &mut q);
        change = 0.0;
        for (s, old) in v.iter_mut().enumerate() {
            let new = value(s, q.row(s));
            change = change.max((new - *old).abs());
            *old = new;
        }
        if !change.is_finite() {
            return Err(TabularError::NonFinite(what));
        }
        if change <= config.tolerance {
            backup_q(mdp, reward, &v, &mut q);
            return Ok((v, q, iteration));
        }
    }
    Err(TabularError::NotConverged { what, iterations: config.max_iterations, change })
}

/// Value iteration: `V(s) = max_a Q(s, a)`, `V = R` at terminal states.
pub fn value_iteration(mdp: &Mdp, reward: &[f64], config: &SolverConfig) -> Result<ValueSolution, TabularError> {
    let (values, q, iterations) = bellman_fixed_point(mdp, reward, config, "value iteration", |_, q| {
        q.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    })?;
    let policy = Policy::greedy(&q);
    Ok(ValueSolution { values, q, policy, iterations })
}

/// Exact values of a policy: solves `(I - gamma P_pi) V = R`.
pub fn policy_evaluation(mdp: &Mdp, reward: &[f64], policy: &Policy) -> Result<Vec<f64>, TabularError> {
    mdp.check_reward(reward)?;
    policy.check(mdp)?;
    let n = mdp.n_states();
    let mut a = DMatrix::<f64>::identity(n, n);
    for s in 0..n {
        for act in 0..mdp.n_actions() {
            let p = policy.prob(s, act);
            if p == 0.0 {
                continue;
            }
            for t in mdp.outcomes(s, act) {
                a[(s, t.next)] -= mdp.gamma() * p * t.prob;
            }
        }
    }
    let v = a.lu().solve(&DVector::from_column_slice(reward)).ok_or(TabularError::Singular("policy evaluation"))?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(TabularError::Singular("policy evaluation"));
    }
    Ok(v.iter().copied().collect())
}

/// Policy iteration: exact evaluation, greedy improvement, until the
/// policy is stable. An action is replaced only if another one is better
/// by more than `improvement` (rounding must not make it cycle).
pub fn policy_iteration(
    mdp: &Mdp,
    reward: &[f64],
    max_iterations: usize,
    improvement: f64,
) -> Result<ValueSolution, TabularError> {
    let mut actions = vec![0usize; mdp.n_states()];
    let mut q = QValues::zeros(mdp.n_states(), mdp.n_actions());
    for iteration in 1..=max_iterations {
        let policy = Policy::Deterministic(actions.clone());
        let v = policy_evaluation(mdp, reward, &policy)?;
        backup_q(mdp, reward, &v, &mut q);
        let mut stable = true;
        for (s, current) in actions.iter_mut().enumerate() {
            let best = super::policy::argmax(q.row(s));
            if q.get(s, best) > q.get(s, *current) + improvement {
                *current = best;
                stable = false;
            }
        }
        if stable {
            return Ok(ValueSolution { values: v, q, policy, iterations: iteration });
        }
    }
    Err(TabularError::NotConverged { what: "policy iteration", iterations: max_iterations, change: f64::NAN })
}

/// The soft value of a terminal state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalSoftValue {
    /// `V(s) = R(s)`: the episode ends and no action (no entropy) follows.
    Reward,
    /// Ziebart (2010), Algorithm 9.1: stopping is one more option worth
    /// 0 beside the actions, `V(s) = T log(1 + sum_a exp(Q(s,a) / T))`.
    /// This is the model of maximum-causal-entropy IRL and of the peer
    /// package irl-maxent.
    StopOrAct,
}

/// Settings of soft value iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SoftConfig {
    /// Temperature T (1 = maximum causal entropy).
    pub temperature: f64,
    /// Value of terminal states.
    pub terminal: TerminalSoftValue,
    /// Stopping rule.
    pub solver: SolverConfig,
}

impl Default for SoftConfig {
    fn default() -> Self {
        Self { temperature: 1.0, terminal: TerminalSoftValue::Reward, solver: SolverConfig::default() }
    }
}

/// Soft values, soft action values and the soft-max policy.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftSolution {
    /// `V(s)`.
    pub values: Vec<f64>,
    /// `Q(s, a)`.
    pub q: QValues,
    /// `pi(a|s) = exp((Q(s,a) - V(s)) / T)` (normalised, so that at a
    /// terminal state of [`TerminalSoftValue::StopOrAct`] it excludes
    /// stopping; those rows never act anyway).
    pub policy: Policy,
    /// Sweeps run.
    pub iterations: usize,
}

/// `T log sum_i exp(x_i / T)`, shifted by the maximum for stability.
pub fn log_sum_exp(x: impl IntoIterator<Item = f64> + Clone, temperature: f64) -> f64 {
    let max = x.clone().into_iter().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    let sum: f64 = x.into_iter().map(|v| ((v - max) / temperature).exp()).sum();
    max + temperature * sum.ln()
}

impl SoftConfig {
    fn validate(&self) -> Result<(), TabularError> {
        self.solver.validate()?;
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return Err(TabularError::InvalidConfig(format!("temperature must be positive, got {}", self.temperature)));
        }
        Ok(())
    }

    /// Soft value of state `s` from its action values.
    fn value(&self, mdp: &Mdp, reward: &[f64], s: usize, q: &[f64]) -> f64 {
        if !mdp.is_terminal(s) {
            return log_sum_exp(q.iter().copied(), self.temperature);
        }
        match self.terminal {
            TerminalSoftValue::Reward => reward[s],
            TerminalSoftValue::StopOrAct => log_sum_exp(q.iter().copied().chain([0.0]), self.temperature),
        }
    }

    /// The soft-max policy of `q`.
    fn policy(&self, q: &QValues) -> Policy {
        let n_actions = q.n_actions();
        let mut probs = Vec::with_capacity(q.n_states() * n_actions);
        for s in 0..q.n_states() {
            let v = log_sum_exp(q.row(s).iter().copied(), self.temperature);
            probs.extend(q.row(s).iter().map(|&x| ((x - v) / self.temperature).exp()));
        }
        Policy::Stochastic { n_actions, probs }
    }
}

/// Discounted soft value iteration: `Q(s,a) = R(s) + gamma E[V(s')]`,
/// `V(s) = T log sum_a exp(Q(s,a) / T)`.
pub fn soft_value_iteration(mdp: &Mdp, reward: &[f64], config: &SoftConfig) -> Result<SoftSolution, TabularError> {
    config.validate()?;
    let (values, q, iterations) = bellman_fixed_point(mdp, reward, &config.solver, "soft value iteration", |s, q| {
        config.value(mdp, reward, s, q)
    })?;
    let policy = config.policy(&q);
    Ok(SoftSolution { values, q, policy, iterations })
}

/// Finite-horizon soft value iteration: time-indexed soft policies.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteSoftSolution {
    /// `V_t` for `t = 0..=horizon`; `V_horizon = R` (the last state's reward
    /// is paid, no action follows).
    pub values: Vec<Vec<f64>>,
    /// `pi_t` for `t = 0..horizon`.
    pub policies: Vec<Policy>,
}

/// Soft value iteration over `horizon` actions (the discount of the MDP
/// still applies; use gamma = 1 for the undiscounted finite-horizon
/// model). `config.solver` is unused: the recursion runs exactly
/// `horizon` steps.
pub fn soft_value_iteration_finite(
    mdp: &Mdp,
    reward: &[f64],
    horizon: usize,
    config: &SoftConfig,
) -> Result<FiniteSoftSolution, TabularError> {
    config.validate()?;
    mdp.check_reward(reward)?;
    let mut values = vec![reward.to_vec()];
    let mut policies = Vec::with_capacity(horizon);
    let mut q = QValues::zeros(mdp.n_states(), mdp.n_actions());
    for _ in 0..horizon {
        let next = values.last().map_or(&[][..], Vec::as_slice);
        backup_q(mdp, reward, next, &mut q);
        let v: Vec<f64> = (0..mdp.n_states()).map(|s| config.value(mdp, reward, s, q.row(s))).collect();
        if v.iter().any(|x| !x.is_finite()) {
            return Err(TabularError::NonFinite("finite-horizon soft value iteration"));
        }
        policies.push(config.policy(&q));
        values.push(v);
    }
    values.reverse();
    policies.reverse();
    Ok(FiniteSoftSolution { values, policies })
}

/// One step of the state distribution under a policy: `out(s') = sum_s
/// d(s) sum_a pi(a|s) P(s'|s,a)`. Mass at terminal states leaves.
pub fn propagate(mdp: &Mdp, policy: &Policy, d: &[f64], out: &mut [f64]) {
    out.iter_mut().for_each(|x| *x = 0.0);
    for (s, &mass) in d.iter().enumerate() {
        if mass == 0.0 {
            continue;
        }
        for a in 0..mdp.n_actions() {
            let p = mass * policy.prob(s, a);
            if p == 0.0 {
                continue;
            }
            for t in mdp.outcomes(s, a) {
                out[t.next] += p * t.prob;
            }
        }
    }
}

/// Expected (discounted) state visitation counts from `start`:
/// `d = start + discount P_pi^T d`, iterated to the tolerance. With
/// discount 1 it converges only if every path ends in a terminal state.
pub fn state_visitation(
    mdp: &Mdp,
    policy: &Policy,
    start: &[f64],
    discount: f64,
    config: &SolverConfig,
) -> Result<Vec<f64>, TabularError> {
    config.validate()?;
    policy.check(mdp)?;
    super::error::check_len("start distribution", mdp.n_states(), start.len())?;
    let mut d = vec![0.0; mdp.n_states()];
    let mut flow = vec![0.0; mdp.n_states()];
    let mut change = f64::INFINITY;
    for _ in 0..config.max_iterations {
        propagate(mdp, policy, &d, &mut flow);
        change = 0.0;
        for ((x, &f), &p0) in d.iter_mut().zip(&flow).zip(start) {
            let new = p0 + discount * f;
            change = change.max((new - *x).abs());
            *x = new;
        }
        if !change.is_finite() {
            return Err(TabularError::NonFinite("state visitation"));
        }
        if change <= config.tolerance {
            return Ok(d);
        }
    }
    Err(TabularError::NotConverged { what: "state visitation", iterations: config.max_iterations, change })
}

/// Visitation counts of time-indexed policies over `policies.len()` steps:
/// `sum_{t=0..=H} D_t` with `D_0 = start`.
pub fn finite_visitation(mdp: &Mdp, policies: &[Policy], start: &[f64]) -> Vec<f64> {
    let mut d = start.to_vec();
    let mut total = d.clone();
    let mut next = vec![0.0; d.len()];
    for policy in policies {
        propagate(mdp, policy, &d, &mut next);
        std::mem::swap(&mut d, &mut next);
        for (t, x) in total.iter_mut().zip(&d) {
            *t += x;
        }
    }
    total
}

/// Discounted feature expectations `mu(pi) = E[sum_t gamma^t phi(s_t)]`
/// from the MDP's start distribution.
pub fn feature_expectations(
    mdp: &Mdp,
    policy: &Policy,
    features: &FeatureMap,
    config: &SolverConfig,
) -> Result<Vec<f64>, TabularError> {
    features.check_states(mdp.n_states())?;
    let d = state_visitation(mdp, policy, mdp.start(), mdp.gamma(), config)?;
    features.expectation(&d)
}

/// `sum_s start(s) V(s)`: the expected return from the start distribution.
pub fn expected_return(mdp: &Mdp, values: &[f64]) -> f64 {
    mdp.start().iter().zip(values).map(|(p, v)| p * v).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::mdp::Transition;

    /// A chain 0 -> 1 -> 2 (terminal, reward 1); action 0 moves right,
    /// action 1 stays. Optimal: V(2) = 1, V(1) = gamma, V(0) = gamma^2.
    fn chain(gamma: f64) -> Mdp {
        let right = |n| vec![Transition { next: n, prob: 1.0 }];
        Mdp::new(
            vec![vec![right(1), right(0)], vec![right(2), right(1)], vec![vec![], vec![]]],
            vec![false, false, true],
            vec![1.0, 0.0, 0.0],
            gamma,
        )
        .unwrap()
    }

    #[test]
    fn value_and_policy_iteration_solve_the_chain_by_hand() {
        let mdp = chain(0.9);
        let r = [0.0, 0.0, 1.0];
        let vi = value_iteration(&mdp, &r, &SolverConfig::default()).unwrap();
        for (v, e) in vi.values.iter().zip([0.81, 0.9, 1.0]) {
            assert!((v - e).abs() < 1e-9, "{v} vs {e}");
        }
        assert_eq!(vi.policy.best_action(0), 0);
        let pi = policy_iteration(&mdp, &r, 100, 1e-12).unwrap();
        assert_eq!(pi.policy, vi.policy);
        let eval = policy_evaluation(&mdp, &r, &Policy::Deterministic(vec![1, 1, 0])).unwrap();
        assert!(eval[0].abs() < 1e-12 && (eval[2] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn soft_value_iteration_matches_the_closed_form_on_the_chain() {
        // V(2) = 1; V(1) = log(e^{0.9} + e^{V(1) 0.9}) has no closed form,
        // so use gamma = 0: V(s) = log(2 e^{R(s)}) = R(s) + ln 2.
        let mdp = chain(0.0);
        let r = [0.5, -0.5, 1.0];
        let soft = soft_value_iteration(&mdp, &r, &SoftConfig::default()).unwrap();
        assert!((soft.values[0] - (0.5 + 2f64.ln())).abs() < 1e-12);
        assert!((soft.values[2] - 1.0).abs() < 1e-12);
        let stop = SoftConfig { terminal: TerminalSoftValue::StopOrAct, ..SoftConfig::default() };
        let soft = soft_value_iteration(&mdp, &r, &stop).unwrap();
        assert!((soft.values[2] - (1.0 + 2.0 * 1f64.exp()).ln()).abs() < 1e-12);
        // gamma = 0.5, state 1: V1 = log(e^{-0.5 + 0.5 V2} + e^{-0.5 + 0.5 V1}).
        let mdp = chain(0.5);
        let soft = soft_value_iteration(&mdp, &r, &SoftConfig::default()).unwrap();
        let v1 = soft.values[1];
        let rhs = ((-0.5 + 0.5f64).exp() + (-0.5 + 0.5 * v1).exp()).ln();
        assert!((v1 - rhs).abs() < 1e-9);
    }

    #[test]
    fn finite_horizon_soft_values_count_the_paths() {
        // Horizon 1 from state 1: Q(1, right) = R1 + R2, Q(1, stay) = 2 R1.
        let mdp = chain(1.0);
        let r = [0.0, 0.3, 1.0];
        let sol = soft_value_iteration_finite(&mdp, &r, 1, &SoftConfig::default()).unwrap();
        let expected = ((0.3f64 + 1.0).exp() + 0.6f64.exp()).ln();
        assert!((sol.values[0][1] - expected).abs() < 1e-12);
        assert_eq!(sol.values[1], r.to_vec());
        let counts = finite_visitation(&mdp, &sol.policies, &[0.0, 1.0, 0.0]);
        assert!((counts.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn visitation_counts_and_feature_expectations_follow_the_policy() {
        let mdp = chain(0.5);
        let go = Policy::Deterministic(vec![0, 0, 0]);
        let d = state_visitation(&mdp, &go, mdp.start(), 1.0, &SolverConfig::default()).unwrap();
        assert_eq!(d, vec![1.0, 1.0, 1.0]);
        let mu = feature_expectations(&mdp, &go, &FeatureMap::one_hot(3), &SolverConfig::default()).unwrap();
        assert_eq!(mu, vec![1.0, 0.5, 0.25]);
        let stay = Policy::Deterministic(vec![1, 1, 0]);
        let err =
            state_visitation(&mdp, &stay, mdp.start(), 1.0, &SolverConfig { tolerance: 1e-9, max_iterations: 50 });
        assert!(matches!(err, Err(TabularError::NotConverged { .. })));
    }
}
