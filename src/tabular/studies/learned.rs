//! Apprenticeship learning with a learned model (Abbeel and Ng 2005): the
//! value reached against the number of expert trials.

use serde::Serialize;

use crate::plot::{Labels, LineChart, Series};
use crate::tabular::demos::{self, DemoConfig};
use crate::tabular::error::TabularError;
use crate::tabular::grid::{Cell, GridWorld, SlipModel, StartCells};
use crate::tabular::learned_model::{learn_with_model, LearnedModelConfig};
use crate::tabular::report::{Report, Section};
use crate::tabular::solve::value_iteration;

use super::{corner_goal, markdown_table, Spread};

/// Settings of the learned-model experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedModelStudy {
    /// The true world.
    pub grid: GridWorld,
    /// Numbers of expert trials to try.
    pub expert_trials: Vec<usize>,
    /// Seeds per number (seed `i` draws the expert trials).
    pub seeds: usize,
    /// Steps per expert trial at most.
    pub max_steps: usize,
    /// Loop settings (its seed is offset per run).
    pub config: LearnedModelConfig,
}

impl Default for LearnedModelStudy {
    fn default() -> Self {
        let grid = GridWorld {
            start: StartCells::Cell(Cell { x: 0, y: 0 }),
            ..corner_goal(5, 5, 0.8, SlipModel::Perpendicular, 0.9)
        };
        Self {
            grid,
            expert_trials: vec![1, 2, 3, 5, 10, 20, 50],
            seeds: 5,
            max_steps: 50,
            config: LearnedModelConfig { max_iterations: 50, ..LearnedModelConfig::default() },
        }
    }
}

/// Results for one number of expert trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialsRow {
    /// Expert trials.
    pub expert_trials: usize,
    /// True value of the policy planned in the model of the expert trials alone.
    pub first_value: Spread,
    /// True value of the final policy.
    pub final_value: Spread,
    /// Fraction of seeds that came within epsilon of the expert.
    pub converged: f64,
    /// Iterations run.
    pub iterations: Spread,
}

impl LearnedModelStudy {
    /// Runs every number of trials and seed; `progress` is called after each run.
    pub fn run(&self, progress: &mut dyn FnMut()) -> Result<(Report, Vec<Section>), TabularError> {
        let mdp = self.grid.mdp()?;
        let reward = self.grid.reward();
        let expert = value_iteration(&mdp, &reward, &self.config.planning)?.policy;
        let mut rows = Vec::new();
        let mut expert_value = f64::NAN;
        for &count in &self.expert_trials {
            let (mut first, mut last, mut iterations, mut converged) = (Vec::new(), Vec::new(), Vec::new(), 0usize);
            for seed in 0..self.seeds as u64 {
                let trials = demos::generate(&mdp, &expert, &DemoConfig { count, max_steps: self.max_steps, seed })?;
                // Keep the loop's trials apart from the expert's draws.
                let config = LearnedModelConfig {
                    seed: self.config.seed.wrapping_add(1_000 * (seed + 1)),
                    ..self.config.clone()
                };
                let result = learn_with_model(&mdp, &reward, &expert, &trials, &config)?;
                expert_value = result.expert_value;
                first.push(result.iterations.first().map_or(f64::NAN, |i| i.true_value));
                last.push(result.iterations.last().map_or(f64::NAN, |i| i.true_value));
                iterations.push(result.iterations.len() as f64);
                converged += usize::from(result.converged);
                progress();
            }
            rows.push(TrialsRow {
                expert_trials: count,
                first_value: Spread::of(&first),
                final_value: Spread::of(&last),
                converged: converged as f64 / self.seeds.max(1) as f64,
                iterations: Spread::of(&iterations),
            });
        }
        let table: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                vec![
                    r.expert_trials.to_string(),
                    format!("{:.4} ± {:.4}", r.first_value.mean, r.first_value.std),
                    format!("{:.4} ± {:.4}", r.final_value.mean, r.final_value.std),
                    format!("{:.4}", expert_value),
                    format!("{:.0}%", 100.0 * r.converged),
                    format!("{:.1}", r.iterations.mean),
                ]
            })
            .collect();
        let series = |name: &str, pick: &dyn Fn(&TrialsRow) -> f64| {
            Series::new(name, rows.iter().map(|r| [r.expert_trials as f64, pick(r)]).collect())
        };
        let chart = LineChart::new(
            Labels::new("learned-model apprenticeship learning", "expert trials", "value in the true MDP"),
            vec![
                series("final policy (mean)", &|r| r.final_value.mean),
                series("model of the expert trials only (mean)", &|r| r.first_value.mean),
                series("expert", &|_| expert_value),
            ],
        );
        let eps = self.config.epsilon;
        let findings = rows
            .iter()
            .find(|r| r.converged >= 1.0)
            .map(|r| {
                format!(
                    "From {} expert trials on, every seed came within epsilon {eps} of the expert's value {expert_value:.4} (final value {:.4} on average, {:.1} iterations).",
                    r.expert_trials, r.final_value.mean, r.iterations.mean
                )
            })
            .into_iter()
            .chain(rows.first().map(|r| {
                format!(
                    "With {} expert trial(s): value {:.4} from the expert trials' model, {:.4} after the loop, {:.0}% of seeds within epsilon.",
                    r.expert_trials, r.first_value.mean, r.final_value.mean, 100.0 * r.converged
                )
            }))
            .collect();
        let section = Section {
            title: "Value against the number of expert trials".into(),
            markdown: markdown_table(
                &[
                    "expert trials",
                    "value, expert-trial model",
                    "value, final",
                    "expert value",
                    "within epsilon",
                    "iterations",
                ],
                &table,
            ),
            chart: Some(("value_vs_trials".into(), chart)),
            data: serde_json::json!(rows),
        };
        let report = Report {
            name: "learned-model".into(),
            description: format!(
                "Apprenticeship learning with a learned model (Abbeel and Ng 2005) on a {}x{} grid, success {}, terminal goal +1 in the top right, start in the bottom left, gamma {}: maximum-likelihood transitions from the expert's trials (untried pairs stay in place), plan, test in the true MDP (exact evaluation), add {} trial(s) of the new policy, repeat until within {eps} of the expert (at most {} iterations); {} seeds per number of expert trials. The reward is known, so there is no recovered reward to map.",
                self.grid.width, self.grid.height, self.grid.success, self.grid.gamma, self.config.trials_per_iteration,
                self.config.max_iterations, self.seeds
            ),
            runs: Vec::new(),
            findings,
        };
        Ok((report, vec![section]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn many_expert_trials_reach_the_expert() {
        let study = LearnedModelStudy { expert_trials: vec![1, 30], seeds: 2, ..LearnedModelStudy::default() };
        let (_, sections) = study.run(&mut || {}).unwrap();
        let rows = sections[0].data.as_array().unwrap();
        assert_eq!(rows[1]["converged"].as_f64(), Some(1.0));
    }
}
