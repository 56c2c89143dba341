//! Apprenticeship learning via inverse RL (Abbeel and Ng 2004).
//!
//! Starting from the uniform policy, each iteration picks reward weights
//! `w` that separate the expert's feature expectations `mu_E` from those
//! of the policies found so far, plans the optimal policy for
//! `R = w . phi` and adds its feature expectations. Two ways to pick `w`:
//!
//! * max-margin: `max t s.t. w . mu_E >= w . mu_j + t for all j,
//!   ||w||_2 <= 1`, a second-order-cone program;
//! * projection: `w = mu_E - mu_bar`, where `mu_bar` is the projection of
//!   `mu_E` onto the segment from the previous `mu_bar` to the newest
//!   `mu`, so the distance `||mu_E - mu_bar||` never grows.
//!
//! Both stop once the margin (max-margin) or distance (projection) is at
//! most `epsilon`. The result holds every policy, the mixture weights
//! `lambda` whose mixture matches `mu_E` best (the quadratic program
//! `min ||mu_E - sum_j lambda_j mu_j|| s.t. lambda >= 0, sum lambda = 1`
//! for max-margin, the projection's own weights for projection) and the
//! last policy.

use super::demos;
use super::error::{check_len, TabularError};
use super::features::FeatureMap;
use super::irl::{Curve, IrlProblem, IrlSolution, IrlSolver};
use super::mdp::Mdp;
use super::optim::{OptimConfig, Program};
use super::policy::Policy;
use super::solve::{feature_expectations, value_iteration, SolverConfig};

/// How the reward weights of an iteration are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ApprenticeshipMethod {
    /// The max-margin second-order-cone program.
    MaxMargin,
    /// The projection onto the previous mixture.
    Projection,
}

/// Settings of [`apprenticeship`].
#[derive(Debug, Clone, PartialEq)]
pub struct ApprenticeshipConfig {
    /// Max-margin or projection.
    pub method: ApprenticeshipMethod,
    /// Stop once the margin or distance is at most this.
    pub epsilon: f64,
    /// Give up after this many iterations (policies after the first).
    pub max_iterations: usize,
    /// Planner for the optimal policy of each reward.
    pub planning: SolverConfig,
    /// Settings of the max-margin and mixture programs.
    pub solver: OptimConfig,
}

impl Default for ApprenticeshipConfig {
    fn default() -> Self {
        Self {
            method: ApprenticeshipMethod::Projection,
            epsilon: 0.01,
            max_iterations: 100,
            planning: SolverConfig::default(),
            solver: OptimConfig::default(),
        }
    }
}

/// One iteration of [`apprenticeship`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ApprenticeshipIteration {
    /// 1-based iteration number.
    pub iteration: usize,
    /// The margin `t_i` (max-margin) or distance `||mu_E - mu_bar||`
    /// (projection) before the policy of this iteration was added.
    pub margin: f64,
    /// `||mu_E - mu||` of the best mixture of the policies so far.
    pub mixture_distance: f64,
    /// The reward weights `w_i` (unit length for max-margin).
    pub weights: Vec<f64>,
}

/// What [`apprenticeship`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct ApprenticeshipResult {
    /// Every policy, the uniform start policy first.
    pub policies: Vec<Policy>,
    /// Their feature expectations.
    pub feature_expectations: Vec<Vec<f64>>,
    /// Mixture weights over `policies` (sum 1).
    pub mixture: Vec<f64>,
    /// Per-iteration margins and weights.
    pub iterations: Vec<ApprenticeshipIteration>,
    /// The reward weights each policy after the first was planned for.
    pub policy_weights: Vec<Vec<f64>>,
    /// True if the margin fell to `epsilon` or below.
    pub converged: bool,
}

impl ApprenticeshipResult {
    /// The last policy found.
    pub fn last_policy(&self) -> &Policy {
        // `apprenticeship` always stores the start policy.
        &self.policies[self.policies.len() - 1]
    }

    /// The reward weights the last policy was planned for (`None` if no
    /// iteration planned one). The weights of a final, converged iteration
    /// are only the residual `mu_E - mu` and plan nothing.
    pub fn last_weights(&self) -> Option<&[f64]> {
        self.policy_weights.last().map(Vec::as_slice)
    }

    /// Feature expectations of the mixture, `sum_j lambda_j mu_j`.
    pub fn mixture_expectations(&self) -> Vec<f64> {
        mix(&self.feature_expectations, &self.mixture)
    }
}

fn mix(mus: &[Vec<f64>], lambda: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; mus.first().map_or(0, Vec::len)];
    for (mu, &l) in mus.iter().zip(lambda) {
        for (o, m) in out.iter_mut().zip(mu) {
            *o += l * m;
        }
    }
    out
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// The max-margin program over the feature expectations found so far:
/// returns `(t, w)`.
fn max_margin_weights(expert: &[f64], mus: &[Vec<f64>], solver: &OptimConfig) -> Result<(f64, Vec<f64>), TabularError> {
    let d = expert.len();
    let t = d;
    let mut p = Program::new(d + 1);
    p.add_linear(t, -1.0)?;
    for mu in mus {
        let mut terms: Vec<(usize, f64)> = (0..d).map(|k| (k, expert[k] - mu[k])).collect();
        terms.push((t, -1.0));
        p.ge(&terms, 0.0)?;
    }
    let w_vars: Vec<usize> = (0..d).collect();
    p.norm_le_const(&w_vars, 1.0)?;
    let s = p.solve(solver)?;
    Ok((s.x[t], s.x[..d].to_vec()))
}

