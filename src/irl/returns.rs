//! The learned reward's verdict on each demonstrated walk: its discounted
//! return `theta . f(walk)` beside the returns of the learned pedestrian's
//! own walks from that walk's start.
//!
//! IRL matches the mean of `f` over the demonstrations (f_demo) against the
//! policy's (f_pi), so on average the two returns agree once it has
//! converged; walk by walk they tell two failures apart. A real walk the
//! reward rates above the pedestrian's walks from its start is one the
//! forward learner did not find: the policy falls short of its reward. A
//! real walk rated below them is one the reward does not prefer to the
//! pedestrian's way from there: the reward falls short of the walk.
//! Returns leave out the soft policy's entropy, which it trades against
//! reward, so a soft-optimal policy's walks score somewhat below the best
//! walk from their start.

use rayon::prelude::*;
use serde::Serialize;

use super::demonstrations::{Demonstration, Demonstrations};
use super::expectations::{DiscountedSum, EpisodeWorld};
use super::features::RewardFeatures;
use super::likelihood::log_likelihood;
use super::model::{LearnedPolicy, LearnedReward};
use super::IrlError;
use crate::actions::Action;
use crate::analysis::compare::Stats;
use crate::geometry::Point;
use crate::learners::rollout::{run_policy_episode, EpisodeRecorder};
use crate::seeds::{episode_seed, mix64};
use crate::world::{Env, StateVector};

/// Rollouts from each demonstrated start by default.
pub const DEFAULT_ROLLOUTS_PER_START: u64 = 20;

/// Salt of the per-start seed streams.
const START_STREAM: u64 = 0x7e70_a115;

/// How the pedestrian's walks are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReturnsConfig {
    /// Rollouts of the learned policy from each demonstrated start.
    pub rollouts_per_start: u64,
    /// Seed of their pace draws and choices.
    pub seed: u64,
}

impl Default for ReturnsConfig {
    fn default() -> Self {
        Self { rollouts_per_start: DEFAULT_ROLLOUTS_PER_START, seed: 0 }
    }
}

impl ReturnsConfig {
    /// These settings with `rollouts` rollouts per start.
    pub fn rollouts_per_start(mut self, rollouts: u64) -> Self {
        self.rollouts_per_start = rollouts;
        self
    }

    /// These settings drawing with `seed`.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
}

/// A return split by what its features price: where the walker is (the
/// RBFs), how long the walk takes (the bias, the goal feature and the goal
/// bonus), how it changes speed and heading (the action features), how
/// close it comes to walls (the wall and contact features) and how fast it
/// walks (the speed bands).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ReturnParts {
    /// The RBFs of the state.
    pub places: f64,
    /// Bias, goal feature and goal bonus.
    pub time: f64,
    /// Speed and heading changes.
    pub actions: f64,
    /// Wall proximity and contact.
    pub walls: f64,
    /// Speed bands.
    pub speeds: f64,
}

/// Reads one part of a [`ReturnParts`].
type PartField = fn(&ReturnParts) -> f64;

/// Each part's name and field, in the order of the fields.
const PARTS: [(&str, PartField); 5] = [
    ("places", |p| p.places),
    ("time", |p| p.time),
    ("actions", |p| p.actions),
    ("walls", |p| p.walls),
    ("speeds", |p| p.speeds),
];

impl ReturnParts {
    /// The parts from their values, in the order of [`PARTS`].
    fn from_values([places, time, actions, walls, speeds]: [f64; PARTS.len()]) -> Self {
        Self { places, time, actions, walls, speeds }
    }

    /// The whole return.
    pub fn total(&self) -> f64 {
        PARTS.iter().map(|(_, field)| field(self)).sum()
    }

    /// `theta_i f_i` of every feature, each added to its part.
    fn of(features: &RewardFeatures, theta: &[f64], f: &[f64]) -> Self {
        let mut parts = Self::default();
        let places = features.prototypes.len();
        let actions = features.action_indices();
        let speeds = features.speed_band_indices();
        for (i, value) in f.iter().zip(theta).map(|(f, t)| f * t).enumerate() {
            let part = if i < places {
                &mut parts.places
            } else if actions.contains(&i) {
                &mut parts.actions
            } else if speeds.contains(&i) {
                &mut parts.speeds
            } else if Some(i) == features.wall_index() || Some(i) == features.contact_index() {
                &mut parts.walls
            } else {
                // The bias and the goal feature.
                &mut parts.time
            };
            *part += value;
        }
        parts
    }

