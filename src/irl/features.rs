//! Reward features and the linear reward on them: Gaussian RBFs
//! `phi_i(s) = exp(-||z(s) - p_i||^2 / sigma^2)` on the prototypes `p_i`
//! of the normalised state `z(s)`, optionally a constant bias and
//! indicators of the action's speed and heading change, and
//! `R_theta(s, a) = theta . phi(s, a)`.

use serde::{Deserialize, Serialize};

use super::prototypes::Prototypes;
use crate::actions::{Action, HEADING_CHANGES, SPEED_CHANGES};
use crate::learners::Reward;
use crate::world::state::{StateVector, MAX_STATE_LEN};

/// Number of action features: one indicator per speed change and one per
/// heading change other than "no change" (keeping speed and heading is the
/// reference, at reward 0).
pub const ACTION_FEATURES: usize = (SPEED_CHANGES - 1) + (HEADING_CHANGES - 1);

/// Which action features `action` switches on: its speed change's
/// indicator and its heading change's (`None` for "no change").
fn action_indicators(action: Action) -> [Option<usize>; 2] {
    let keep = Action::KEEP;
    let indicator = |index: usize, keep_index: usize| match index.cmp(&keep_index) {
        std::cmp::Ordering::Less => Some(index),
        std::cmp::Ordering::Equal => None,
        std::cmp::Ordering::Greater => Some(index - 1),
    };
    [
        indicator(action.speed_index(), keep.speed_index()),
        indicator(action.heading_index(), keep.heading_index()).map(|i| SPEED_CHANGES - 1 + i),
    ]
}

/// Default RBF width as a multiple of the mean nearest-prototype distance.
///
/// Measured on the default maze (fast protocol, seed 0; share of 200
/// rollouts that take the corridor to the goal in the best iteration):
///
/// | prototypes | spacing | sigma: share |
/// |---|---|---|
/// | 64 | 0.89 | 1.0: 19%, 1.34: 100%, 1.78: 100% |
/// | 128 | 0.68 | 0.68: 12%, 1.0: 100%, 1.5: 100% (longer paths), 2.0: 0% reach the goal (the agent stays in the corridor), 3.0: 6% |
/// | 256 | 0.46 | 0.70: 16%, 0.93: 100%, 1.0: 100% |
///
/// Too narrow, the reward is invisible from outside the demonstrated
/// states and the soft policy never finds them; too wide, it no longer
/// tells the route from its surroundings. Twice the spacing sits inside
/// the working window for all three sizes.
pub const DEFAULT_SIGMA_PER_SPACING: f64 = 2.0;

/// The RBF width derived from the prototypes' spacing: `per_spacing` times
/// the mean distance from a prototype to its nearest neighbour, at most
/// `max` (normalised units).
pub fn spacing_width(prototypes: &Prototypes, per_spacing: f64, max: Option<f64>) -> f64 {
    let derived = per_spacing * prototypes.mean_nearest_distance();
    max.map_or(derived, |max| derived.min(max))
}

