//! The role "IRL algorithm": a problem (MDP without reward, features,
//! demonstrations) in, a reward, its policy and convergence curves out.

use serde::{Deserialize, Serialize};

use super::demos::{self, Demo};
use super::error::TabularError;
use super::features::FeatureMap;
use super::mdp::Mdp;
use super::policy::Policy;

/// What an IRL algorithm gets to see.
#[derive(Debug, Clone, Copy)]
pub struct IrlProblem<'a> {
    /// The MDP (its reward is not part of it).
    pub mdp: &'a Mdp,
    /// Reward features.
    pub features: &'a FeatureMap,
    /// Expert demonstrations.
    pub demos: &'a [Demo],
}

impl<'a> IrlProblem<'a> {
    /// Checks that features and demonstrations fit the MDP.
    pub fn new(mdp: &'a Mdp, features: &'a FeatureMap, demos: &'a [Demo]) -> Result<Self, TabularError> {
        features.check_states(mdp.n_states())?;
        demos::check(mdp, demos)?;
        Ok(Self { mdp, features, demos })
    }
}

/// One named convergence curve: `values[i]` after iteration `i + 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// What is measured (e.g. "gradient max-norm").
    pub name: String,
    /// One value per iteration.
    pub values: Vec<f64>,
}

/// What an IRL algorithm returns.
#[derive(Debug, Clone, PartialEq)]
pub struct IrlSolution {
    /// Recovered reward per state.
    pub reward: Vec<f64>,
    /// Feature weights behind it, if the algorithm has them.
    pub weights: Option<Vec<f64>>,
    /// The algorithm's policy for that reward (its own model: soft-max for
    /// the entropy methods, greedy otherwise).
    pub policy: Policy,
    /// Convergence curves.
    pub curves: Vec<Curve>,
}

/// An inverse RL algorithm on a finite MDP.
pub trait IrlSolver {
    /// Short name for reports and file names.
    fn name(&self) -> &'static str;

    /// Recovers a reward from the problem's demonstrations.
    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError>;
}
