//! The paper experiments of LP-IRL, apprenticeship learning, Bayesian IRL
//! and learned-model apprenticeship learning, each building a
//! [`Report`](super::report::Report) for `pedirl grid`.
//!
//! [`lp_lambda`] shows the effect of LP-IRL's L1 weight, [`max_margin`]
//! the margin of max-margin apprenticeship per iteration, [`projection`]
//! the projection method on a 32x32 macro-cell world over seeds,
//! [`birl_vs_al`] Bayesian IRL against apprenticeship learning on chaotic
//! and nice 4x4 worlds, [`learned`] the learned-model loop against the
//! number of expert trials.

pub mod birl_vs_al;
pub mod learned;
pub mod lp_lambda;
pub mod max_margin;
pub mod projection;

use std::fmt::Write as _;

use serde::Serialize;

use super::error::TabularError;
use super::experiment::ExperimentRun;
use super::grid::{Cell, GridWorld, SlipModel};
use super::irl::IrlSolution;
use super::mdp::Mdp;
use super::metrics::{policy_loss, reward_loss};
use super::solve::{value_iteration, SolverConfig};

/// Mean, standard deviation (population), minimum and maximum of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Standard deviation (divided by n).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (all NaN for an empty sample).
    pub fn of(values: &[f64]) -> Self {
        let Some(mean) = crate::analysis::metrics::mean(values) else {
            return Self { mean: f64::NAN, std: f64::NAN, min: f64::NAN, max: f64::NAN };
        };
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self { mean, std: var.sqrt(), min, max }
    }
}

/// A markdown table.
pub(crate) fn markdown_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut md = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    for row in rows {
        let _ = writeln!(md, "| {} |", row.join(" | "));
    }
    md
}

/// A `width x height` grid with a terminal goal of reward 1 in the top
/// right corner.
pub(crate) fn corner_goal(width: usize, height: usize, success: f64, slip: SlipModel, gamma: f64) -> GridWorld {
    let goal = Cell { x: width - 1, y: height - 1 };
    GridWorld {
        width,
        height,
        success,
        slip,
        terminal: vec![goal],
        rewards: vec![(goal, 1.0)],
        gamma,
        ..GridWorld::default()
    }
}

/// Scores a solution against the grid's true reward, as
/// [`super::experiment::run`] does for solvers fitted to demonstrations.
pub(crate) fn scored_run(
    label: String,
    solver: &str,
    grid: &GridWorld,
    mdp: &Mdp,
    solution: IrlSolution,
    demos: usize,
    planner: &SolverConfig,
) -> Result<ExperimentRun, TabularError> {
    let true_reward = grid.reward();
    let learned = value_iteration(mdp, &solution.reward, planner)?.policy;
    Ok(ExperimentRun {
        label,
        solver: solver.into(),
        grid: grid.clone(),
        policy_loss: policy_loss(mdp, &true_reward, &learned, planner)?,
        reward_loss: reward_loss(&true_reward, &solution.reward)?,
        true_reward,
        solution,
        demos,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_a_small_sample() {
        let s = Spread::of(&[1.0, 3.0]);
        assert_eq!((s.mean, s.std, s.min, s.max), (2.0, 1.0, 1.0, 3.0));
        assert!(Spread::of(&[]).mean.is_nan());
        let t = markdown_table(&["a", "b"], &[vec!["1".into(), "2".into()]]);
        assert_eq!(t, "| a | b |\n|---|---|\n| 1 | 2 |\n");
    }
}