/// RBF features on fixed prototypes. Deserialising rebuilds the cached
/// prototype layout, so a read model computes the same rewards as the one
/// written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RewardFeaturesFile")]
pub struct RewardFeatures {
    /// Prototypes and the state normalisation.
    pub prototypes: Prototypes,
    /// RBF width sigma (normalised units).
    pub sigma: f64,
    /// Append a constant feature 1 after the RBFs. Its weight is a reward
    /// per step that IRL tunes like any other: f_demo and f_pi differ in it
    /// exactly by how much longer (discounted) the policy's episodes are
    /// than the demonstrations', which RBFs alone cannot express (they
    /// vanish far from every prototype, so states no demonstration visits
    /// would otherwise keep reward 0 whatever the gradient says).
    #[serde(default)]
    pub bias: bool,
    /// Append a goal feature after the bias: the discounted time spent in
    /// the absorbing goal (`gamma^(t+1) / (1 - gamma)` for an episode whose
    /// step `t` reaches it, 0 for one that never does). Its weight is the
    /// learned reward per step of having arrived, so IRL raises the goal's
    /// value whenever the pedestrian arrives less often or later than the
    /// demonstrators, instead of leaving it at the fixed value of the
    /// absorbing goal that a growing reward near the route can outweigh.
    #[serde(default)]
    pub goal: bool,
    /// Append [`ACTION_FEATURES`] indicators of the action's speed and
    /// heading change after the bias, so that the reward can price
    /// accelerating and turning: real walkers keep their speed and heading
    /// most of the time, which no function of the state alone expresses,
    /// and a soft-max policy without it spreads its choices over all 81
    /// actions.
    #[serde(default)]
    pub actions: bool,
    /// Append a wall-proximity feature last, `max(0, 1 - d / margin)` for
    /// the nearest wall's edge-to-surface distance `d` (1 touching, 0 from
    /// `margin` metres on): people keep clear of walls, and RBFs of the
    /// state reward states near a wall hardly less than the states beside
    /// them, so a soft policy slid along walls in a few percent of its
    /// steps. Its weight is learned like any other: where demonstrations
    /// walk close to walls, f_demo says so.
    #[serde(default)]
    pub wall_margin: Option<f64>,
    /// Append a wall-contact feature after the wall feature: 1 when the
    /// body touches or overlaps a wall (the nearest wall's edge-to-surface
    /// distance reads 0), else 0. The wall-proximity feature cannot tell
    /// touching from walking close, which demonstrators do in narrow
    /// corridors; demonstrators never press against a wall, so f_demo is
    /// about 0 here and the weight keeps falling while the policy touches.
    #[serde(default)]
    pub contact: bool,
    /// Append Gaussian bands of the agent's own speed last
    /// ([`SpeedBands`]): the RBFs are as wide as the prototype spacing in
    /// every state dimension at once, too coarse to tell walkers that hold
    /// one speed from walkers whose speeds spread like the
    /// demonstrators'. Matching the bands' expectations matches the
    /// discounted distribution of walking speeds.
    #[serde(default)]
    pub speed_bands: Option<SpeedBands>,
    #[serde(skip)]
    flat: Vec<f64>,
}

/// Gaussian bands of walking speed, `exp(-(v - c_k)^2 / width^2)`, centred
/// on quantiles of the demonstrated speeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedBands {
    /// Band centres, m/s, ascending.
    pub centres: Vec<f64>,
    /// Width of every band, m/s: the mean spacing of the centres.
    pub width: f64,
}

impl SpeedBands {
    /// `count` bands centred on the quantiles `(k + 1/2) / count` of
    /// `speeds` (the demonstrated states' speeds), so that each band covers
    /// about as many demonstrated steps, each as wide as the centres' mean
    /// spacing; `None` without speeds, for fewer than two bands (no
    /// spacing), or when the speeds do not spread (the bands would all be
    /// one, which the bias feature already is).
    pub fn fit(speeds: &[f64], count: usize) -> Option<Self> {
        if speeds.is_empty() || count < 2 {
            return None;
        }
        let mut sorted = speeds.to_vec();
        sorted.sort_by(f64::total_cmp);
        let last = sorted.len() - 1;
        let centres: Vec<f64> = (0..count)
            .map(|k| {
                // Nearest-rank quantile: a value some demonstration walked at.
                let q = (k as f64 + 0.5) / count as f64;
                sorted[((q * last as f64).round() as usize).min(last)]
            })
            .collect();
        let spread = centres[count - 1] - centres[0];
        if spread.is_nan() || spread <= 0.0 {
            return None;
        }
        Some(Self { width: spread / (count - 1) as f64, centres })
    }

    /// Number of bands.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True without bands.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }
}

/// The stored fields of [`RewardFeatures`], from which the cache is rebuilt.
#[derive(Deserialize)]
struct RewardFeaturesFile {
    prototypes: Prototypes,
    sigma: f64,
    #[serde(default)]
    bias: bool,
    #[serde(default)]
    goal: bool,
    #[serde(default)]
    actions: bool,
    #[serde(default)]
    wall_margin: Option<f64>,
    #[serde(default)]
    contact: bool,
    #[serde(default)]
    speed_bands: Option<SpeedBands>,
}

