//! Bayesian IRL (Ramachandran and Amir 2007) with the PolicyWalk sampler.
//!
//! The expert is modelled as Boltzmann-rational with confidence `alpha`:
//! `P(a | s, R) = exp(alpha Q*(s, a)) / sum_b exp(alpha Q*(s, b))`. The
//! posterior over state rewards on the grid `{-R_max + (i + 1/2) delta}`
//! (interior points, so the Beta prior is finite everywhere) is sampled by
//! PolicyWalk: propose a neighbour `R~` (one state's reward moved by
//! `delta`), evaluate it under the current optimal policy, re-run policy
//! iteration (warm-started from that policy) only if the policy stopped
//! being optimal, and accept by the Metropolis rule.
//!
//! Policy values are kept incrementally: with the transfer matrix
//! `M = (I - gamma P_pi)^-1` of the current policy, changing `R(k)` by `d`
//! changes `V` by `d M[:, k]`, so a proposal that keeps the policy costs
//! one column update instead of a linear solve.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::demos::{self, Demo};
use super::error::TabularError;
use super::irl::{Curve, IrlProblem, IrlSolution, IrlSolver};
use super::lp_irl::transfer_matrix;
use super::mdp::Mdp;
use super::policy::{argmax, Policy, QValues};
use super::solve::{log_sum_exp, value_iteration, SolverConfig};

/// Prior over each state's reward (independent across states).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum RewardPrior {
    /// Flat on `[-R_max, R_max]`.
    Uniform,
    /// Normal with mean 0.
    Gaussian {
        /// Standard deviation.
        std: f64,
    },
    /// Laplace with mean 0 (favours sparse rewards).
    Laplace {
        /// Scale `b` (density `exp(-|r| / b)`).
        scale: f64,
    },
    /// Beta on `(r + R_max) / (2 R_max)`; `a = b = 1/2` favours rewards
    /// near the bounds (a few large rewards, as in planning problems).
    Beta {
        /// First shape.
        a: f64,
        /// Second shape.
        b: f64,
    },
}

impl RewardPrior {
    fn validate(&self) -> Result<(), TabularError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        let valid = match *self {
            RewardPrior::Uniform => true,
            RewardPrior::Gaussian { std } => ok(std),
            RewardPrior::Laplace { scale } => ok(scale),
            RewardPrior::Beta { a, b } => ok(a) && ok(b),
        };
        if valid {
            Ok(())
        } else {
            Err(TabularError::InvalidConfig(format!("prior parameters must be positive: {self:?}")))
        }
    }

    /// Log density of one state's reward `r` (up to a constant).
    pub fn log_density(&self, r: f64, r_max: f64) -> f64 {
        match *self {
            RewardPrior::Uniform => 0.0,
            RewardPrior::Gaussian { std } => -0.5 * (r / std).powi(2),
            RewardPrior::Laplace { scale } => -r.abs() / scale,
            RewardPrior::Beta { a, b } => {
                let x = (r + r_max) / (2.0 * r_max);
                (a - 1.0) * x.ln() + (b - 1.0) * (1.0 - x).ln()
            }
        }
    }
}

/// Settings of [`Birl`].
#[derive(Debug, Clone, PartialEq)]
pub struct BirlConfig {
    /// Confidence `alpha` in the expert's optimality.
    pub alpha: f64,
    /// Rewards lie in `[-R_max, R_max]`.
    pub r_max: f64,
    /// Grid points per state in that interval (`delta = 2 R_max /
    /// levels`; an odd count includes 0).
    pub levels: usize,
    /// Prior.
    pub prior: RewardPrior,
    /// PolicyWalk steps (proposals).
    pub samples: usize,
    /// Steps discarded before averaging.
    pub burn_in: usize,
    /// Average every `thinning`-th step after the burn-in.
    pub thinning: usize,
    /// Policy iteration replaces an action only if another is better by
    /// more than this (rounding must not make it cycle).
    pub improvement: f64,
    /// Policy-iteration improvement steps per proposal at most.
    pub max_policy_iterations: usize,
    /// Planner for the policy of the posterior mean reward.
    pub planning: SolverConfig,
    /// Seed of the initial reward and the proposals.
    pub seed: u64,
}

impl Default for BirlConfig {
    fn default() -> Self {
        Self {
            alpha: 10.0,
            r_max: 1.0,
            levels: 21,
            prior: RewardPrior::Uniform,
            samples: 100_000,
            burn_in: 40_000,
            thinning: 1,
            improvement: 1e-12,
            max_policy_iterations: 1_000,
            planning: SolverConfig::default(),
            seed: 0,
        }
    }
}

