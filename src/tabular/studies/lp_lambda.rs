//! LP-IRL on Ng and Russell's 5x5 grid (30% random moves, reward 1 in
//! the top right corner): the recovered reward for a range of L1 weights
//! `lambda`, and the sampled-trajectory version with one-hot features.

use serde::Serialize;

use crate::tabular::demos::DemoConfig;
use crate::tabular::error::TabularError;
use crate::tabular::experiment;
use crate::tabular::features::FeatureMap;
use crate::tabular::grid::{GridWorld, SlipModel};
use crate::tabular::irl::IrlSolution;
use crate::tabular::lp_irl::{lp_irl, LpIrlConfig, SampledLpIrl, SampledLpIrlConfig};
use crate::tabular::report::{Report, Section};
use crate::tabular::solve::{value_iteration, SolverConfig};

use super::{corner_goal, markdown_table, scored_run};

/// The recovered reward at one lambda.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LambdaRow {
    /// L1 weight.
    pub lambda: f64,
    /// `||R||_1`.
    pub l1_norm: f64,
    /// States with a non-zero reward.
    pub nonzero_states: usize,
    /// Sum of the optimality margins.
    pub margin_sum: f64,
    /// Policy loss of the recovered reward's optimal policy.
    pub policy_loss: f64,
    /// Reward loss.
    pub reward_loss: f64,
}

/// Settings of the LP-IRL lambda experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct LpLambdaStudy {
    /// The world.
    pub grid: GridWorld,
    /// L1 weights to try.
    pub lambdas: Vec<f64>,
    /// LP-IRL settings (its `l1_penalty` is replaced by each lambda).
    pub lp: LpIrlConfig,
    /// Demonstrations of the sampled-trajectory version.
    pub demos: DemoConfig,
    /// Sampled-trajectory LP-IRL settings.
    pub sampled: SampledLpIrlConfig,
    /// Planner.
    pub planner: SolverConfig,
}

impl Default for LpLambdaStudy {
    fn default() -> Self {
        Self {
            grid: corner_goal(5, 5, 0.7, SlipModel::UniformRandom, 0.9),
            lambdas: vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.05, 1.5, 2.0],
            lp: LpIrlConfig::default(),
            demos: DemoConfig { count: 200, max_steps: 50, seed: 0 },
            sampled: SampledLpIrlConfig::default(),
            planner: SolverConfig::default(),
        }
    }
}

impl LpLambdaStudy {
    /// Runs the experiment; `progress` is called after each LP.
    pub fn run(&self, progress: &mut dyn FnMut()) -> Result<(Report, Vec<Section>), TabularError> {
        let mdp = self.grid.mdp()?;
        let expert = value_iteration(&mdp, &self.grid.reward(), &self.planner)?.policy;
        let mut runs = Vec::new();
        let mut rows = Vec::new();
        for &lambda in &self.lambdas {
            let result = lp_irl(&mdp, &expert, &LpIrlConfig { l1_penalty: lambda, ..self.lp.clone() })?;
            let l1_norm: f64 = result.reward.iter().map(|r| r.abs()).sum();
            let nonzero_states = result.reward.iter().filter(|&&r| r != 0.0).count();
            let margin_sum: f64 = result.margins.iter().sum();
            let policy = value_iteration(&mdp, &result.reward, &self.planner)?.policy;
            let solution = IrlSolution { reward: result.reward, weights: None, policy, curves: Vec::new() };
            let run = scored_run(format!("lambda = {lambda}"), "lp-irl", &self.grid, &mdp, solution, 0, &self.planner)?;
            rows.push(LambdaRow {
                lambda,
                l1_norm,
                nonzero_states,
                margin_sum,
                policy_loss: run.policy_loss,
                reward_loss: run.reward_loss,
            });
            runs.push(run);
            progress();
        }
        let features = FeatureMap::one_hot(self.grid.n_states());
        let solver = SampledLpIrl { config: self.sampled.clone() };
        let sampled =
            experiment::run("sampled, one-hot features", &self.grid, &features, &self.demos, &solver, &self.planner)?;
        progress();
        let worst = rows.iter().map(|r| r.policy_loss).fold(0.0, f64::max);
        let mut findings = Vec::new();
        if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
            findings.push(format!(
                "lambda {} -> {}: ||R||_1 falls from {:.3} to {:.3} and the non-zero rewards from {} to {} states; the policy loss stays at most {worst:.2e}.",
                first.lambda, last.lambda, first.l1_norm, last.l1_norm, first.nonzero_states, last.nonzero_states
            ));
        }
        findings.push(format!(
            "Sampled-trajectory LP-IRL ({} demonstrations, one-hot features, {} rounds): policy loss {:.4}, reward loss {:.4}.",
            sampled.demos,
            sampled.solution.curves.first().map_or(0, |c| c.values.len()),
            sampled.policy_loss,
            sampled.reward_loss
        ));
        let table: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                vec![
                    format!("{}", r.lambda),
                    format!("{:.3}", r.l1_norm),
                    format!("{}", r.nonzero_states),
                    format!("{:.4}", r.margin_sum),
                    format!("{:.2e}", r.policy_loss),
                    format!("{:.4}", r.reward_loss),
                ]
            })
            .collect();
        runs.push(sampled);
        let section = Section {
            title: "Effect of lambda".into(),
            markdown: markdown_table(
                &["lambda", "L1 norm of R", "non-zero states", "sum of margins", "policy loss", "reward loss"],
                &table,
            ),
            chart: None,
            data: serde_json::json!(rows),
        };
        let report = Report {
            name: "lp-irl".into(),
            description: format!(
                "Linear-programming IRL (Ng and Russell 2000) on a {}x{} grid, {:.0}% random moves, terminal goal +1 in the top right, gamma {}: the finite-state LP with the known optimal policy for each L1 weight lambda (R_max {}), then the sampled-trajectory version.",
                self.grid.width, self.grid.height, 100.0 * (1.0 - self.grid.success), self.grid.gamma, self.lp.r_max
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
    fn larger_lambda_simplifies_and_sampled_run_is_scored() {
        let study = LpLambdaStudy {
            lambdas: vec![0.0, 5.0],
            demos: DemoConfig { count: 50, ..DemoConfig::default() },
            ..LpLambdaStudy::default()
        };
        let (report, sections) = study.run(&mut || {}).unwrap();
        assert_eq!(report.runs.len(), 3);
        let data = sections[0].data.as_array().unwrap();
        let n0 = data[0]["nonzero_states"].as_u64().unwrap();
        let n1 = data[1]["nonzero_states"].as_u64().unwrap();
        assert!(n1 < n0, "{n0} -> {n1}");
        assert!(!report.runs[2].solution.curves[0].values.is_empty());
    }
}