impl From<RewardFeaturesFile> for RewardFeatures {
    fn from(file: RewardFeaturesFile) -> Self {
        Self::new(file.prototypes, Some(file.sigma), file.bias)
            .with_goal_feature(file.goal)
            .with_action_features(file.actions)
            .with_wall_feature(file.wall_margin)
            .with_contact_feature(file.contact)
            .with_speed_bands(file.speed_bands)
    }
}

impl RewardFeatures {
    /// Features with width `sigma`, or the default derived from the
    /// prototype spacing when `None`.
    pub fn new(prototypes: Prototypes, sigma: Option<f64>, bias: bool) -> Self {
        let sigma = sigma.unwrap_or_else(|| spacing_width(&prototypes, DEFAULT_SIGMA_PER_SPACING, None));
        let flat = prototypes.centres.iter().flatten().copied().collect();
        Self {
            prototypes,
            sigma,
            bias,
            goal: false,
            actions: false,
            wall_margin: None,
            contact: false,
            speed_bands: None,
            flat,
        }
    }

    /// The same features with (or without) the goal feature.
    pub fn with_goal_feature(mut self, goal: bool) -> Self {
        self.goal = goal;
        self
    }

    /// The same features with (or without) the action features.
    pub fn with_action_features(mut self, actions: bool) -> Self {
        self.actions = actions;
        self
    }

    /// The same features with the wall-proximity feature of `margin`
    /// metres (`None`: without it).
    pub fn with_wall_feature(mut self, margin: Option<f64>) -> Self {
        self.wall_margin = margin;
        self
    }

    /// The same features with (or without) the wall-contact feature.
    pub fn with_contact_feature(mut self, contact: bool) -> Self {
        self.contact = contact;
        self
    }

    /// The same features with the speed bands `bands` (`None`: without).
    pub fn with_speed_bands(mut self, bands: Option<SpeedBands>) -> Self {
        self.speed_bands = bands;
        self
    }

    /// Number of features: prototypes, plus one with the bias feature,
    /// one with the goal feature, [`ACTION_FEATURES`] with the action
    /// features, one with the wall feature, one with the contact feature
    /// and one per speed band.
    pub fn len(&self) -> usize {
        self.speed_offset() + self.speed_bands.as_ref().map_or(0, SpeedBands::len)
    }

    /// Indices of the speed bands (empty without them).
    pub fn speed_band_indices(&self) -> std::ops::Range<usize> {
        self.speed_offset()..self.len()
    }

    /// Index after the contact feature.
    fn speed_offset(&self) -> usize {
        self.contact_offset() + usize::from(self.contact)
    }

    /// Index of the wall feature, if there is one.
    pub fn wall_index(&self) -> Option<usize> {
        self.wall_margin.map(|_| self.wall_offset())
    }

    /// Index of the wall-contact feature, if there is one.
    pub fn contact_index(&self) -> Option<usize> {
        self.contact.then(|| self.contact_offset())
    }

    /// Index after the wall feature.
    fn contact_offset(&self) -> usize {
        self.wall_offset() + usize::from(self.wall_margin.is_some())
    }

    /// Index after the action features.
    fn wall_offset(&self) -> usize {
        self.action_offset() + if self.actions { ACTION_FEATURES } else { 0 }
    }

    /// Index of the goal feature, if there is one.
    pub fn goal_index(&self) -> Option<usize> {
        self.goal.then(|| self.state_len())
    }

    /// Indices of the action features (empty without them).
    pub fn action_indices(&self) -> std::ops::Range<usize> {
        self.action_offset()..self.wall_offset()
    }

    /// Index of the first action feature.
    fn action_offset(&self) -> usize {
        self.state_len() + usize::from(self.goal)
    }

    /// Number of features that depend on the state only (RBFs and bias),
    /// the first in the feature vector.
    pub fn state_len(&self) -> usize {
        self.prototypes.len() + usize::from(self.bias)
    }

    /// True without prototypes.
    pub fn is_empty(&self) -> bool {
        self.prototypes.is_empty()
    }

