//! Max-margin apprenticeship learning on a 5x5 grid with 30% random
//! moves and one goal in the top right corner: the margin per iteration
//! until it falls below epsilon, with the projection method beside it.

use serde::Serialize;

use crate::tabular::apprenticeship::{
    apprenticeship, ApprenticeshipConfig, ApprenticeshipMethod, ApprenticeshipResult,
};
use crate::tabular::error::TabularError;
use crate::tabular::experiment::ExperimentRun;
use crate::tabular::features::dot;
use crate::tabular::features::FeatureMap;
use crate::tabular::grid::{GridWorld, SlipModel};
use crate::tabular::irl::{Curve, IrlSolution};
use crate::tabular::mdp::Mdp;
use crate::tabular::report::{Report, Section};
use crate::tabular::solve::{expected_return, feature_expectations, state_visitation, value_iteration};

use super::{corner_goal, markdown_table, scored_run};

/// Which reward features the apprentice gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureChoice {
    /// One indicator per state.
    OneHot,
    /// One indicator per `k x k` macro-cell.
    MacroCells(usize),
}

impl FeatureChoice {
    /// The feature map on `grid`.
    pub fn build(self, grid: &GridWorld) -> Result<FeatureMap, TabularError> {
        match self {
            FeatureChoice::OneHot => Ok(FeatureMap::one_hot(grid.n_states())),
            FeatureChoice::MacroCells(k) => FeatureMap::macro_cells(grid, k),
        }
    }
}

/// Settings of the max-margin experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxMarginStudy {
    /// The world.
    pub grid: GridWorld,
    /// Reward features.
    pub features: FeatureChoice,
    /// Apprenticeship settings (the method is set per run).
    pub apprenticeship: ApprenticeshipConfig,
}

impl Default for MaxMarginStudy {
    fn default() -> Self {
        Self {
            grid: corner_goal(5, 5, 0.7, SlipModel::UniformRandom, 0.9),
            features: FeatureChoice::OneHot,
            apprenticeship: ApprenticeshipConfig {
                epsilon: 0.01,
                max_iterations: 100,
                ..ApprenticeshipConfig::default()
            },
        }
    }
}

/// One method's trajectory in summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodTrace {
    /// Method name.
    pub method: String,
    /// Margin (max-margin) or distance (projection) per iteration.
    pub margins: Vec<f64>,
    /// Iterations until the margin was at most epsilon (None if never).
    pub iterations_to_epsilon: Option<usize>,
    /// Mixture weights over the policies found.
    pub mixture: Vec<f64>,
    /// Policy loss of the mixture (weights times each policy's loss).
    pub mixture_policy_loss: f64,
    /// Policy loss of the last policy found.
    pub last_policy_loss: f64,
}

/// The scored run of an apprenticeship result (`demos` demonstrations
/// behind it) and its mixture's policy loss.
pub(crate) fn apprenticeship_run(
    label: String,
    grid: &GridWorld,
    mdp: &Mdp,
    features: &FeatureMap,
    result: &ApprenticeshipResult,
    demos: usize,
    config: &ApprenticeshipConfig,
) -> Result<(ExperimentRun, f64), TabularError> {
    let weights = result.last_weights().map_or_else(|| vec![0.0; features.n_features()], <[f64]>::to_vec);
    let solution = IrlSolution {
        reward: features.reward(&weights)?,
        weights: Some(weights),
        policy: result.last_policy().clone(),
        curves: vec![
            Curve { name: "margin".into(), values: result.iterations.iter().map(|i| i.margin).collect() },
            Curve {
                name: "mixture distance".into(),
                values: result.iterations.iter().map(|i| i.mixture_distance).collect(),
            },
        ],
    };
    let name = match config.method {
        ApprenticeshipMethod::MaxMargin => "max-margin",
        ApprenticeshipMethod::Projection => "projection",
    };
    let run = scored_run(label, name, grid, mdp, solution, demos, &config.planning)?;
    // Each policy's return from its discounted visitation counts (sparse,
    // unlike a dense solve per policy on large grids).
    let true_reward = grid.reward();
    let best = expected_return(mdp, &value_iteration(mdp, &true_reward, &config.planning)?.values);
    let mut mixture_loss = 0.0;
    for (policy, &weight) in result.policies.iter().zip(&result.mixture) {
        if weight > 0.0 {
            let visits = state_visitation(mdp, policy, mdp.start(), mdp.gamma(), &config.planning)?;
            mixture_loss += weight * (best - dot(&visits, &true_reward));
        }
    }
    Ok((run, mixture_loss))
}

