//! The projection method on Abbeel and Ng's macro-cell world: a 32x32
//! grid cut into 64 macro-cells of 4x4, a reward whose weight is random on
//! 10 of the 64 macro-cells and zero elsewhere, success probability 0.8.
//! Feature-expectation distance and policy loss per iteration, as mean,
//! minimum and maximum over seeds.

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

use crate::plot::{Labels, LineChart, Series};
use crate::tabular::apprenticeship::{apprenticeship, ApprenticeshipConfig, ApprenticeshipMethod};
use crate::tabular::error::TabularError;
use crate::tabular::features::{dot, FeatureMap};
use crate::tabular::grid::{GridWorld, SlipModel};
use crate::tabular::report::{Report, Section};
use crate::tabular::solve::{feature_expectations, value_iteration};

use super::max_margin::apprenticeship_run;
use super::{markdown_table, Spread};

/// Settings of the macro-cell projection experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectionStudy {
    /// Grid side.
    pub size: usize,
    /// Macro-cell side.
    pub block: usize,
    /// Macro-cells with a non-zero weight.
    pub nonzero: usize,
    /// Probability that the intended move happens (else a perpendicular slip).
    pub success: f64,
    /// Discount.
    pub gamma: f64,
    /// Seeds of the true weights, one run each.
    pub seeds: Vec<u64>,
    /// Apprenticeship settings (the method is projection).
    pub apprenticeship: ApprenticeshipConfig,
}

impl Default for ProjectionStudy {
    fn default() -> Self {
        Self {
            size: 32,
            block: 4,
            nonzero: 10,
            success: 0.8,
            gamma: 0.9,
            seeds: (0..5).collect(),
            apprenticeship: ApprenticeshipConfig {
                method: ApprenticeshipMethod::Projection,
                epsilon: 0.0,
                max_iterations: 30,
                ..ApprenticeshipConfig::default()
            },
        }
    }
}

/// A table cell: the value, or a dash where no policy was planned.
fn dash(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-".into()
    }
}

/// Per-iteration statistics over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationSpread {
    /// 1-based iteration.
    pub iteration: usize,
    /// `||mu_E - mu_bar||`.
    pub distance: Spread,
    /// Policy loss of the policy planned in this iteration (NaN in the
    /// final iteration, which only measures the distance).
    pub policy_loss: Spread,
}

impl ProjectionStudy {
    /// The world of one seed: no terminal cells, reward `w . phi` with
    /// `nonzero` weights uniform in [0, 1).
    pub fn world(&self, seed: u64) -> Result<(GridWorld, FeatureMap, Vec<f64>), TabularError> {
        let mut grid = GridWorld {
            width: self.size,
            height: self.size,
            success: self.success,
            slip: SlipModel::Perpendicular,
            terminal: Vec::new(),
            rewards: Vec::new(),
            gamma: self.gamma,
            ..GridWorld::default()
        };
        let features = FeatureMap::macro_cells(&grid, self.block)?;
        let k = features.n_features();
        if self.nonzero > k {
            return Err(TabularError::InvalidConfig(format!(
                "{} non-zero weights asked, there are {k} macro-cells",
                self.nonzero
            )));
        }
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut weights = vec![0.0; k];
        for i in sample(&mut rng, k, self.nonzero) {
            weights[i] = rng.random::<f64>();
        }
        let reward = features.reward(&weights)?;
        grid.rewards = (0..grid.n_states()).filter(|&s| reward[s] != 0.0).map(|s| (grid.cell(s), reward[s])).collect();
        Ok((grid, features, weights))
    }