    /// Calls `f(i, phi_i(s, a))` for every feature, in order; the action
    /// features are 0 without an action (a demonstration's last state), and
    /// the goal feature is 0 (it counts time after arriving, see
    /// [`Self::goal`]).
    #[inline]
    pub fn visit(&self, state: &StateVector, action: Option<Action>, mut f: impl FnMut(usize, f64)) {
        let dims = self.prototypes.normaliser.dims();
        let mut z = [0.0f64; MAX_STATE_LEN];
        self.prototypes.normaliser.normalise_into(state, &mut z[..dims]);
        let inv = 1.0 / (self.sigma * self.sigma);
        for (i, centre) in self.flat.chunks_exact(dims.max(1)).enumerate() {
            let d2: f64 = centre.iter().zip(&z[..dims]).map(|(c, x)| (c - x) * (c - x)).sum();
            f(i, (-d2 * inv).exp());
        }
        if self.bias {
            f(self.prototypes.len(), 1.0);
        }
        if let Some(goal) = self.goal_index() {
            f(goal, 0.0);
        }
        if self.actions {
            let offset = self.action_offset();
            let on = action.map_or([None, None], action_indicators);
            for k in 0..ACTION_FEATURES {
                f(offset + k, if on.contains(&Some(k)) { 1.0 } else { 0.0 });
            }
        }
        // The nearest wall's distance follows the own features; no sensed
        // wall is no wall near.
        let nearest_wall = state.nearest_wall_distance();
        if let Some(margin) = self.wall_margin {
            let near = nearest_wall.map_or(0.0, |d| (1.0 - f64::from(d) / margin).max(0.0));
            f(self.wall_offset(), near);
        }
        if self.contact {
            // The state reads contact as distance 0 (see `Sensor::observe`).
            let touching = nearest_wall.is_some_and(|d| d <= 0.0);
            f(self.contact_offset(), if touching { 1.0 } else { 0.0 });
        }
        if let Some(bands) = &self.speed_bands {
            let speed = f64::from(state.speed());
            let inv = 1.0 / (bands.width * bands.width);
            let offset = self.speed_offset();
            for (k, centre) in bands.centres.iter().enumerate() {
                f(offset + k, (-(speed - centre) * (speed - centre) * inv).exp());
            }
        }
    }

    /// phi(s, a) into `out` (length = number of features).
    #[inline]
    pub fn phi_into(&self, state: &StateVector, action: Option<Action>, out: &mut [f64]) {
        self.visit(state, action, |i, phi| out[i] = phi);
    }

    /// phi(s, a) as a new vector.
    pub fn phi(&self, state: &StateVector, action: Option<Action>) -> Vec<f64> {
        let mut out = vec![0.0; self.len()];
        self.phi_into(state, action, &mut out);
        out
    }
}

/// The reward weights theta.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights(pub Vec<f64>);

impl RewardWeights {
    /// All-zero weights for `n` features.
    pub fn zeros(n: usize) -> Self {
        Self(vec![0.0; n])
    }

    /// True when every weight is finite.
    pub fn all_finite(&self) -> bool {
        self.0.iter().all(|w| w.is_finite())
    }
}

/// `R_theta(s, a) = theta . phi(s, a)`.
#[derive(Debug, Clone)]
pub struct LinearReward<'a> {
    /// Features.
    pub features: &'a RewardFeatures,
    /// Weights.
    pub weights: &'a RewardWeights,
}