    /// The mean of `parts` part by part (zero for none).
    fn mean(parts: &[Self]) -> Self {
        let n = parts.len().max(1) as f64;
        Self::from_values(PARTS.map(|(_, field)| parts.iter().map(field).sum::<f64>() / n))
    }

    /// `self - other`, part by part.
    pub fn less(&self, other: &Self) -> Self {
        Self::from_values(PARTS.map(|(_, field)| field(self) - field(other)))
    }

    /// The parts with their names, in the order of the fields.
    pub fn named(&self) -> [(&'static str, f64); PARTS.len()] {
        PARTS.map(|(name, field)| (name, field(self)))
    }
}

/// One demonstrated walk's return and the pedestrian's from its start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WalkReturns {
    /// The recorded trajectory's id.
    pub trajectory_id: u64,
    /// Where it started.
    pub start: Point,
    /// Whether the fit held it out.
    pub held_out: bool,
    /// Its steps (actions).
    pub steps: usize,
    /// Whether it reached the goal.
    pub reached_goal: bool,
    /// `theta . f(walk)` of the real walk, as its walker senses it.
    pub real: f64,
    /// The real walk's return by part.
    pub real_parts: ReturnParts,
    /// The mean of the pedestrian's returns by part.
    pub policy_parts: ReturnParts,
    /// The pedestrian's returns from the same start.
    pub policy: Stats,
    /// Share of the pedestrian's walks from there that reach the goal.
    pub policy_arrival: f64,
    /// Share of the pedestrian's walks whose return is at least the real
    /// walk's.
    pub policy_at_least_real: f64,
    /// Mean log-likelihood per step of the walk's actions under the
    /// learned policy at its own temperature (`None` without actions).
    pub log_likelihood_per_step: Option<f64>,
}

impl WalkReturns {
    /// The real walk's return less the mean of the pedestrian's: positive
    /// when the reward prefers the real walk.
    pub fn gap(&self) -> f64 {
        self.real - self.policy.mean
    }
}

/// Every demonstrated walk's return against the pedestrian's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReturnComparison {
    /// Iteration of the reward and policy.
    pub iteration: u32,
    /// Discount of the returns.
    pub gamma: f64,
    /// Temperature the policy acts at.
    pub temperature: f64,
    /// How the pedestrian's walks were drawn.
    pub config: ReturnsConfig,
    /// One entry per demonstration, in replay order.
    pub walks: Vec<WalkReturns>,
}

impl ReturnComparison {
    /// Walks the reward rates above the mean of the pedestrian's walks
    /// from their start.
    pub fn real_preferred(&self) -> usize {
        self.walks.iter().filter(|w| w.gap() > 0.0).count()
    }

    /// Statistics of [`WalkReturns::gap`] over the walks.
    pub fn gaps(&self) -> Option<Stats> {
        Stats::of(self.walks.iter().map(WalkReturns::gap))
    }

    /// The median over the walks of each part of the gap (`None` without
    /// walks).
    pub fn median_gap_parts(&self) -> Option<ReturnParts> {
        let gaps: Vec<ReturnParts> = self.walks.iter().map(|w| w.real_parts.less(&w.policy_parts)).collect();
        let mut medians = [0.0; PARTS.len()];
        for (median, (_, field)) in medians.iter_mut().zip(PARTS) {
            *median = Stats::of(gaps.iter().map(field))?.median;
        }
        Some(ReturnParts::from_values(medians))
    }
}

/// The discounted return of one walk under `reward`: `theta . f` with the
/// goal feature's time in the goal when it arrives, plus the goal bonus
/// on its arriving step, as Soft Q-learning pays it.
struct WalkReturn<'a> {
    reward: &'a LearnedReward,
    sum: DiscountedSum<'a>,
    gamma: f64,
    steps: usize,
}

impl<'a> WalkReturn<'a> {
    fn new(reward: &'a LearnedReward, gamma: f64) -> Self {
        Self { reward, sum: DiscountedSum::new(&reward.features, gamma), gamma, steps: 0 }
    }