impl BirlConfig {
    fn validate(&self) -> Result<(), TabularError> {
        self.prior.validate()?;
        let bad = |m: String| Err(TabularError::InvalidConfig(m));
        if !(self.alpha.is_finite() && self.alpha > 0.0) {
            return bad(format!("alpha must be positive, got {}", self.alpha));
        }
        if !(self.r_max.is_finite() && self.r_max > 0.0) {
            return bad(format!("r_max must be positive, got {}", self.r_max));
        }
        if self.levels < 2 {
            return bad(format!("levels must be at least 2, got {}", self.levels));
        }
        if self.thinning == 0 {
            return bad("thinning must be at least 1".into());
        }
        if self.burn_in >= self.samples {
            return bad(format!("burn_in ({}) must be below samples ({})", self.burn_in, self.samples));
        }
        if self.max_policy_iterations == 0 {
            return bad("max_policy_iterations must be at least 1".into());
        }
        Ok(())
    }

    fn delta(&self) -> f64 {
        2.0 * self.r_max / self.levels as f64
    }

    fn level_value(&self, i: usize) -> f64 {
        -self.r_max + (i as f64 + 0.5) * self.delta()
    }
}

/// What a PolicyWalk run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct BirlResult {
    /// Posterior mean reward (over the kept samples).
    pub mean_reward: Vec<f64>,
    /// Optimal policy of the posterior mean reward.
    pub policy: Policy,
    /// Fraction of proposals accepted.
    pub acceptance_rate: f64,
    /// Proposals that needed policy iteration.
    pub policy_updates: usize,
    /// Log posterior (up to a constant) every `trace_every` steps.
    pub log_posterior_trace: Vec<f64>,
    /// Steps between entries of the trace.
    pub trace_every: usize,
}

/// The chain's state: a reward on the grid, its optimal policy, that
/// policy's transfer matrix, values and action values.
struct Walker {
    levels: Vec<usize>,
    reward: Vec<f64>,
    actions: Vec<usize>,
    transfer: DMatrix<f64>,
    values: Vec<f64>,
    log_posterior: f64,
}

/// State-action counts of the demonstrations.
fn counts(demos: &[Demo], n_states: usize, n_actions: usize) -> Vec<f64> {
    let mut c = vec![0.0; n_states * n_actions];
    for d in demos {
        for (&s, &a) in d.states.iter().zip(&d.actions) {
            c[s * n_actions + a] += 1.0;
        }
    }
    c
}

struct Model<'a> {
    mdp: &'a Mdp,
    counts: Vec<f64>,
    config: &'a BirlConfig,
}

impl Model<'_> {
    fn q_values(&self, reward: &[f64], values: &[f64], q: &mut QValues) {
        for (s, &r) in reward.iter().enumerate() {
            for a in 0..self.mdp.n_actions() {
                q.row_mut(s)[a] = r + self.mdp.gamma() * self.mdp.expected(s, a, values);
            }
        }
    }

    fn log_posterior(&self, reward: &[f64], q: &QValues) -> f64 {
        let n_actions = self.mdp.n_actions();
        let temperature = 1.0 / self.config.alpha;
        let mut lp: f64 = reward.iter().map(|&r| self.config.prior.log_density(r, self.config.r_max)).sum();
        for s in 0..self.mdp.n_states() {
            let row = &self.counts[s * n_actions..(s + 1) * n_actions];
            let total: f64 = row.iter().sum();
            if total == 0.0 {
                continue;
            }
            let norm = log_sum_exp(q.row(s).iter().copied(), temperature);
            for (a, &c) in row.iter().enumerate() {
                if c > 0.0 {
                    lp += c * self.config.alpha * (q.get(s, a) - norm);
                }
            }
        }
        lp
    }

    /// True if `actions` is greedy for `q` up to the improvement tolerance.
    fn is_greedy(&self, actions: &[usize], q: &QValues) -> bool {
        (0..self.mdp.n_states()).all(|s| q.get(s, argmax(q.row(s))) <= q.get(s, actions[s]) + self.config.improvement)
    }

    /// Policy iteration for `reward` from `actions`; returns the walker.
    fn policy_iteration(
        &self,
        levels: Vec<usize>,
        reward: Vec<f64>,
        mut actions: Vec<usize>,
    ) -> Result<Walker, TabularError> {
        let n = self.mdp.n_states();
        let mut q = QValues::zeros(n, self.mdp.n_actions());
        for _ in 0..self.config.max_policy_iterations {
            let transfer = transfer_matrix(self.mdp, &actions)?;
            let values: Vec<f64> = (0..n).map(|s| (0..n).map(|k| transfer[(s, k)] * reward[k]).sum()).collect();
            self.q_values(&reward, &values, &mut q);
            let mut stable = true;
            for (s, current) in actions.iter_mut().enumerate() {
                let best = argmax(q.row(s));
                if q.get(s, best) > q.get(s, *current) + self.config.improvement {
                    *current = best;
                    stable = false;
                }
            }
            if stable {
                let log_posterior = self.log_posterior(&reward, &q);
                return Ok(Walker { levels, reward, actions, transfer, values, log_posterior });
            }
        }
        Err(TabularError::NotConverged {
            what: "PolicyWalk policy iteration",
            iterations: self.config.max_policy_iterations,
            change: f64::NAN,
        })
    }
}