impl MaxMarginStudy {
    /// Runs both methods.
    pub fn run(&self) -> Result<(Report, Vec<Section>), TabularError> {
        let mdp = self.grid.mdp()?;
        let features = self.features.build(&self.grid)?;
        let planner = &self.apprenticeship.planning;
        let expert = value_iteration(&mdp, &self.grid.reward(), planner)?.policy;
        let expert_mu = feature_expectations(&mdp, &expert, &features, planner)?;
        let mut runs = Vec::new();
        let mut traces = Vec::new();
        for method in [ApprenticeshipMethod::MaxMargin, ApprenticeshipMethod::Projection] {
            let config = ApprenticeshipConfig { method, ..self.apprenticeship.clone() };
            let result = apprenticeship(&mdp, &features, &expert_mu, &config)?;
            let (run, mixture_policy_loss) =
                apprenticeship_run(format!("{method:?}"), &self.grid, &mdp, &features, &result, 0, &config)?;
            let margins: Vec<f64> = result.iterations.iter().map(|i| i.margin).collect();
            traces.push(MethodTrace {
                method: run.solver.clone(),
                iterations_to_epsilon: margins.iter().position(|&m| m <= config.epsilon).map(|i| i + 1),
                margins,
                mixture: result.mixture.clone(),
                mixture_policy_loss,
                last_policy_loss: run.policy_loss,
            });
            runs.push(run);
        }
        let eps = self.apprenticeship.epsilon;
        let findings = traces
            .iter()
            .map(|t| match t.iterations_to_epsilon {
                Some(n) => format!(
                    "{}: margin {:.4} at iteration {n} (<= epsilon {eps}) after {:.4} at iteration 1; {} policies carry mixture weight; policy loss of the mixture {:.2e}, of the last policy {:.4}.",
                    t.method,
                    t.margins[n - 1],
                    t.margins[0],
                    t.mixture.iter().filter(|&&l| l > 1e-6).count(),
                    t.mixture_policy_loss,
                    t.last_policy_loss
                ),
                None => format!("{}: the margin stayed above epsilon {eps} for {} iterations.", t.method, t.margins.len()),
            })
            .collect();
        let longest = traces.iter().map(|t| t.margins.len()).max().unwrap_or(0);
        let rows: Vec<Vec<String>> = (0..longest)
            .map(|i| {
                let mut row = vec![format!("{}", i + 1)];
                row.extend(traces.iter().map(|t| t.margins.get(i).map_or(String::new(), |m| format!("{m:.4}"))));
                row
            })
            .collect();
        let mut header = vec!["iteration"];
        header.extend(traces.iter().map(|t| t.method.as_str()));
        let section = Section {
            title: "Margin per iteration".into(),
            markdown: markdown_table(&header, &rows),
            chart: None,
            data: serde_json::json!(traces),
        };
        let report = Report {
            name: "max-margin".into(),
            description: format!(
                "Apprenticeship learning (Abbeel and Ng 2004) on a {}x{} grid, {:.0}% random moves, terminal goal +1 in the top right, gamma {}, {:?} features, exact expert feature expectations; stop at margin <= {eps}.",
                self.grid.width, self.grid.height, 100.0 * (1.0 - self.grid.success), self.grid.gamma, self.features
            ),
            runs,
            findings,
        };
        Ok((report, vec![section]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_methods_reach_epsilon() {
        let (report, sections) = MaxMarginStudy::default().run().unwrap();
        assert_eq!(report.runs.len(), 2);
        let traces = sections[0].data.as_array().unwrap();
        for t in traces {
            assert!(!t["iterations_to_epsilon"].is_null(), "{t}");
        }
    }
}