    fn push(&mut self, state: &StateVector, action: Option<Action>) {
        self.sum.push(state, action);
        self.steps += 1;
    }

    fn finish(mut self, reached_goal: bool) -> ReturnParts {
        let bonus = match (reached_goal, self.steps.checked_sub(1)) {
            (true, Some(last)) => {
                self.sum.reach_goal();
                self.reward.goal_bonus * self.gamma.powi(i32::try_from(last).unwrap_or(i32::MAX))
            }
            _ => 0.0,
        };
        let f = self.sum.finish();
        let mut parts = ReturnParts::of(&self.reward.features, &self.reward.theta.0, &f);
        parts.time += bonus;
        parts
    }
}

/// Each demonstration of `demos` (plain, as replayed; `held_out` the
/// positions the fit held out) rated by `reward` against
/// `config.rollouts_per_start` walks of `policy` from its start in
/// `world`, each walker drawing a pace as the policy's walkers do.
pub fn compare_returns(
    world: &EpisodeWorld,
    policy: &LearnedPolicy,
    reward: &LearnedReward,
    demos: &Demonstrations,
    held_out: &[usize],
    gamma: f64,
    config: ReturnsConfig,
) -> Result<ReturnComparison, IrlError> {
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(IrlError::Config(format!("the discount must lie in (0, 1), got {gamma}")));
    }
    if config.rollouts_per_start == 0 {
        return Err(IrlError::Config("at least one rollout per start is needed".into()));
    }
    if demos.demos.iter().all(|d| d.start.is_none()) {
        return Err(IrlError::NoDemonstrations);
    }
    let pace = policy.settings.pace.as_ref();
    let temperature = policy.settings.temperature;
    let walks: Vec<WalkReturns> = demos
        .demos
        .par_iter()
        .enumerate()
        .filter_map(|(index, plain)| {
            let start = plain.start?;
            let demo = pace.map_or_else(|| plain.clone(), |p| plain.sensed_by(p));
            let real_parts = demonstrated_return(&demo, reward, gamma);
            let real = real_parts.total();
            let from_start = world.world.clone().starting_from(&[start]).with_pace(pace);
            let mut env = Env::new(&from_start);
            let mut recorder = EpisodeRecorder::path_only();
            let seed = mix64(config.seed ^ START_STREAM ^ index as u64);
            let mut arrived = 0usize;
            let parts: Vec<ReturnParts> = (0..config.rollouts_per_start)
                .map(|i| {
                    let mut walk = WalkReturn::new(reward, gamma);
                    let stats = run_policy_episode(
                        &mut env,
                        &policy.q,
                        &policy.policy(),
                        i,
                        episode_seed(seed, i),
                        &world.routes,
                        &mut recorder,
                        &mut |s, a| walk.push(s, Some(a)),
                    );
                    arrived += usize::from(stats.reached_goal());
                    walk.finish(stats.reached_goal())
                })
                .collect();
            let returns: Vec<f64> = parts.iter().map(ReturnParts::total).collect();
            let policy_stats = Stats::of(returns.iter().copied())?;
            let at_least = returns.iter().filter(|&&g| g >= real).count();
            let one = Demonstrations { demos: vec![demo] };
            let likelihood = log_likelihood(&policy.q, temperature, &one).map(|l| l.per_step);
            let demo = &one.demos[0];
            Some(WalkReturns {
                trajectory_id: demo.trajectory_id,
                start: start.position,
                held_out: held_out.contains(&index),
                steps: demo.actions.len(),
                reached_goal: demo.reached_goal,
                real,
                real_parts,
                policy_parts: ReturnParts::mean(&parts),
                policy: policy_stats,
                policy_arrival: arrived as f64 / returns.len() as f64,
                policy_at_least_real: at_least as f64 / returns.len() as f64,
                log_likelihood_per_step: likelihood,
            })
        })
        .collect();
    Ok(ReturnComparison { iteration: reward.iteration, gamma, temperature, config, walks })
}