/// The mixture weights of the point of the hull of `mus` closest to
/// `expert` (a quadratic program over the simplex).
pub fn closest_mixture(expert: &[f64], mus: &[Vec<f64>], solver: &OptimConfig) -> Result<Vec<f64>, TabularError> {
    let k = mus.len();
    let mut p = Program::new(k);
    // ||mu_E - M lambda||^2 = lambda' G lambda - 2 (M' mu_E)' lambda + const.
    for i in 0..k {
        for j in i..k {
            let g: f64 = mus[i].iter().zip(&mus[j]).map(|(a, b)| a * b).sum();
            p.add_quadratic(i, j, if i == j { g } else { 2.0 * g })?;
        }
        let c: f64 = mus[i].iter().zip(expert).map(|(a, b)| a * b).sum();
        p.add_linear(i, -2.0 * c)?;
        p.ge(&[(i, 1.0)], 0.0)?;
    }
    let ones: Vec<(usize, f64)> = (0..k).map(|i| (i, 1.0)).collect();
    p.eq(&ones, 1.0)?;
    let s = p.solve(solver)?;
    // Interior-point solutions sit a hair inside the simplex.
    let clipped: Vec<f64> = s.x.iter().map(|l| l.max(0.0)).collect();
    let sum: f64 = clipped.iter().sum();
    Ok(clipped.iter().map(|l| l / sum).collect())
}

