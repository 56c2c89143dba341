//! Discounted feature expectations `f = E[sum_t gamma^t phi(s_t, a_t)]`: of the
//! demonstrations (averaged over demonstrations) and of a policy
//! (Monte-Carlo over rollouts from the start distribution, in parallel).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::config::EpisodeStart;
use super::demonstrations::Demonstrations;
use super::features::RewardFeatures;
use crate::actions::Action;
use crate::geometry::{Point, Route};
use crate::learners::policy::Softmax;
use crate::learners::rollout::{run_policy_episode, EpisodeRecorder};
use crate::learners::{EpisodeStats, Evaluation};
use crate::qfunction::QFunction;
use crate::scenario::Scenario;
use crate::seeds::episode_seed;
use crate::world::{AgentState, Env, PaceModel, StateVector, WorldSpec};

/// Discount weight below which further states add nothing measurable to an
/// expectation; rollouts stop computing features there (they still run to
/// the end for success and route statistics).
pub const DISCOUNT_CUTOFF: f64 = 1e-6;

/// Mean discounted feature vector with its standard error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureExpectations {
    /// Mean over samples, per feature.
    pub mean: Vec<f64>,
    /// Standard error of the mean, per feature.
    pub std_error: Vec<f64>,
    /// Number of samples (demonstrations or rollouts).
    pub samples: usize,
}

impl FeatureExpectations {
    /// Mean and standard error of per-episode vectors.
    pub fn from_episodes(per_episode: &[Vec<f64>]) -> Self {
        let n = per_episode.len();
        let dims = per_episode.first().map_or(0, Vec::len);
        let mut mean = vec![0.0; dims];
        for f in per_episode {
            for (m, v) in mean.iter_mut().zip(f) {
                *m += v / n as f64;
            }
        }
        let mut std_error = vec![0.0; dims];
        if n > 1 {
            for f in per_episode {
                for ((s, v), m) in std_error.iter_mut().zip(f).zip(&mean) {
                    *s += (v - m).powi(2) / (n - 1) as f64;
                }
            }
            for s in std_error.iter_mut() {
                *s = (*s / n as f64).sqrt();
            }
        }
        Self { mean, std_error, samples: n }
    }

    /// f_demo: the discounted feature sums of each demonstration's steps
    /// (its states with the actions that explain them), averaged over
    /// demonstrations.
    pub fn of_demonstrations(demos: &Demonstrations, features: &RewardFeatures, gamma: f64) -> Self {
        let per: Vec<Vec<f64>> = demos
            .demos
            .iter()
            .map(|demo| {
                let mut sum = DiscountedSum::new(features, gamma);
                for (state, action) in demo.states_with_actions() {
                    sum.push(state, action);
                }
                if demo.reached_goal {
                    sum.reach_goal();
                }
                sum.finish()
            })
            .collect();
        Self::from_episodes(&per)
    }

    /// Euclidean norm of `self.mean - other.mean`.
    pub fn distance(&self, other: &Self) -> f64 {
        self.mean.iter().zip(&other.mean).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()
    }

    /// Norm of the standard-error vector (the Monte-Carlo noise of the
    /// gradient f_demo - f_pi).
    pub fn std_error_norm(&self) -> f64 {
        self.std_error.iter().map(|s| s * s).sum::<f64>().sqrt()
    }
}

/// `sum_t gamma^t phi(s_t, a_t)`, accumulated one step at a time (states
/// whose weight has fallen below [`DISCOUNT_CUTOFF`] add nothing).
#[derive(Debug, Clone)]
pub struct DiscountedSum<'a> {
    features: &'a RewardFeatures,
    gamma: f64,
    weight: f64,
    phi: Vec<f64>,
    sum: Vec<f64>,
}

impl<'a> DiscountedSum<'a> {
    /// An empty sum of `features` discounted by `gamma` per step.
    pub fn new(features: &'a RewardFeatures, gamma: f64) -> Self {
        Self { features, gamma, weight: 1.0, phi: vec![0.0; features.len()], sum: vec![0.0; features.len()] }
    }

    /// Adds the next state with the action taken in it (`None`: not known).
    #[inline]
    pub fn push(&mut self, state: &StateVector, action: Option<Action>) {
        if self.weight >= DISCOUNT_CUTOFF {
            self.features.phi_into(state, action, &mut self.phi);
            for (acc, p) in self.sum.iter_mut().zip(&self.phi) {
                *acc += self.weight * p;
            }
            self.weight *= self.gamma;
        }
    }

    /// Marks that the last step pushed reached the goal: the goal feature
    /// (if any) gets the discounted time spent there afterwards,
    /// `gamma^(t+1) / (1 - gamma)` for last step `t`.
    pub fn reach_goal(&mut self) {
        if let Some(goal) = self.features.goal_index() {
            self.sum[goal] += self.weight / (1.0 - self.gamma);
        }
    }