/// `theta . f(demo)` of a demonstration as sensed, summed as f_demo sums
/// it (every state, with its action where one explains it), its last step
/// paid the arrival when it reaches the goal.
fn demonstrated_return(demo: &Demonstration, reward: &LearnedReward, gamma: f64) -> ReturnParts {
    let mut walk = WalkReturn::new(reward, gamma);
    for (state, action) in demo.states_with_actions() {
        walk.push(state, action);
    }
    walk.finish(demo.reached_goal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::features::RewardWeights;
    use crate::irl::prototypes::{PrototypeConfig, Prototypes};

    /// One far-away RBF (feature 0, reading about 0), the bias (1) and the
    /// goal feature (2).
    fn reward_with(bias: f64, goal: f64, goal_bonus: f64) -> LearnedReward {
        let far = StateVector::new(50.0, 3.0, 500.0);
        let near = StateVector::new(51.0, 3.1, 510.0);
        let prototypes = Prototypes::fit(&[far, near], &PrototypeConfig { count: 1, ..PrototypeConfig::default() })
            .expect("two states, one prototype");
        let features = RewardFeatures::new(prototypes, Some(0.01), true).with_goal_feature(true);
        LearnedReward { iteration: 0, features, theta: RewardWeights(vec![7.0, bias, goal]), goal_bonus }
    }

    fn walk(steps: usize, reached_goal: bool) -> Demonstration {
        Demonstration {
            states: vec![StateVector::new(1.0, 0.0, 5.0); steps],
            actions: vec![Action::KEEP; steps],
            reached_goal,
            ..Demonstration::default()
        }
    }

    #[test]
    fn a_walks_return_is_its_discounted_reward_with_the_time_in_the_goal_and_the_bonus() {
        let gamma: f64 = 0.9;
        let (bias, goal, bonus) = (-0.5, 2.0, 3.0);
        let reward = reward_with(bias, goal, bonus);
        let n = 4;
        let steps = (1.0 - gamma.powi(n)) / (1.0 - gamma);
        let arrived = bias * steps + goal * gamma.powi(n) / (1.0 - gamma) + bonus * gamma.powi(n - 1);
        let parts = demonstrated_return(&walk(4, true), &reward, gamma);
        let got = parts.total();
        assert!((got - arrived).abs() < 1e-9, "{got} against {arrived}");
        // All of it is time: the one RBF reads about 0 this far away.
        assert!((parts.time - arrived).abs() < 1e-9 && parts.places.abs() < 1e-9, "{parts:?}");
        // Short of the goal: neither the time in the goal nor the bonus.
        let got = demonstrated_return(&walk(4, false), &reward, gamma).total();
        assert!((got - bias * steps).abs() < 1e-9, "{got} against {}", bias * steps);
        // Arriving sooner is worth more when staying in the goal pays.
        assert!(demonstrated_return(&walk(2, true), &reward, gamma).total() > arrived);
    }

    #[test]
    fn the_gap_is_the_real_return_less_the_pedestrians_mean() {
        let policy = Stats::of([1.0, 2.0, 6.0]).expect("values");
        let walk = WalkReturns {
            trajectory_id: 3,
            start: [0.0, 0.0],
            held_out: false,
            steps: 4,
            reached_goal: true,
            real: 5.0,
            real_parts: ReturnParts { places: 4.0, time: 1.0, ..ReturnParts::default() },
            policy_parts: ReturnParts { places: 1.0, time: 2.0, ..ReturnParts::default() },
            policy,
            policy_arrival: 1.0,
            policy_at_least_real: 1.0 / 3.0,
            log_likelihood_per_step: None,
        };
        assert!((walk.gap() - 2.0).abs() < 1e-12);
        let comparison = ReturnComparison {
            iteration: 0,
            gamma: 0.9,
            temperature: 1.0,
            config: ReturnsConfig::default(),
            walks: vec![walk.clone(), WalkReturns { real: 0.0, real_parts: ReturnParts::default(), ..walk }],
        };
        assert_eq!(comparison.real_preferred(), 1);
        let gaps = comparison.gaps().expect("two walks");
        assert!((gaps.min + 3.0).abs() < 1e-12 && (gaps.max - 2.0).abs() < 1e-12, "{gaps:?}");
        // Places: gaps 3 and -1; time: -1 and -2.
        let parts = comparison.median_gap_parts().expect("two walks");
        assert!((parts.places - 1.0).abs() < 1e-12 && (parts.time + 1.5).abs() < 1e-12, "{parts:?}");
    }
}
