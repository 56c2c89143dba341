//! What IRL fits and learns: the reward model (features and f_demo), the
//! best iteration's reward, and the learned policy.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::config::IrlConfig;
use super::demonstrations::Demonstrations;
use super::expectations::FeatureExpectations;
use super::features::{
    spacing_width, LinearReward, RewardFeatures, RewardWeights, SpeedBands, DEFAULT_SIGMA_PER_SPACING,
};
use super::prototypes::{Prototypes, StateNormaliser};
use super::run::{io_at, IrlRunError};
use super::IrlError;
use crate::learners::Softmax;
use crate::qfunction::{QFunction, QFunctionSpec};
use crate::world::{DestinationModel, LaneModel, OwnDimension, PaceModel, StateVector};

/// The fitted model: what turns states into rewards, and the target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IrlModel {
    /// RBF features (prototypes, normalisation, sigma).
    pub features: RewardFeatures,
    /// f_demo.
    pub f_demo: FeatureExpectations,
    /// Route most demonstrations take; the route test of the run.
    pub demonstrated_route: Option<String>,
    /// Demonstrations used.
    pub demonstrations: usize,
    /// Demonstration states clustered.
    pub demonstration_states: usize,
    /// Demonstrations held out of the fit.
    #[serde(default)]
    pub held_out: usize,
    /// The walkers' paces, with `irl.pace`: the states of `features` and
    /// `f_demo` are sensed against them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<PaceModel>,
}

impl IrlModel {
    /// Fits the walkers' paces (with `irl.pace`), then prototypes and
    /// f_demo on `demos` (the fitted part) as sensed against those paces;
    /// `held_out` demonstrations were kept aside.
    pub fn fit(demos: &Demonstrations, held_out: usize, config: &IrlConfig) -> Result<Self, IrlError> {
        if demos.all_states().next().is_none() {
            return Err(IrlError::NoDemonstrations);
        }
        let pace = config.pace.then(|| PaceModel::fit(&demos.paces())).flatten().map(|p| {
            let lane = config
                .lane
                .then(|| LaneModel::fit(&demos.lanes()))
                .flatten()
                .map(|l| l.sharing(config.lane_share).sensed_as(config.lane_sensing));
            let beyond = config.destination_beyond;
            let destination = DestinationModel::fit(&demos.destinations(beyond), config.destination_neighbours, beyond);
            p.sensed_as(config.pace_sensing).sharing(config.pace_share).with_lane(lane).with_destination(destination)
        });
        let plain = demos;
        let sensed = plain.sensed_by(pace.as_ref());
        let demos: &Demonstrations = &sensed;
        let all: Vec<StateVector> = demos.all_states().copied().collect();
        // The features keep the plain states' spread: sensing against a
        // pace moves the demonstrated speeds together, and normalised by
        // their narrower spread the RBFs would tell speeds apart more finely
        // than positions.
        // A pace the reward sees is one more normalised dimension (its
        // speeds are plain); a lane offset too, after the plain spreads.
        let plain_spread = || StateNormaliser::fit(&plain.all_states().copied().collect::<Vec<_>>());
        let normaliser = match pace.as_ref().filter(|p| p.in_reward()).and_then(PaceModel::own_dimension) {
            None => plain_spread(),
            Some(OwnDimension::Pace) => StateNormaliser::fit(&all),
            Some(OwnDimension::LaneOffset) => plain_spread().extended_by(&StateNormaliser::fit(&all)),
        };
        let prototypes = Prototypes::fit_normalised(&all, normaliser, &config.prototypes)?;
        let speeds: Vec<f64> = all.iter().map(|s| f64::from(s.speed())).collect();
        let sigma = config.sigma.unwrap_or_else(|| {
            spacing_width(&prototypes, config.sigma_per_spacing.unwrap_or(DEFAULT_SIGMA_PER_SPACING), config.sigma_max)
        });
        let features = RewardFeatures::new(prototypes, Some(sigma), config.bias_feature)
            .with_goal_feature(config.goal_feature)
            .with_action_features(config.action_features)
            .with_wall_feature(config.wall_feature.then_some(config.wall_margin))
            .with_contact_feature(config.contact_feature)
            .with_speed_bands(SpeedBands::fit(&speeds, config.speed_bands));
        let f_demo = FeatureExpectations::of_demonstrations(demos, &features, config.soft_q.gamma);
        Ok(Self {
            features,
            f_demo,
            demonstrated_route: demos.main_route(),
            demonstrations: demos.len(),
            demonstration_states: all.len(),
            held_out,
            pace,
        })
    }
}

