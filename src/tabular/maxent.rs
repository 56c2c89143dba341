//! Maximum-entropy IRL (Ziebart et al. 2008, Algorithm 1): the backward
//! pass computes partition functions over paths of a fixed horizon that
//! end in a terminal state, the forward pass the expected state
//! visitation frequencies. No path is enumerated.
//!
//! In the backward pass a terminal state is absorbing (every action stays
//! and pays its reward again), so paths that reach the goal early wait
//! there; the forward pass counts a terminal state once and stops. This
//! is the formulation of the peer package irl-maxent, which the
//! cross-check test compares against.

use serde::{Deserialize, Serialize};

use super::demos;
use super::error::TabularError;
use super::gradient::{ascend, GradientConfig, VisitationModel};
use super::irl::{IrlProblem, IrlSolution, IrlSolver};
use super::mdp::Mdp;
use super::policy::Policy;
use super::solve::{log_sum_exp, state_visitation, SolverConfig};

/// Settings of maximum-entropy IRL.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct MaxEntConfig {
    /// The gradient ascent.
    pub gradient: GradientConfig,
    /// Backward-pass steps; `None` takes twice the number of states (as
    /// irl-maxent does: enough to reach any state from any other and back).
    pub horizon: Option<usize>,
    /// Stopping rule of the forward pass.
    pub visitation: SolverConfig,
}

/// Maximum-entropy IRL.
#[derive(Debug, Clone, Default)]
pub struct MaxEnt {
    /// Settings.
    pub config: MaxEntConfig,
}

/// The local action probabilities of the backward pass, computed in log
/// space: `log Z(s,a) = R(s) + log sum_s' P(s'|s,a) Z(s')`,
/// `Z(s) = sum_a Z(s,a)`, starting from `Z = 1[s terminal]`. A state from
/// which no terminal state is reachable within the horizon gets the
/// uniform policy.
pub fn local_action_probabilities(mdp: &Mdp, reward: &[f64], horizon: usize) -> Result<Policy, TabularError> {
    mdp.check_reward(reward)?;
    let n = mdp.n_states();
    let k = mdp.n_actions();
    let mut log_z: Vec<f64> = (0..n).map(|s| if mdp.is_terminal(s) { 0.0 } else { f64::NEG_INFINITY }).collect();
    let mut log_za = vec![f64::NEG_INFINITY; n * k];
    for _ in 0..horizon {
        for s in 0..n {
            for a in 0..k {
                let next = if mdp.is_terminal(s) {
                    log_z[s]
                } else {
                    log_sum_exp(mdp.outcomes(s, a).iter().map(|t| t.prob.ln() + log_z[t.next]), 1.0)
                };
                log_za[s * k + a] = reward[s] + next;
            }
        }
        for (s, z) in log_z.iter_mut().enumerate() {
            *z = log_sum_exp(log_za[s * k..(s + 1) * k].iter().copied(), 1.0);
        }
    }
    let mut probs = Vec::with_capacity(n * k);
    for (s, &z) in log_z.iter().enumerate() {
        if z == f64::NEG_INFINITY {
            probs.extend(std::iter::repeat_n(1.0 / k as f64, k));
        } else if z.is_finite() {
            probs.extend(log_za[s * k..(s + 1) * k].iter().map(|&za| (za - z).exp()));
        } else {
            return Err(TabularError::NonFinite("maximum-entropy partition function"));
        }
    }
    Ok(Policy::Stochastic { n_actions: k, probs })
}

struct Model<'a> {
    mdp: &'a Mdp,
    start: Vec<f64>,
    horizon: usize,
    visitation: SolverConfig,
}

impl VisitationModel for Model<'_> {
    fn policy_and_counts(&self, reward: &[f64]) -> Result<(Policy, Vec<f64>), TabularError> {
        let policy = local_action_probabilities(self.mdp, reward, self.horizon)?;
        let counts = state_visitation(self.mdp, &policy, &self.start, 1.0, &self.visitation)?;
        Ok((policy, counts))
    }
}

impl IrlSolver for MaxEnt {
    fn name(&self) -> &'static str {
        "maxent"
    }

    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError> {
        let n = problem.mdp.n_states();
        if !problem.mdp.terminal().iter().any(|&t| t) {
            return Err(TabularError::InvalidMdp(
                "maximum-entropy IRL needs a terminal state: its paths end there".into(),
            ));
        }
        let model = Model {
            mdp: problem.mdp,
            start: demos::start_distribution(problem.demos, n),
            horizon: self.config.horizon.unwrap_or(2 * n),
            visitation: self.config.visitation,
        };
        let target = demos::visitation(problem.demos, n, 1.0);
        ascend(problem, &self.config.gradient, &target, &model)
    }
}
