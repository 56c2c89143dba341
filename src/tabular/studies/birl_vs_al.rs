//! Bayesian IRL against apprenticeship learning (Ramachandran and Amir
//! 2007) on 4x4 grids with 2x2 macro-cell features for the apprentice: a
//! "chaotic" world (an independent random reward per state, which the
//! macro-cell features cannot express) and a "nice" world (one random
//! reward per quadrant, which they can).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

use crate::tabular::apprenticeship::{apprenticeship, ApprenticeshipConfig};
use crate::tabular::birl::{Birl, BirlConfig};
use crate::tabular::demos::{self, DemoConfig};
use crate::tabular::error::TabularError;
use crate::tabular::experiment;
use crate::tabular::features::FeatureMap;
use crate::tabular::grid::{GridWorld, SlipModel};
use crate::tabular::report::{Report, Section};
use crate::tabular::solve::{value_iteration, SolverConfig};

use super::max_margin::apprenticeship_run;
use super::{markdown_table, Spread};

/// How the true reward of a world is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldKind {
    /// Uniform in `[-R_max, R_max)` per state.
    Chaotic,
    /// Uniform in `[-R_max, R_max)` per macro-cell, constant inside it.
    Nice,
}

/// Settings of the BIRL versus apprenticeship experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct BirlVsAlStudy {
    /// Grid side.
    pub size: usize,
    /// Macro-cell side of the apprentice's features (and of the nice
    /// world's reward blocks).
    pub block: usize,
    /// Probability that the intended move happens (else a perpendicular slip).
    pub success: f64,
    /// Discount.
    pub gamma: f64,
    /// Worlds (runs) per kind.
    pub runs: usize,
    /// First seed (run `i` uses `seed + i` for its reward and demonstrations).
    pub seed: u64,
    /// Demonstrations per run.
    pub demos: DemoConfig,
    /// Bayesian IRL settings (its seed is set per run).
    pub birl: BirlConfig,
    /// Apprenticeship settings.
    pub apprenticeship: ApprenticeshipConfig,
    /// Planner.
    pub planner: SolverConfig,
}

impl Default for BirlVsAlStudy {
    fn default() -> Self {
        Self {
            size: 4,
            block: 2,
            success: 0.8,
            gamma: 0.9,
            runs: 10,
            seed: 0,
            demos: DemoConfig { count: 20, max_steps: 50, seed: 0 },
            birl: BirlConfig::default(),
            apprenticeship: ApprenticeshipConfig::default(),
            planner: SolverConfig::default(),
        }
    }
}

/// Mean and spread of one method on one kind of world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodScore {
    /// World kind.
    pub world: WorldKind,
    /// Method.
    pub method: String,
    /// Policy loss over the runs.
    pub policy_loss: Spread,
    /// Reward loss over the runs.
    pub reward_loss: Spread,
}

impl BirlVsAlStudy {
    /// The world of one run.
    pub fn world(&self, kind: WorldKind, seed: u64) -> GridWorld {
        let mut rng = Pcg64::seed_from_u64(seed);
        let r_max = self.birl.r_max;
        let blocks = self.size.div_ceil(self.block);
        let block_rewards: Vec<f64> = (0..blocks * blocks).map(|_| rng.random_range(-r_max..r_max)).collect();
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
        grid.rewards = (0..grid.n_states())
            .map(|s| {
                let c = grid.cell(s);
                let r = match kind {
                    WorldKind::Chaotic => rng.random_range(-r_max..r_max),
                    WorldKind::Nice => block_rewards[(c.y / self.block) * blocks + c.x / self.block],
                };
                (c, r)
            })
            .collect();
        grid
    }