    /// The sum.
    pub fn finish(self) -> Vec<f64> {
        self.sum
    }
}

/// `sum_t gamma^t phi(s_t, a_t)` over a sequence of steps.
pub fn discounted_sum<'a>(
    steps: impl Iterator<Item = (&'a StateVector, Option<Action>)>,
    features: &RewardFeatures,
    gamma: f64,
) -> Vec<f64> {
    let mut sum = DiscountedSum::new(features, gamma);
    steps.for_each(|(s, a)| sum.push(s, a));
    sum.finish()
}

/// Where IRL's episodes run: the scenario's world with the start
/// distribution of the run's [`EpisodeStart`], and its routes.
#[derive(Debug, Clone)]
pub struct EpisodeWorld {
    /// The world, its start distribution chosen.
    pub world: WorldSpec,
    /// The scenario's routes, for the route shares.
    pub routes: Vec<Route>,
}

impl EpisodeWorld {
    /// `scenario`'s world, starting as `start` says: from its start rule,
    /// or from the first states of `demos` (the rule when they have none).
    pub fn new(scenario: &Scenario, start: EpisodeStart, demos: &Demonstrations) -> Self {
        let world = match start {
            EpisodeStart::Scenario => scenario.world(),
            EpisodeStart::Demonstrated => scenario.world().starting_from(&demos.starts()),
        };
        Self { world, routes: scenario.routes() }
    }

    /// This world with its walkers keeping a pace drawn from `pace` (see
    /// [`WorldSpec::with_pace`]).
    pub fn with_pace(mut self, pace: Option<&PaceModel>) -> Self {
        self.world = self.world.with_pace(pace);
        self
    }
}

/// A policy's feature expectations and its behaviour statistics, from the
/// same rollouts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyEstimate {
    /// f_pi with its standard error.
    pub expectations: FeatureExpectations,
    /// Success, path, wall contacts and route shares of the rollouts.
    pub evaluation: Evaluation,
    /// Where the rollouts that did not reach the goal stood when their
    /// episodes ran out, in rollout order.
    #[serde(skip)]
    pub stuck: Vec<AgentState>,
    /// The paths of the rollouts that reached the goal (through their first
    /// position in it), in rollout order.
    #[serde(skip)]
    pub arrived_paths: Vec<Vec<Point>>,
}

/// How a rollout of [`estimate_policy`] ended: in the goal, with the path
/// it walked, or short of it, where it stood.
enum RolloutEnd {
    Arrived(Vec<Point>),
    Stuck(AgentState),
}

/// Runs `rollouts` episodes of the soft policy of `q` (temperature
/// `temperature`) from the start distribution of `world`, in parallel
/// over rayon's threads. Rollout `i` uses its own seed derived from
/// `seed` and `i`, and results are combined in index order, so the
/// estimate is the same whatever the number of threads.
pub fn estimate_policy(
    world: &EpisodeWorld,
    q: &QFunction,
    temperature: f64,
    features: &RewardFeatures,
    gamma: f64,
    rollouts: u64,
    seed: u64,
) -> PolicyEstimate {
    let routes = &world.routes;
    let policy = Softmax { temperature };
    let results: Vec<(EpisodeStats, Vec<f64>, RolloutEnd)> = (0..rollouts)
        .into_par_iter()
        .map_init(
            || (Env::new(&world.world), EpisodeRecorder::path_only()),
            |(env, recorder), i| {
                let mut sum = DiscountedSum::new(features, gamma);
                let stats = run_policy_episode(
                    env,
                    q,
                    &policy,
                    i,
                    episode_seed(seed, i),
                    routes,
                    recorder,
                    &mut |state, action| sum.push(state, Some(action)),
                );
                let end = if stats.reached_goal() {
                    sum.reach_goal();
                    RolloutEnd::Arrived(recorder.path().to_vec())
                } else {
                    RolloutEnd::Stuck(*env.agent())
                };
                (stats, sum.finish(), end)
            },
        )
        .collect();
    let mut stats = Vec::with_capacity(results.len());
    let mut sums = Vec::with_capacity(results.len());
    let mut stuck = Vec::new();
    let mut arrived_paths = Vec::new();
    for (episode, sum, end) in results {
        stats.push(episode);
        sums.push(sum);
        match end {
            RolloutEnd::Arrived(path) => arrived_paths.push(path),
            RolloutEnd::Stuck(stood) => stuck.push(stood),
        }
    }
    PolicyEstimate {
        expectations: FeatureExpectations::from_episodes(&sums),
        evaluation: Evaluation::from_stats(&stats, routes),
        stuck,
        arrived_paths,
    }
}
