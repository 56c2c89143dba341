//! Maximum-causal-entropy IRL (Ziebart 2010): the model's policy is the
//! soft-max policy of soft value iteration, either discounted (the MDP's
//! gamma, with the stop-or-act terminal value of Algorithm 9.1) or over a
//! finite horizon; its expected visitation counts are matched to the
//! demonstrations' by gradient ascent.

use serde::{Deserialize, Serialize};

use super::demos;
use super::error::TabularError;
use super::gradient::{ascend, GradientConfig, VisitationModel};
use super::irl::{IrlProblem, IrlSolution, IrlSolver};
use super::mdp::Mdp;
use super::policy::Policy;
use super::solve::{
    finite_visitation, soft_value_iteration, soft_value_iteration_finite, state_visitation, SoftConfig, SolverConfig,
    TerminalSoftValue,
};

/// Which soft Bellman recursion defines the policy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MceHorizon {
    /// Infinite horizon discounted by the MDP's gamma; counts are
    /// undiscounted visits until a terminal state (as in irl-maxent).
    Discounted,
    /// Time-indexed policies over this many steps; `None` takes the
    /// longest demonstration. Undiscounted, and a terminal state is worth
    /// its reward ([`TerminalSoftValue::Reward`]) whatever `soft.terminal`
    /// says: then the ascent follows the exact gradient of the dual
    /// `theta . f_demo - E_p0[V_0]` (Ziebart 2010), which is the
    /// demonstrations' causal log-likelihood in expectation over the
    /// dynamics.
    Finite(Option<usize>),
}

/// Settings of maximum-causal-entropy IRL.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MceConfig {
    /// The gradient ascent.
    pub gradient: GradientConfig,
    /// Discounted or finite horizon.
    pub horizon: MceHorizon,
    /// Soft value iteration (temperature, terminal value, tolerance).
    pub soft: SoftConfig,
    /// Stopping rule of the forward pass (discounted model).
    pub visitation: SolverConfig,
}

impl Default for MceConfig {
    fn default() -> Self {
        Self {
            gradient: GradientConfig::default(),
            horizon: MceHorizon::Discounted,
            soft: SoftConfig { terminal: TerminalSoftValue::StopOrAct, ..SoftConfig::default() },
            visitation: SolverConfig::default(),
        }
    }
}

/// Maximum-causal-entropy IRL.
#[derive(Debug, Clone, Default)]
pub struct MaxCausalEnt {
    /// Settings.
    pub config: MceConfig,
}

struct Model<'a> {
    /// The MDP (undiscounted for the finite horizon).
    mdp: &'a Mdp,
    start: Vec<f64>,
    horizon: Option<usize>,
    config: MceConfig,
}

impl VisitationModel for Model<'_> {
    fn policy_and_counts(&self, reward: &[f64]) -> Result<(Policy, Vec<f64>), TabularError> {
        match self.horizon {
            None => {
                let policy = soft_value_iteration(self.mdp, reward, &self.config.soft)?.policy;
                let counts = state_visitation(self.mdp, &policy, &self.start, 1.0, &self.config.visitation)?;
                Ok((policy, counts))
            }
            Some(h) => {
                let soft = SoftConfig { terminal: TerminalSoftValue::Reward, ..self.config.soft };
                let mut sol = soft_value_iteration_finite(self.mdp, reward, h, &soft)?;
                let counts = finite_visitation(self.mdp, &sol.policies, &self.start);
                // The first step's policy stands for the whole run.
                let first = if sol.policies.is_empty() {
                    Policy::uniform(self.mdp.n_states(), self.mdp.n_actions())
                } else {
                    sol.policies.swap_remove(0)
                };
                Ok((first, counts))
            }
        }
    }
}

impl IrlSolver for MaxCausalEnt {
    fn name(&self) -> &'static str {
        match self.config.horizon {
            MceHorizon::Discounted => "mce-discounted",
            MceHorizon::Finite(_) => "mce-finite",
        }
    }

    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError> {
        let n = problem.mdp.n_states();
        let horizon = match self.config.horizon {
            MceHorizon::Discounted => None,
            MceHorizon::Finite(h) => {
                Some(h.unwrap_or_else(|| problem.demos.iter().map(|d| d.actions.len()).max().unwrap_or(0)))
            }
        };
        let undiscounted;
        let mdp = if horizon.is_some() {
            undiscounted = problem.mdp.clone().with_gamma(1.0)?;
            &undiscounted
        } else {
            problem.mdp
        };
        let model = Model { mdp, start: demos::start_distribution(problem.demos, n), horizon, config: self.config };
        let target = demos::visitation(problem.demos, n, 1.0);
        ascend(problem, &self.config.gradient, &target, &model)
    }
}