    /// Runs both methods on `runs` worlds of each kind; `progress` is
    /// called after each fit.
    pub fn run(&self, progress: &mut dyn FnMut()) -> Result<(Report, Vec<Section>), TabularError> {
        let mut shown = Vec::new();
        let mut scores = Vec::new();
        for kind in [WorldKind::Chaotic, WorldKind::Nice] {
            // (method, [(policy loss, reward loss) per run]).
            let mut per_method: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for i in 0..self.runs {
                let seed = self.seed.wrapping_add(i as u64);
                let grid = self.world(kind, seed);
                let demos = DemoConfig { seed, ..self.demos };
                let birl = Birl { config: BirlConfig { seed, ..self.birl.clone() } };
                let macro_cells = FeatureMap::macro_cells(&grid, self.block)?;
                let one_hot = FeatureMap::one_hot(grid.n_states());
                // Apprenticeship learning on the same demonstrations as
                // experiment::run draws for BIRL (same expert, same seed).
                let mdp = grid.mdp()?;
                let expert = value_iteration(&mdp, &grid.reward(), &self.planner)?.policy;
                let trials = demos::generate(&mdp, &expert, &demos)?;
                let expert_mu = demos::feature_expectations(&trials, &macro_cells, mdp.gamma())?;
                let result = apprenticeship(&mdp, &macro_cells, &expert_mu, &self.apprenticeship)?;
                let label = format!("{kind:?} world {i}");
                let (al, mixture_loss) = apprenticeship_run(
                    format!("{label}, apprenticeship"),
                    &grid,
                    &mdp,
                    &macro_cells,
                    &result,
                    trials.len(),
                    &self.apprenticeship,
                )?;
                progress();
                let bayes = experiment::run(format!("{label}, BIRL"), &grid, &one_hot, &demos, &birl, &self.planner)?;
                progress();
                if i == 0 {
                    shown.push(al.clone());
                    shown.push(bayes.clone());
                }
                let mixture = format!("{} (mixture)", al.solver);
                let last = format!("{} (last policy)", al.solver);
                for (method, policy_loss, reward_loss) in [
                    (mixture, mixture_loss, al.reward_loss),
                    (last, al.policy_loss, al.reward_loss),
                    (bayes.solver.clone(), bayes.policy_loss, bayes.reward_loss),
                ] {
                    match per_method.iter_mut().find(|(m, _)| *m == method) {
                        Some((_, v)) => v.push((policy_loss, reward_loss)),
                        None => per_method.push((method, vec![(policy_loss, reward_loss)])),
                    }
                }
            }
            for (method, runs) in per_method {
                let pl: Vec<f64> = runs.iter().map(|r| r.0).collect();
                let rl: Vec<f64> = runs.iter().map(|r| r.1).collect();
                scores.push(MethodScore {
                    world: kind,
                    method,
                    policy_loss: Spread::of(&pl),
                    reward_loss: Spread::of(&rl),
                });
            }
        }
        let rows: Vec<Vec<String>> = scores
            .iter()
            .map(|s| {
                vec![
                    format!("{:?}", s.world),
                    s.method.clone(),
                    format!("{:.4} ± {:.4}", s.policy_loss.mean, s.policy_loss.std),
                    format!("{:.4} ± {:.4}", s.reward_loss.mean, s.reward_loss.std),
                ]
            })
            .collect();
        let mut findings = Vec::new();
        for kind in [WorldKind::Chaotic, WorldKind::Nice] {
            let of = |m: &str| scores.iter().find(|s| s.world == kind && s.method == m);
            let al = scores.iter().find(|s| s.world == kind && s.method.ends_with("(mixture)"));
            if let (Some(b), Some(a)) = (of("birl"), al) {
                let winner = |x: f64, y: f64| if x < y { "BIRL" } else { "apprenticeship learning" };
                findings.push(format!(
                    "{kind:?} world: policy loss BIRL {:.4} vs {} {:.4} ({} wins); reward loss {:.4} vs {:.4} ({} wins).",
                    b.policy_loss.mean, a.method, a.policy_loss.mean, winner(b.policy_loss.mean, a.policy_loss.mean),
                    b.reward_loss.mean, a.reward_loss.mean, winner(b.reward_loss.mean, a.reward_loss.mean)
                ));
            }
        }
        let section = Section {
            title: format!("Mean ± standard deviation over {} runs", self.runs),
            markdown: markdown_table(&["world", "method", "policy loss", "reward loss"], &rows),
            chart: None,
            data: serde_json::json!(scores),
        };
        let report = Report {
            name: "birl-vs-al".into(),
            description: format!(
                "Bayesian IRL (PolicyWalk, {} samples, mean over samples {} to {}, alpha {}, {:?} prior, {} reward levels in [-{r}, {r}]) against apprenticeship learning ({:?}, {b}x{b} macro-cell features) on {s}x{s} grids without terminal cells, success {}, gamma {}; {} demonstrations of {} steps per run; the first run of each world is shown below.",
                self.birl.samples, self.birl.burn_in, self.birl.samples, self.birl.alpha, self.birl.prior, self.birl.levels,
                self.apprenticeship.method, self.success, self.gamma, self.demos.count, self.demos.max_steps,
                r = self.birl.r_max, b = self.block, s = self.size
            ),
            runs: shown,
            findings,
        };
        Ok((report, vec![section]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worlds_have_the_promised_structure_and_both_methods_are_scored() {
        let study = BirlVsAlStudy {
            runs: 2,
            birl: BirlConfig { samples: 4_000, burn_in: 1_000, ..BirlConfig::default() },
            ..BirlVsAlStudy::default()
        };
        let nice = study.world(WorldKind::Nice, 3).reward();
        // Cells (0, 0) and (1, 1) share the bottom left quadrant.
        assert_eq!(nice[0], nice[5]);
        let chaotic = study.world(WorldKind::Chaotic, 3).reward();
        assert_ne!(chaotic[0], chaotic[5]);
        let (report, sections) = study.run(&mut || {}).unwrap();
        assert_eq!(report.runs.len(), 4);
        assert_eq!(sections[0].data.as_array().unwrap().len(), 6);
    }
}