/// Runs apprenticeship learning (module docs) from the expert's feature
/// expectations `expert_mu`.
pub fn apprenticeship(
    mdp: &Mdp,
    features: &FeatureMap,
    expert_mu: &[f64],
    config: &ApprenticeshipConfig,
) -> Result<ApprenticeshipResult, TabularError> {
    features.check_states(mdp.n_states())?;
    check_len("expert feature expectations", features.n_features(), expert_mu.len())?;
    if !(config.epsilon.is_finite() && config.epsilon >= 0.0) {
        return Err(TabularError::InvalidConfig(format!("epsilon must be non-negative, got {}", config.epsilon)));
    }
    let start = Policy::uniform(mdp.n_states(), mdp.n_actions());
    let mu0 = feature_expectations(mdp, &start, features, &config.planning)?;
    let mut policies = vec![start];
    let mut mus = vec![mu0.clone()];
    // The projection's running mixture and its weights.
    let mut mu_bar = mu0;
    let mut lambda = vec![1.0];
    let mut iterations = Vec::new();
    let mut policy_weights = Vec::new();
    let mut converged = false;
    for iteration in 1..=config.max_iterations + 1 {
        let (margin, weights) = match config.method {
            ApprenticeshipMethod::MaxMargin => max_margin_weights(expert_mu, &mus, &config.solver)?,
            ApprenticeshipMethod::Projection => {
                let w: Vec<f64> = expert_mu.iter().zip(&mu_bar).map(|(e, b)| e - b).collect();
                (distance(expert_mu, &mu_bar), w)
            }
        };
        let mixture_distance = match config.method {
            ApprenticeshipMethod::MaxMargin => {
                let l = closest_mixture(expert_mu, &mus, &config.solver)?;
                let d = distance(expert_mu, &mix(&mus, &l));
                lambda = l;
                d
            }
            ApprenticeshipMethod::Projection => distance(expert_mu, &mu_bar),
        };
        iterations.push(ApprenticeshipIteration { iteration, margin, mixture_distance, weights: weights.clone() });
        if margin <= config.epsilon {
            converged = true;
            break;
        }
        if iteration > config.max_iterations {
            break;
        }
        let reward = features.reward(&weights)?;
        let policy = value_iteration(mdp, &reward, &config.planning)?.policy;
        let mu = feature_expectations(mdp, &policy, features, &config.planning)?;
        if config.method == ApprenticeshipMethod::Projection {
            // Project mu_E onto the segment [mu_bar, mu].
            let step: Vec<f64> = mu.iter().zip(&mu_bar).map(|(m, b)| m - b).collect();
            let len2: f64 = step.iter().map(|x| x * x).sum();
            let beta = if len2 > 0.0 {
                let along: f64 = step.iter().zip(expert_mu.iter().zip(&mu_bar)).map(|(s, (e, b))| s * (e - b)).sum();
                (along / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            for (b, s) in mu_bar.iter_mut().zip(&step) {
                *b += beta * s;
            }
            for l in &mut lambda {
                *l *= 1.0 - beta;
            }
            lambda.push(beta);
        }
        policies.push(policy);
        policy_weights.push(weights);
        mus.push(mu);
    }
    Ok(ApprenticeshipResult {
        policies,
        feature_expectations: mus,
        mixture: lambda,
        iterations,
        policy_weights,
        converged,
    })
}

/// Apprenticeship learning as an [`IrlSolver`]: `mu_E` comes from the
/// demonstrations; the reward is that of the last weights and the policy
/// the last one found (the mixture is in [`apprenticeship`]'s result).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Apprenticeship {
    /// Settings.
    pub config: ApprenticeshipConfig,
}

impl IrlSolver for Apprenticeship {
    fn name(&self) -> &'static str {
        match self.config.method {
            ApprenticeshipMethod::MaxMargin => "max-margin",
            ApprenticeshipMethod::Projection => "projection",
        }
    }

    fn fit(&self, problem: &IrlProblem) -> Result<IrlSolution, TabularError> {
        let expert_mu = demos::feature_expectations(problem.demos, problem.features, problem.mdp.gamma())?;
        let result = apprenticeship(problem.mdp, problem.features, &expert_mu, &self.config)?;
        let weights = result.last_weights().map_or_else(|| vec![0.0; expert_mu.len()], <[f64]>::to_vec);
        Ok(IrlSolution {
            reward: problem.features.reward(&weights)?,
            weights: Some(weights),
            policy: result.last_policy().clone(),
            curves: vec![
                Curve { name: "margin".into(), values: result.iterations.iter().map(|it| it.margin).collect() },
                Curve {
                    name: "mixture distance".into(),
                    values: result.iterations.iter().map(|it| it.mixture_distance).collect(),
                },
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::grid::{GridWorld, SlipModel};
    use crate::tabular::metrics::policy_loss;

    /// The max-margin test world: 5x5, 30% random moves, goal top right.
    fn world() -> (Mdp, Vec<f64>, FeatureMap) {
        let grid = GridWorld { success: 0.7, slip: SlipModel::UniformRandom, ..GridWorld::default() };
        (grid.mdp().unwrap(), grid.reward(), FeatureMap::one_hot(grid.n_states()))
    }

    fn expert_mu(mdp: &Mdp, reward: &[f64], features: &FeatureMap) -> Vec<f64> {
        let cfg = SolverConfig::default();
        let expert = value_iteration(mdp, reward, &cfg).unwrap().policy;
        feature_expectations(mdp, &expert, features, &cfg).unwrap()
    }

    #[test]
    fn max_margin_reaches_epsilon_and_its_mixture_matches_the_expert() {
        let (mdp, reward, features) = world();
        let mu_e = expert_mu(&mdp, &reward, &features);
        let cfg = ApprenticeshipConfig { method: ApprenticeshipMethod::MaxMargin, ..ApprenticeshipConfig::default() };
        let result = apprenticeship(&mdp, &features, &mu_e, &cfg).unwrap();
        assert!(result.converged, "{:?}", result.iterations.iter().map(|i| i.margin).collect::<Vec<_>>());
        // Each iteration adds a constraint, so the margin never grows.
        let t: Vec<f64> = result.iterations.iter().map(|it| it.margin).collect();
        assert!(t.windows(2).all(|w| w[1] <= w[0] + 1e-7), "{t:?}");
        let sum: f64 = result.mixture.iter().sum();
        assert!((sum - 1.0).abs() < 1e-9 && result.mixture.iter().all(|&l| l >= 0.0));
        assert!(distance(&mu_e, &result.mixture_expectations()) <= cfg.epsilon + 1e-6);
        let loss = policy_loss(&mdp, &reward, result.last_policy(), &cfg.planning).unwrap();
        assert!(loss < 0.05, "last policy loses {loss}");
    }

    #[test]
    fn projection_distance_never_grows_and_weights_track_the_mixture() {
        let (mdp, reward, features) = world();
        let mu_e = expert_mu(&mdp, &reward, &features);
        let cfg = ApprenticeshipConfig { epsilon: 1e-3, max_iterations: 40, ..ApprenticeshipConfig::default() };
        let result = apprenticeship(&mdp, &features, &mu_e, &cfg).unwrap();
        let d: Vec<f64> = result.iterations.iter().map(|it| it.margin).collect();
        assert!(d.windows(2).all(|w| w[1] <= w[0] + 1e-12), "{d:?}");
        assert!(d[d.len() - 1] < d[0] / 10.0, "{d:?}");
        // The weights reproduce the projection's running point.
        let last = &result.iterations[result.iterations.len() - 1];
        let mixed = result.mixture_expectations();
        assert!((distance(&mu_e, &mixed) - last.margin).abs() < 1e-9);
    }

    #[test]
    fn closest_mixture_of_two_points_is_the_projection() {
        let mus = vec![vec![0.0, 0.0], vec![2.0, 0.0]];
        let l = closest_mixture(&[0.5, 1.0], &mus, &OptimConfig::default()).unwrap();
        assert!((l[0] - 0.75).abs() < 1e-6 && (l[1] - 0.25).abs() < 1e-6, "{l:?}");
    }

    #[test]
    fn rejects_mismatched_expectations() {
        let (mdp, _, features) = world();
        let err = apprenticeship(&mdp, &features, &[0.0; 3], &ApprenticeshipConfig::default()).unwrap_err();
        assert!(matches!(err, TabularError::Length { .. }));
    }
}