/// Runs PolicyWalk on demonstrations (module docs).
pub fn policy_walk(mdp: &Mdp, demos: &[Demo], config: &BirlConfig) -> Result<BirlResult, TabularError> {
    config.validate()?;
    demos::check(mdp, demos)?;
    let n = mdp.n_states();
    let model = Model { mdp, counts: counts(demos, n, mdp.n_actions()), config };
    let mut rng = Pcg64::seed_from_u64(config.seed);
    let levels: Vec<usize> = (0..n).map(|_| rng.random_range(0..config.levels)).collect();
    let reward: Vec<f64> = levels.iter().map(|&i| config.level_value(i)).collect();
    let mut walker = model.policy_iteration(levels, reward, vec![0; n])?;
    let trace_every = (config.samples / 1_000).max(1);
    let mut trace = Vec::new();
    let mut sum = vec![0.0; n];
    let mut kept = 0usize;
    let mut accepted = 0usize;
    let mut policy_updates = 0usize;
    let mut values = vec![0.0; n];
    let mut q = QValues::zeros(n, mdp.n_actions());
    for step in 0..config.samples {
        let k = rng.random_range(0..n);
        let up = rng.random_bool(0.5);
        let level = walker.levels[k];
        let valid = if up { level + 1 < config.levels } else { level > 0 };
        if valid {
            let new_level = if up { level + 1 } else { level - 1 };
            let mut reward = walker.reward.clone();
            reward[k] = config.level_value(new_level);
            let change = reward[k] - walker.reward[k];
            for (s, v) in values.iter_mut().enumerate() {
                *v = walker.values[s] + change * walker.transfer[(s, k)];
            }
            model.q_values(&reward, &values, &mut q);
            let mut levels = walker.levels.clone();
            levels[k] = new_level;
            // Keep the policy (and its transfer matrix) if it is still
            // optimal; otherwise re-plan from it.
            let replanned = if model.is_greedy(&walker.actions, &q) {
                None
            } else {
                policy_updates += 1;
                Some(model.policy_iteration(levels.clone(), reward.clone(), walker.actions.clone())?)
            };
            let log_posterior = match &replanned {
                Some(w) => w.log_posterior,
                None => model.log_posterior(&reward, &q),
            };
            let log_ratio = log_posterior - walker.log_posterior;
            if log_ratio >= 0.0 || rng.random::<f64>() < log_ratio.exp() {
                accepted += 1;
                match replanned {
                    Some(w) => walker = w,
                    None => {
                        walker.levels = levels;
                        walker.reward = reward;
                        std::mem::swap(&mut walker.values, &mut values);
                        walker.log_posterior = log_posterior;
                    }
                }
            }
        }
        if step >= config.burn_in && (step - config.burn_in).is_multiple_of(config.thinning) {
            for (m, r) in sum.iter_mut().zip(&walker.reward) {
                *m += r;
            }
            kept += 1;
        }
        if step % trace_every == 0 {
            trace.push(walker.log_posterior);
        }
    }
    let mean_reward: Vec<f64> = sum.iter().map(|m| m / kept as f64).collect();
    let policy = value_iteration(mdp, &mean_reward, &config.planning)?.policy;
    Ok(BirlResult {
        mean_reward,
        policy,
        acceptance_rate: accepted as f64 / config.samples as f64,
        policy_updates,
        log_posterior_trace: trace,
        trace_every,
    })
}

/// Bayesian IRL as an [`IrlSolver`]: the reward is the posterior mean.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Birl {
    /// Sampler settings.
    pub config: BirlConfig,
}