/// The best iteration's reward, as written to `best/reward.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LearnedReward {
    /// Iteration it comes from.
    pub iteration: u32,
    /// Features.
    pub features: RewardFeatures,
    /// Weights.
    pub theta: RewardWeights,
    /// Goal bonus used with it.
    pub goal_bonus: f64,
}

impl LearnedReward {
    /// Reads `best/reward.json` (as written by the IRL run), checking that
    /// theta has one weight per feature.
    pub fn load(path: &Path) -> Result<Self, IrlRunError> {
        let text = std::fs::read_to_string(path).map_err(io_at(path))?;
        let reward: Self = serde_json::from_str(&text)
            .map_err(|e| io_at(path)(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        if reward.theta.0.len() != reward.features.len() {
            let message =
                format!("theta has {} weights but the features number {}", reward.theta.0.len(), reward.features.len());
            return Err(io_at(path)(std::io::Error::new(std::io::ErrorKind::InvalidData, message)));
        }
        Ok(reward)
    }

    /// `R_theta(s, a)`, without the goal bonus.
    pub fn reward(&self) -> LinearReward<'_> {
        LinearReward { features: &self.features, weights: &self.theta }
    }
}

/// Name of the learned policy's settings file in `best/`.
pub const POLICY_FILE: &str = "policy.json";
/// Name of the learned policy's Q-function file in `best/`.
pub const POLICY_Q_FILE: &str = "q.bin";

/// The learned pedestrian: the best iteration's Q-function and the
/// soft-max temperature it acts with, saved together in `best/`
/// (`q.bin` and `policy.json`), so no reader rebuilds the policy by hand.
#[derive(Debug, Clone)]
pub struct LearnedPolicy {
    /// The Q-function.
    pub q: QFunction,
    /// What acts on it.
    pub settings: PolicySettings,
}

/// `best/policy.json`: how the saved Q-function acts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicySettings {
    /// Iteration the policy comes from.
    pub iteration: u32,
    /// Soft-max temperature.
    pub temperature: f64,
    /// The paces its walkers keep (with `irl.pace`); a world it acts in
    /// needs them ([`WorldSpec::with_pace`](crate::world::WorldSpec::with_pace)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<PaceModel>,
}

impl LearnedPolicy {
    /// Saves `q` acting as `settings` say into `dir`.
    pub fn save(dir: &Path, q: &QFunction, settings: &PolicySettings) -> Result<(), IrlRunError> {
        q.save(&dir.join(POLICY_Q_FILE))?;
        let path = dir.join(POLICY_FILE);
        let json = serde_json::to_vec_pretty(settings).map_err(|e| io_at(&path)(std::io::Error::other(e)))?;
        crate::store::atomic::write_bytes_atomically(&path, &json).map_err(io_at(&path))
    }

    /// Reads the policy saved in `dir`, checking that its Q-function fits
    /// `spec` (for the walkers' paces it keeps, see
    /// [`QFunctionSpec::for_pace`]).
    pub fn load(dir: &Path, spec: &QFunctionSpec) -> Result<Self, IrlRunError> {
        let path = dir.join(POLICY_FILE);
        let text = std::fs::read_to_string(&path).map_err(io_at(&path))?;
        let settings: PolicySettings = serde_json::from_str(&text).map_err(|e| IrlRunError::Parse {
            file: path.display().to_string(),
            line: Some(e.line()),
            message: e.to_string(),
        })?;
        if !(settings.temperature.is_finite() && settings.temperature > 0.0) {
            return Err(IrlRunError::Parse {
                file: path.display().to_string(),
                line: None,
                message: format!("temperature must be positive, got {}", settings.temperature),
            });
        }
        if settings.pace.as_ref().is_some_and(|p| !p.is_valid()) {
            return Err(IrlRunError::Parse {
                file: path.display().to_string(),
                line: None,
                message: "pace: paces (and lane clearances) must be positive and finite, the ranges ordered, the shares in (0, 1]"
                    .into(),
            });
        }
        let q_path = dir.join(POLICY_Q_FILE);
        let q = QFunction::load_fitting(&q_path, &spec.clone().for_pace(settings.pace.as_ref()))?;
        Ok(Self { q, settings })
    }

    /// The soft-max policy it acts with.
    pub fn policy(&self) -> Softmax {
        Softmax { temperature: self.settings.temperature }
    }
}