    /// Runs every seed; `progress` is called after each.
    pub fn run(&self, progress: &mut dyn FnMut()) -> Result<(Report, Vec<Section>), TabularError> {
        let planner = &self.apprenticeship.planning;
        let mut runs = Vec::new();
        let mut distances = Vec::new();
        let mut losses = Vec::new();
        for &seed in &self.seeds {
            let (grid, features, true_weights) = self.world(seed)?;
            let mdp = grid.mdp()?;
            let expert = value_iteration(&mdp, &grid.reward(), planner)?.policy;
            let expert_mu = feature_expectations(&mdp, &expert, &features, planner)?;
            let result = apprenticeship(&mdp, &features, &expert_mu, &self.apprenticeship)?;
            distances.push(result.iterations.iter().map(|i| i.margin).collect::<Vec<f64>>());
            // The reward is linear in the features, so a policy's value
            // from the start distribution is w* . mu(pi).
            let best = dot(&true_weights, &expert_mu);
            losses.push(
                result.feature_expectations[1..].iter().map(|mu| best - dot(&true_weights, mu)).collect::<Vec<f64>>(),
            );
            let (run, _) =
                apprenticeship_run(format!("seed {seed}"), &grid, &mdp, &features, &result, 0, &self.apprenticeship)?;
            runs.push(run);
            progress();
        }
        let longest = distances.iter().map(Vec::len).max().unwrap_or(0);
        let column =
            |series: &[Vec<f64>], i: usize| series.iter().filter_map(|s| s.get(i).copied()).collect::<Vec<f64>>();
        let spreads: Vec<IterationSpread> = (0..longest)
            .map(|i| IterationSpread {
                iteration: i + 1,
                distance: Spread::of(&column(&distances, i)),
                policy_loss: Spread::of(&column(&losses, i)),
            })
            .collect();
        let rows: Vec<Vec<String>> = spreads
            .iter()
            .map(|s| {
                vec![
                    s.iteration.to_string(),
                    format!("{:.4}", s.distance.mean),
                    format!("{:.4}", s.distance.min),
                    format!("{:.4}", s.distance.max),
                    dash(s.policy_loss.mean),
                    dash(s.policy_loss.min),
                    dash(s.policy_loss.max),
                ]
            })
            .collect();
        let line = |name: &str, pick: &dyn Fn(&IterationSpread) -> f64| {
            Series::new(
                name,
                spreads.iter().filter(|s| pick(s).is_finite()).map(|s| [s.iteration as f64, pick(s)]).collect(),
            )
        };
        let chart = LineChart::new(
            Labels::new("projection method over seeds", "iteration", "value"),
            vec![
                line("distance mean", &|s| s.distance.mean),
                line("distance min", &|s| s.distance.min),
                line("distance max", &|s| s.distance.max),
                line("policy loss mean", &|s| s.policy_loss.mean),
                line("policy loss min", &|s| s.policy_loss.min),
                line("policy loss max", &|s| s.policy_loss.max),
            ],
        );
        let mut findings = Vec::new();
        let last_planned = spreads.iter().rev().find(|s| s.policy_loss.mean.is_finite());
        if let (Some(first), Some(last), Some(planned)) = (spreads.first(), spreads.last(), last_planned) {
            findings.push(format!(
                "Over {} seeds the distance falls from {:.3} (mean) at iteration 1 to {:.4} (mean; {:.4} to {:.4}) at iteration {}; the policy planned at iteration {} loses {:.4} on average (at most {:.4}), the one of iteration 1 {:.4}.",
                self.seeds.len(), first.distance.mean, last.distance.mean, last.distance.min, last.distance.max, last.iteration,
                planned.iteration, planned.policy_loss.mean, planned.policy_loss.max, first.policy_loss.mean
            ));
        }
        let section = Section {
            title: "Distance and policy loss per iteration (over seeds)".into(),
            markdown: markdown_table(
                &[
                    "iteration",
                    "distance mean",
                    "distance min",
                    "distance max",
                    "policy loss mean",
                    "policy loss min",
                    "policy loss max",
                ],
                &rows,
            ),
            chart: Some(("projection_spread".into(), chart)),
            data: serde_json::json!(spreads),
        };
        let report = Report {
            name: "projection-32x32".into(),
            description: format!(
                "Apprenticeship learning, projection method (Abbeel and Ng 2004), on a {0}x{0} grid with {1} macro-cells of {2}x{2}; {3} of them carry a weight uniform in [0, 1), the rest 0; success {4}, perpendicular slips, gamma {5}, no terminal cells; exact expert feature expectations; {6} iterations per seed.",
                self.size, (self.size / self.block).pow(2), self.block, self.nonzero, self.success, self.gamma, self.apprenticeship.max_iterations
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
    fn distance_shrinks_on_a_small_macro_world() {
        let study = ProjectionStudy {
            size: 8,
            block: 2,
            nonzero: 3,
            seeds: vec![0, 1],
            apprenticeship: ApprenticeshipConfig { max_iterations: 15, ..ProjectionStudy::default().apprenticeship },
            ..ProjectionStudy::default()
        };
        let (grid, _, w) = study.world(0).unwrap();
        assert_eq!(w.iter().filter(|&&x| x != 0.0).count(), 3);
        assert!(grid.terminal.is_empty());
        let (report, sections) = study.run(&mut || {}).unwrap();
        assert_eq!(report.runs.len(), 2);
        let spreads = sections[0].data.as_array().unwrap();
        let d = |i: usize| spreads[i]["distance"]["mean"].as_f64().unwrap();
        assert!(d(spreads.len() - 1) < d(0) / 5.0);
    }
}