impl Reward for LinearReward<'_> {
    fn reward(&self, state: &StateVector, action: Action) -> f64 {
        let mut total = 0.0;
        self.features.visit(state, Some(action), |i, phi| total += self.weights.0[i] * phi);
        total
    }

    fn goal_reward(&self) -> f64 {
        self.features.goal_index().map_or(0.0, |i| self.weights.0[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irl::StateNormaliser;

    fn features(actions: bool) -> RewardFeatures {
        let prototypes =
            Prototypes { normaliser: StateNormaliser { mean: vec![0.0], scale: vec![1.0] }, centres: vec![vec![0.0]] };
        // One normalised dimension (the speed), one prototype at it.
        RewardFeatures::new(prototypes, Some(1.0), true).with_action_features(actions)
    }

    #[test]
    fn action_features_mark_the_speed_and_heading_change_and_keep_marks_none() {
        let f = features(true);
        assert_eq!(f.len(), 2 + ACTION_FEATURES);
        let state = StateVector::new(0.0, 0.0, 0.0);
        let keep = f.phi(&state, Some(Action::KEEP));
        assert_eq!(&keep[..2], &[1.0, 1.0]);
        assert!(keep[2..].iter().all(|&v| v == 0.0), "{keep:?}");
        // Slowest speed change, sharpest right turn: the first indicator of
        // each group.
        let brake_right = f.phi(&state, Some(Action::from_parts(0, 0).unwrap()));
        let on: Vec<usize> = (0..f.len()).filter(|&i| brake_right[i] == 1.0).collect();
        assert_eq!(on, vec![0, 1, 2, 2 + SPEED_CHANGES - 1]);
        // Fastest speed change, sharpest left turn: the last of each group.
        let speed_left = f.phi(&state, Some(Action::from_parts(SPEED_CHANGES - 1, HEADING_CHANGES - 1).unwrap()));
        let on: Vec<usize> = (0..f.len()).filter(|&i| speed_left[i] == 1.0).collect();
        assert_eq!(on, vec![0, 1, 2 + SPEED_CHANGES - 2, 2 + ACTION_FEATURES - 1]);
        // Every action lights at most one indicator per group, and no
        // action features without an action.
        for a in Action::all() {
            let lit = f.phi(&state, Some(a))[2..].iter().filter(|&&v| v == 1.0).count();
            let expected = usize::from(a.speed_index() != 4) + usize::from(a.heading_index() != 4);
            assert_eq!(lit, expected, "{a:?}");
        }
        assert!(f.phi(&state, None)[2..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn the_goal_feature_sits_between_the_bias_and_the_action_features_and_is_its_weight() {
        let f = features(true).with_goal_feature(true);
        assert_eq!(f.len(), 3 + ACTION_FEATURES);
        assert_eq!(f.goal_index(), Some(2));
        let state = StateVector::new(0.0, 0.0, 0.0);
        let phi = f.phi(&state, Some(Action::from_parts(0, 4).unwrap()));
        assert_eq!(&phi[..4], &[1.0, 1.0, 0.0, 1.0], "bias, no goal value on a step, the braking indicator");
        let mut theta = vec![0.0; f.len()];
        theta[2] = 7.0;
        let weights = RewardWeights(theta);
        let reward = LinearReward { features: &f, weights: &weights };
        assert_eq!(reward.goal_reward(), 7.0);
        assert_eq!(reward.reward(&state, Action::KEEP), 0.0);
        assert_eq!(features(true).goal_index(), None);
    }

    #[test]
    fn the_wall_feature_comes_last_and_falls_from_one_at_contact_to_zero_at_the_margin() {
        let f = features(true).with_goal_feature(true).with_wall_feature(Some(0.2));
        assert_eq!(f.len(), 4 + ACTION_FEATURES);
        assert_eq!(f.wall_index(), Some(3 + ACTION_FEATURES));
        let near = |distance: f64| {
            let mut state = StateVector::new(0.0, 0.0, 0.0);
            state.push_wall(distance, 0.5);
            f.phi(&state, Some(Action::KEEP))[3 + ACTION_FEATURES]
        };
        assert_eq!(near(0.0), 1.0, "touching");
        assert!((near(0.05) - 0.75).abs() < 1e-6, "{}", near(0.05));
        assert_eq!(near(0.2), 0.0, "at the margin");
        assert_eq!(near(3.0), 0.0, "far");
        // No sensed wall: nothing near.
        assert_eq!(f.phi(&StateVector::new(0.0, 0.0, 0.0), None)[3 + ACTION_FEATURES], 0.0);
        assert_eq!(features(true).wall_index(), None);
        assert_eq!(features(true).len(), 2 + ACTION_FEATURES);
    }

    #[test]
    fn the_contact_feature_follows_the_wall_feature_and_is_one_only_while_touching() {
        let f = features(true).with_goal_feature(true).with_wall_feature(Some(0.2)).with_contact_feature(true);
        assert_eq!(f.contact_index(), Some(3 + ACTION_FEATURES + 1));
        assert_eq!(f.len(), 3 + ACTION_FEATURES + 2);
        for (distance, touching) in [(0.0, 1.0), (0.001, 0.0), (0.1, 0.0)] {
            let mut state = StateVector::new(1.0, 0.0, 3.0);
            state.push_wall(distance, 0.5);
            let phi = f.phi(&state, Some(Action::KEEP));
            assert_eq!(phi[3 + ACTION_FEATURES + 1], touching, "at {distance} m");
        }
        // No sensed wall: no contact; without the feature, no index.
        assert_eq!(f.phi(&StateVector::new(1.0, 0.0, 3.0), None)[3 + ACTION_FEATURES + 1], 0.0);
        assert_eq!(features(true).with_wall_feature(Some(0.2)).contact_index(), None);
        // It survives a round trip through the model file.
        let read: RewardFeatures = serde_json::from_str(&serde_json::to_string(&f).expect("json")).expect("read");
        assert_eq!(read.contact_index(), f.contact_index());
    }

    #[test]
    fn speed_bands_sit_on_quantiles_of_the_demonstrated_speeds_and_come_last() {
        let speeds: Vec<f64> = (0..=100).map(|i| 1.0 + f64::from(i) / 100.0).collect();
        let bands = SpeedBands::fit(&speeds, 4).expect("the speeds spread");
        // Quantiles 1/8, 3/8, 5/8, 7/8 of 1.00 ..= 2.00.
        let expected = [1.125, 1.375, 1.625, 1.875];
        for (c, e) in bands.centres.iter().zip(expected) {
            assert!((c - e).abs() < 0.006, "{:?}", bands.centres);
        }
        assert!((bands.width - 0.25).abs() < 0.006, "{}", bands.width);
        assert_eq!(SpeedBands::fit(&speeds, 0), None);
        assert_eq!(SpeedBands::fit(&[], 4), None);
        assert_eq!(SpeedBands::fit(&[1.3; 20], 4), None, "speeds that do not spread");

        let f = features(true).with_wall_feature(Some(0.2)).with_speed_bands(Some(bands.clone()));
        assert_eq!(f.len(), 2 + ACTION_FEATURES + 1 + 4);
        assert_eq!(f.speed_band_indices(), 2 + ACTION_FEATURES + 1..f.len());
        assert_eq!(f.wall_index(), Some(2 + ACTION_FEATURES), "the bands leave earlier indices alone");
        let at_centre = StateVector::new(bands.centres[1], 0.0, 3.0);
        let phi = f.phi(&at_centre, Some(Action::KEEP));
        let band = &phi[f.speed_band_indices()];
        assert!((band[1] - 1.0).abs() < 1e-6, "at a centre: {band:?}");
        let one_width = (-1.0f64).exp();
        assert!((band[0] - one_width).abs() < 0.03 && (band[2] - one_width).abs() < 0.03, "{band:?}");
        assert!(band[3] < band[2], "{band:?}");
        assert!(features(true).speed_band_indices().is_empty());
        // They survive a round trip through the model file.
        let read: RewardFeatures = serde_json::from_str(&serde_json::to_string(&f).expect("json")).expect("read");
        assert_eq!(read.speed_bands, Some(bands));
        assert_eq!(read.phi(&at_centre, Some(Action::KEEP)), phi);
    }

    #[test]
    fn the_linear_reward_prices_actions_only_with_action_features() {
        let with = features(true);
        let mut theta = vec![0.0; with.len()];
        theta[1] = -1.0;
        theta[2] = -3.0; // the hardest braking
        let weights = RewardWeights(theta);
        let reward = LinearReward { features: &with, weights: &weights };
        let state = StateVector::new(0.0, 0.0, 0.0);
        assert_eq!(reward.reward(&state, Action::KEEP), -1.0);
        assert_eq!(reward.reward(&state, Action::from_parts(0, 4).unwrap()), -4.0);
        let without = features(false);
        let weights = RewardWeights(vec![0.0, -1.0]);
        let reward = LinearReward { features: &without, weights: &weights };
        assert_eq!(reward.reward(&state, Action::from_parts(0, 4).unwrap()), -1.0);
    }
}
