//! One IRL experiment on a grid world: an optimal expert, its
//! demonstrations, a solver, and the recovered reward scored against the
//! truth.

use serde::{Deserialize, Serialize};

use super::demos::{self, DemoConfig};
use super::error::TabularError;
use super::features::FeatureMap;
use super::grid::{Cell, GridWorld};
use super::irl::{IrlProblem, IrlSolution, IrlSolver};
use super::metrics::{policy_loss, reward_loss};
use super::policy::argmax;
use super::solve::{value_iteration, SolverConfig};

/// The outcome of one experiment run.
#[derive(Debug, Clone)]
pub struct ExperimentRun {
    /// What distinguishes this run (e.g. "goal reward 10").
    pub label: String,
    /// The solver's name.
    pub solver: String,
    /// The grid (its rewards are the truth).
    pub grid: GridWorld,
    /// The true reward per state.
    pub true_reward: Vec<f64>,
    /// The solver's output.
    pub solution: IrlSolution,
    /// Demonstrations used.
    pub demos: usize,
    /// Optimal return minus the return, under the true reward, of the
    /// policy that is optimal for the recovered reward.
    pub policy_loss: f64,
    /// [`reward_loss`] of the recovered reward.
    pub reward_loss: f64,
}

/// A cell and the reward there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The cell.
    pub cell: Cell,
    /// Its reward.
    pub reward: f64,
}

impl ExperimentRun {
    /// The cell of the largest true reward.
    pub fn true_peak(&self) -> Peak {
        peak(&self.grid, &self.true_reward)
    }

    /// The cell of the largest recovered reward.
    pub fn recovered_peak(&self) -> Peak {
        peak(&self.grid, &self.solution.reward)
    }
}

fn peak(grid: &GridWorld, reward: &[f64]) -> Peak {
    let s = argmax(reward);
    Peak { cell: grid.cell(s), reward: reward[s] }
}

/// Runs `solver` on demonstrations of the grid's value-iteration expert
/// and scores the result.
pub fn run(
    label: impl Into<String>,
    grid: &GridWorld,
    features: &FeatureMap,
    demo_config: &DemoConfig,
    solver: &dyn IrlSolver,
    planner: &SolverConfig,
) -> Result<ExperimentRun, TabularError> {
    let mdp = grid.mdp()?;
    let true_reward = grid.reward();
    let expert = value_iteration(&mdp, &true_reward, planner)?.policy;
    let demos = demos::generate(&mdp, &expert, demo_config)?;
    let problem = IrlProblem::new(&mdp, features, &demos)?;
    let solution = solver.fit(&problem)?;
    let learned = value_iteration(&mdp, &solution.reward, planner)?.policy;
    Ok(ExperimentRun {
        label: label.into(),
        solver: solver.name().into(),
        grid: grid.clone(),
        policy_loss: policy_loss(&mdp, &true_reward, &learned, planner)?,
        reward_loss: reward_loss(&true_reward, &solution.reward)?,
        true_reward,
        solution,
        demos: demos.len(),
    })
}