impl IrlSolver for Birl {
    fn name(&self) -> &'static str {
        "birl"
    }

    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError> {
        let result = policy_walk(problem.mdp, problem.demos, &self.config)?;
        Ok(IrlSolution {
            reward: result.mean_reward,
            weights: None,
            policy: result.policy,
            curves: vec![Curve { name: "log posterior".into(), values: result.log_posterior_trace }],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::demos::DemoConfig;
    use crate::tabular::grid::{Cell, GridWorld};
    use crate::tabular::metrics::policy_loss;
    use crate::tabular::solve::policy_evaluation;

    fn easy() -> (Mdp, Vec<f64>, Vec<Demo>) {
        let goal = Cell { x: 2, y: 2 };
        let grid = GridWorld {
            width: 3,
            height: 3,
            success: 0.9,
            terminal: vec![goal],
            rewards: vec![(goal, 1.0)],
            ..GridWorld::default()
        };
        let mdp = grid.mdp().unwrap();
        let reward = grid.reward();
        let expert = value_iteration(&mdp, &reward, &SolverConfig::default()).unwrap().policy;
        let demos = demos::generate(&mdp, &expert, &DemoConfig { count: 40, max_steps: 30, seed: 1 }).unwrap();
        (mdp, reward, demos)
    }

    fn short() -> BirlConfig {
        BirlConfig { samples: 20_000, burn_in: 5_000, ..BirlConfig::default() }
    }

    #[test]
    fn posterior_mean_policy_is_optimal_on_an_easy_world() {
        let (mdp, reward, demos) = easy();
        for prior in [RewardPrior::Uniform, RewardPrior::Laplace { scale: 0.5 }] {
            let result = policy_walk(&mdp, &demos, &BirlConfig { prior, ..short() }).unwrap();
            let loss = policy_loss(&mdp, &reward, &result.policy, &SolverConfig::default()).unwrap();
            assert!(loss < 1e-9, "{prior:?}: policy loss {loss}");
            assert!(result.acceptance_rate > 0.0 && result.acceptance_rate < 1.0);
            assert!(result.mean_reward.iter().all(|r| r.abs() <= 1.0));
        }
    }

    #[test]
    fn same_seed_same_chain() {
        let (mdp, _, demos) = easy();
        let cfg = BirlConfig { samples: 3_000, burn_in: 1_000, thinning: 7, ..BirlConfig::default() };
        let a = policy_walk(&mdp, &demos, &cfg).unwrap();
        let b = policy_walk(&mdp, &demos, &cfg).unwrap();
        assert_eq!(a, b);
        let c = policy_walk(&mdp, &demos, &BirlConfig { seed: 1, ..cfg }).unwrap();
        assert_ne!(a.mean_reward, c.mean_reward);
    }

    #[test]
    fn incremental_values_match_exact_evaluation() {
        let (mdp, _, demos) = easy();
        let cfg = BirlConfig::default();
        let model = Model { mdp: &mdp, counts: counts(&demos, mdp.n_states(), mdp.n_actions()), config: &cfg };
        let n = mdp.n_states();
        let levels = vec![3; n];
        let reward: Vec<f64> = levels.iter().map(|&i| cfg.level_value(i)).collect();
        let walker = model.policy_iteration(levels, reward.clone(), vec![0; n]).unwrap();
        let mut moved = reward;
        moved[4] += cfg.delta();
        let policy = Policy::Deterministic(walker.actions.clone());
        let exact = policy_evaluation(&mdp, &moved, &policy).unwrap();
        for (s, e) in exact.iter().enumerate() {
            let incremental = walker.values[s] + cfg.delta() * walker.transfer[(s, 4)];
            assert!((incremental - e).abs() < 1e-9);
        }
    }

    #[test]
    fn priors_and_settings() {
        assert_eq!(RewardPrior::Uniform.log_density(0.3, 1.0), 0.0);
        assert!((RewardPrior::Gaussian { std: 2.0 }.log_density(1.0, 1.0) + 0.125).abs() < 1e-12);
        assert!((RewardPrior::Laplace { scale: 0.5 }.log_density(-1.0, 1.0) + 2.0).abs() < 1e-12);
        // Beta(1/2, 1/2) is U-shaped: the ends are more likely than the middle.
        let beta = RewardPrior::Beta { a: 0.5, b: 0.5 };
        assert!(beta.log_density(0.95, 1.0) > beta.log_density(0.0, 1.0));
        let (mdp, _, demos) = easy();
        let bad = BirlConfig { burn_in: 10, samples: 10, ..BirlConfig::default() };
        assert!(matches!(policy_walk(&mdp, &demos, &bad), Err(TabularError::InvalidConfig(_))));
        let bad = BirlConfig { prior: RewardPrior::Gaussian { std: -1.0 }, ..BirlConfig::default() };
        assert!(matches!(policy_walk(&mdp, &demos, &bad), Err(TabularError::InvalidConfig(_))));
    }
}
