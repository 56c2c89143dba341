//! IRL settings: [`IrlConfig`] as read from a file or a flag (unchecked),
//! and [`IrlParams`], the same settings once checked, which is all a run
//! accepts (linfa's `ParamGuard` pattern).

use serde::{Deserialize, Serialize};

use super::prototypes::PrototypeConfig;
use super::IrlError;
use crate::learners::{ConvergenceRule, SoftQConfig};
use crate::world::preference::is_share;
use crate::world::{LaneSensing, PaceModel, PaceSensing};

/// Settings of an IRL run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IrlConfig {
    /// IRL iterations.
    pub iterations: u32,
    /// Soft Q-learning episodes of the first iteration (from zero).
    pub first_episodes: u64,
    /// Soft Q-learning episodes of later iterations.
    pub episodes: u64,
    /// Start each iteration's Soft Q-learning from the previous Q-function
    /// (the reward changes little between iterations).
    pub warm_start: bool,
    /// Base learning rate of the reward weights.
    pub learning_rate: f64,
    /// Learning-rate decay: `lr_i = learning_rate / (1 + decay * i)`.
    pub learning_rate_decay: f64,
    /// L2 penalty on the reward weights (a Gaussian prior on theta): the
    /// step follows `f_demo - f_pi - weight_decay * theta`. Without it the
    /// weights of features the policy never quite matches grow every
    /// iteration, until the reward near the route outweighs arriving.
    #[serde(default)]
    pub weight_decay: f64,
    /// The L2 penalty on the wall features' weights alone (the
    /// wall-proximity and the wall-contact feature; `None`: the same
    /// `weight_decay` as every other weight; 0 in the fast and full
    /// protocols). Demonstrators keep off walls; a penalty that pulls the
    /// wall weight back towards 0 whenever the policy's contacts vanish
    /// readmits them.
    #[serde(default)]
    pub wall_weight_decay: Option<f64>,
    /// The L2 penalty on the action features' weights alone (`None`: the
    /// same `weight_decay` as every other weight; 0 in the fast and full
    /// protocols, docs/irl.md, change 18; `None` in `study` and in run
    /// files written before it). The policy chooses its actions, so it can
    /// always match their demonstrated frequencies; a penalty that pulls
    /// their weights towards 0 keeps it turning and changing speed where
    /// no demonstrator does.
    #[serde(default)]
    pub action_weight_decay: Option<f64>,
    /// Monte-Carlo rollouts of the soft policy per iteration for f_pi and
    /// the behaviour statistics.
    pub rollouts: u64,
    /// Prototypes (K-means).
    pub prototypes: PrototypeConfig,
    /// RBF width; `None` derives it from the prototype spacing.
    pub sigma: Option<f64>,
    /// Without `sigma`, the RBF width as a multiple of the mean distance
    /// from a prototype to its nearest neighbour (`None`:
    /// [`DEFAULT_SIGMA_PER_SPACING`](super::DEFAULT_SIGMA_PER_SPACING)).
    /// Not written when absent, so run files keep their fingerprint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_per_spacing: Option<f64>,
    /// Without `sigma`, the largest RBF width (normalised units: standard
    /// deviations of the demonstrated states), applied after
    /// `sigma_per_spacing`; `None`: no cap. A width beyond the
    /// demonstrations' own spread no longer tells their lanes apart.
    /// Not written when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_max: Option<f64>,
    /// Add the constant bias feature (see [`RewardFeatures::bias`](super::RewardFeatures::bias)).
    pub bias_feature: bool,
    /// Add the goal feature (see [`RewardFeatures::goal`](super::RewardFeatures::goal)):
    /// a learned reward for having arrived.
    #[serde(default)]
    pub goal_feature: bool,
    /// Add the action features (see [`RewardFeatures::actions`](super::RewardFeatures::actions)):
    /// indicators of each speed and heading change, so the reward can price
    /// accelerating and turning.
    #[serde(default)]
    pub action_features: bool,
    /// Add the wall-proximity feature (see
    /// [`RewardFeatures::wall_margin`](super::RewardFeatures::wall_margin)).
    #[serde(default)]
    pub wall_feature: bool,
    /// How far from a wall's surface the wall-proximity feature reaches,
    /// metres. Half a body width: within it a swinging arm or a bag
    /// touches the wall.
    #[serde(default = "default_wall_margin")]
    pub wall_margin: f64,
    /// Add the wall-contact feature (see
    /// [`RewardFeatures::contact`](super::RewardFeatures::contact)): 1 while
    /// the body touches a wall. Its weight decays like the wall feature's
    /// (`wall_weight_decay`). On in the fast and full protocols
    /// (docs/irl.md, change 16), off in `study`.
    #[serde(default)]
    pub contact_feature: bool,
    /// Number of speed-band features (see
    /// [`RewardFeatures::speed_bands`](super::RewardFeatures::speed_bands)):
    /// Gaussian bands of the own speed on quantiles of the fitted
    /// demonstrations' speeds; 0 (the default) leaves them out, and one
    /// alone is refused (a band is as wide as the bands' spacing).
    #[serde(default)]
    pub speed_bands: usize,
    /// Walkers keep a pace (see [`PaceModel`]):
    /// each demonstration's states sense their speed against the walk's
    /// median speed (or as `pace_sensing` says), and each simulated walker
    /// draws a pace from a line of
    /// the fitted demonstrations' paces on their entry speeds plus one of
    /// their residuals. On in the fast and full protocols (docs/irl.md,
    /// change 16), off in `study`.
    #[serde(default)]
    pub pace: bool,
    /// With `pace`: how walkers sense it (see [`PaceSensing`]): their
    /// speed against it (`speed`, the default), also as a state dimension
    /// of the learned Q-function (`speed_and_dimension`, tiled at the
    /// speed's width), or their plain speed and the pace as a dimension of
    /// both the reward's prototypes and the Q-function (`dimension`) or of
    /// the reward's prototypes alone (`reward_dimension`).
    #[serde(default)]
    pub pace_sensing: PaceSensing,
    /// With `pace`: how much of a walker's difference from the mean
    /// demonstrated pace they sense, in `(0, 1]`: a walker of pace `p`
    /// senses the pace `reference + pace_share * (p - reference)`. 1 (the
    /// default) senses it fully.
    #[serde(default = "default_pace_share")]
    pub pace_share: f64,
    /// With `pace`: walkers also keep a lane (see
    /// [`LaneModel`](crate::world::LaneModel)): each
    /// demonstration's states sense the wall distances against the walk's
    /// median nearest-wall distance, and each simulated walker draws the
    /// clearance they keep from a line of the fitted demonstrations'
    /// clearances on their entry clearances plus one of their residuals.
    /// Off by default (docs/irl.md, "Tried: a lane per walker").
    #[serde(default)]
    pub lane: bool,
    /// With `lane`: how much of a walker's difference from the mean
    /// demonstrated clearance they sense, in `(0, 1]` (as `pace_share`
    /// for paces). 1 (the default) senses it fully.
    #[serde(default = "default_lane_share")]
    pub lane_share: f64,
    /// With `lane`: how walkers sense the walls against their clearance
    /// (see [`LaneSensing`]): every wall distance scaled by the mean
    /// clearance over their own (`scale`, the default), or the walls
    /// plainly and the nearest one's distance minus their clearance as a
    /// state dimension of the reward and the Q-function (`offset`, which
    /// needs `pace_sensing = "speed"`: a state holds one such dimension).
    #[serde(default)]
    pub lane_sensing: LaneSensing,
    /// With `pace`: each walker heads for a destination of their own in
    /// the goal ([`DestinationModel`](crate::world::DestinationModel)),
    /// the end of the walk of one of this many demonstrated states
    /// nearest to where they start; each demonstration senses the goal
    /// line towards where it entered the goal. 0 (the default): every
    /// walker heads for the goal's centre.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub destination_neighbours: usize,
    /// With `destination_neighbours`: how far past where a walk entered
    /// the goal its destination lies, metres along the walk's last step
    /// (0, the default: the entry itself). A destination on the goal's
    /// edge swings sideways as a walker comes alongside it; one further
    /// on stays ahead until the walker is in the goal.
    #[serde(default, skip_serializing_if = "is_zero_metres")]
    pub destination_beyond: f64,
    /// The demonstrations held out of the fit: a share drawn with the seed
    /// (`holdout = 0.2`) or one fold of a partition
    /// (`holdout = { fold = 1, folds = 5 }`, what `pedirl crossval` runs).
    /// The best iteration is the one whose rollouts walk most like them,
    /// and the report's fidelity is measured on them. A share of 0 fits
    /// every demonstration and picks the best iteration by the loop's own
    /// rollouts, as the reference study did.
    #[serde(default)]
    pub holdout: HoldOut,
    /// Control the step on the fitted demonstrations' log-likelihood
    /// ([`StepControl`](super::step::StepControl)) instead of following the
    /// scheduled rate blindly.
    #[serde(default)]
    pub adaptive_step: bool,
    /// Soft Q-learning settings (its gamma is also the discount of the
    /// feature expectations).
    pub soft_q: SoftQConfig,
    /// End an iteration's Soft Q-learning once its learning curve is flat
    /// (`None`: always the whole episode budget).
    #[serde(default)]
    pub early_stop: Option<ConvergenceRule>,
    /// Where the episodes start: Soft Q-learning's, the rollouts of f_pi
    /// and the comparison rollouts.
    #[serde(default)]
    pub episode_start: EpisodeStart,
    /// Exploring starts: the share of the forward learner's Soft Q episodes
    /// (not of the rollouts of f_pi or of the comparison) that start near a
    /// state some demonstration visits instead of at a demonstration's
    /// first state: moved by up to `exploring_radius` in a uniform
    /// direction, facing a uniform heading, at the visited state's speed
    /// ([`ExploringStarts`](crate::world::spec::ExploringStarts)). The
    /// objective keeps the demonstrations' initial-state distribution; the
    /// learner only sees more of the states its policy may drift into.
    /// Needs `episode_start = "demonstrated"`; 0 turns it off. 0.2 in the
    /// fast and full protocols (docs/irl.md, change 16), 0 in `study`.
    #[serde(default)]
    pub exploring_starts: f64,
    /// How far from the visited state an exploring start may lie, metres.
    #[serde(default = "default_exploring_radius")]
    pub exploring_radius: f64,
    /// Balanced starts: the forward learner's episodes that start at a
    /// demonstration's first state draw it in proportion to one over the
    /// number of demonstrated starts within this many metres, so that a
    /// walk that began where few did is trained from as often as a crowd's
    /// ([`StartStates::balanced`](crate::world::spec::StartStates::balanced)).
    /// f_pi and the comparison keep the demonstrations' own start
    /// distribution. 1 m in the fast and full protocols (docs/irl.md,
    /// change 21); 0 turns it off (`--study`, and the serde default for
    /// run files written before change 21). Always written, so a file that
    /// pins 0 reads back as 0 and not as a protocol's default.
    #[serde(default)]
    pub start_balance_radius: f64,
    /// The walk score that picks the best iteration also counts walls: it
    /// is multiplied by the share of the iteration's rollout steps that end
    /// clear of every wall ([`clear_step_share`](super::records::clear_step_share);
    /// demonstrators do not touch walls). On in the fast and full protocols
    /// (docs/irl.md, change 17), off in `--study` and in run files written
    /// before it.
    #[serde(default)]
    pub walk_score_walls: bool,
    /// The walk score also counts speeds: it is multiplied by `1 - KS`
    /// between the pooled individual speeds of the iteration's arriving
    /// rollouts and the held-out demonstrations'
    /// ([`speed_agreement`](super::records::speed_agreement)), measured
    /// over the comparison's window. Off in `--study` and in run files
    /// written before it (the serde default).
    #[serde(default)]
    pub walk_score_speed: bool,
    /// Walk scores this close count as a tie that the held-out
    /// log-likelihood breaks: a later iteration becomes the best if its
    /// walk score is higher by more than this, or if it is within this of
    /// the highest walk score so far and explains the held-out
    /// demonstrations' actions better
    /// ([`BestIteration::select`](super::records::BestIteration::select)).
    /// 0.01 in the fast and full protocols (change 17): once the rollouts
    /// arrive with the demonstrated length the walk score differs between
    /// iterations by less than its sampling noise over 200 rollouts, and
    /// the exact maximum picked early, barely trained iterations. 0 (the
    /// serde default, as before) takes the exact maximum.
    #[serde(default)]
    pub walk_score_tolerance: f64,
    /// Widens `walk_score_tolerance` to the sampling noise of what the walk
    /// score compares with: the relative standard error of the held-out
    /// demonstrations' mean path length
    /// ([`mean_path_length_relative_error`](super::Demonstrations::mean_path_length_relative_error)),
    /// when it is larger. Walks of one length (a corridor) keep the
    /// tolerance; walks of many lengths (an open scene, where 16 held-out
    /// walks give their mean length to within 1.7%) no longer let a
    /// barely trained iteration win by a length agreement that the choice
    /// of held-out walks decides. Off by default (the serde default, and
    /// not written when off): tried over the runs whose tolerance it widens
    /// and left off (docs/irl.md, "Tried: the tolerance at the held-out
    /// walks' noise").
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub walk_score_noise_tolerance: bool,
    /// Rates each iteration against the held-out demonstrations (walk
    /// score, `holdout_procrustes`, `holdout_speed_ks`) on `rollouts` more
    /// rollouts that start from the held-out walks' own starts, instead of
    /// on f_pi's, which start from the fitted walks': where a walk's length
    /// depends on where it starts (an open scene) the held-out walks' mean
    /// length is then held against walks from the same starts. The
    /// training is the same. Off by default (the serde default, and not
    /// written when off; docs/irl.md, "Tried: rating from the held-out
    /// starts").
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub walk_score_held_out_starts: bool,
    /// What decides between walk scores within `walk_score_tolerance`:
    /// the held-out log-likelihood (the serde default, as before) or the
    /// rollouts' path shape against the held-out demonstrations
    /// ([`TieBreak`]). Without a hold-out there are no walk scores and the
    /// route share picks, so it does not matter.
    #[serde(default)]
    pub walk_score_tie_break: TieBreak,
    /// The pick compares each iteration's walk score averaged over this
    /// many iterations ending at it (fewer at the start): one iteration
    /// whose rollouts happen to walk the held-out length no longer wins
    /// alone, while the iteration picked is still one whose Q-function the
    /// run keeps. 3 in the fast and full protocols (docs/irl.md, change
    /// 20); 1 (`--study`, and the serde default for run files written
    /// before change 20) compares each iteration's own score. Always
    /// written, so a file that pins 1 reads back as 1 and not as a
    /// protocol's default.
    #[serde(default = "default_walk_score_window")]
    pub walk_score_window: u32,
    /// Revisiting where the policy got stuck: the share of the forward
    /// learner's Soft Q episodes that start at the last state of a rollout
    /// of f_pi (of any earlier iteration of the run) that did not reach the
    /// goal, so the learner corrects its values where its own policy stood
    /// for the rest of the episode. Nothing changes while no rollout has got
    /// stuck. 0 (the default) turns it off.
    #[serde(default)]
    pub revisit_stuck: f64,
    /// Master seed.
    pub seed: u64,
}

/// [`IrlConfig::wall_margin`]'s default, metres.
fn default_wall_margin() -> f64 {
    0.2
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn is_zero_metres(x: &f64) -> bool {
    *x == 0.0
}

/// [`IrlConfig::lane_share`]'s default: the clearance sensed fully.
fn default_walk_score_window() -> u32 {
    1
}

fn default_lane_share() -> f64 {
    crate::world::LaneModel::FULL_SHARE
}

/// [`IrlConfig::pace_share`]'s default: the pace sensed fully.
fn default_pace_share() -> f64 {
    PaceModel::FULL_SHARE
}

/// [`IrlConfig::exploring_radius`]'s default, metres.
fn default_exploring_radius() -> f64 {
    1.0
}

/// Which demonstrations IRL holds out of the fit
/// ([`Demonstrations::split`](super::Demonstrations::split)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum HoldOut {
    /// This share of the demonstrations, drawn with the seed (at least one
    /// when the share is above 0 and two or more demonstrations exist).
    Share(f64),
    /// Fold `fold` (counted from 0) of the demonstrations shuffled with the
    /// seed and cut into `folds` parts of sizes differing by at most one:
    /// k-fold cross-validation runs every fold once.
    Fold {
        /// The fold held out.
        fold: usize,
        /// Parts of the partition (k).
        folds: usize,
    },
}

impl Default for HoldOut {
    /// Nothing held out.
    fn default() -> Self {
        Self::Share(0.0)
    }
}

impl HoldOut {
    /// Why this cannot be used, if it cannot.
    fn problem(self) -> Option<String> {
        match self {
            Self::Share(share) if !(0.0..0.9).contains(&share) => {
                Some(format!("holdout must be a share in [0, 0.9), got {share}"))
            }
            Self::Fold { folds, .. } if folds < 2 => {
                Some(format!("holdout.folds must be at least 2 (k-fold cross-validation), got {folds}"))
            }
            Self::Fold { fold, folds } if fold >= folds => {
                Some(format!("holdout.fold counts from 0 and must be below holdout.folds = {folds}, got {fold}"))
            }
            _ => None,
        }
    }
}

/// What decides between iterations whose walk scores tie (within
/// `walk_score_tolerance`) when the best iteration is picked; both are
/// measured on the held-out demonstrations, which the fit does not see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TieBreak {
    /// The higher held-out log-likelihood per step (change 17; `--study`,
    /// and run files written before change 19).
    #[default]
    Likelihood,
    /// The smaller mean Procrustes disparity of the arriving rollouts to
    /// their nearest held-out demonstration (`holdout_procrustes`): once
    /// iterations walk alike by arrival, length and walls, their paths'
    /// shapes still differ between iterations. The fast and full
    /// protocols' (docs/irl.md, change 19).
    PathShape,
    /// The smaller KS statistic between the rollouts' speeds and the
    /// held-out demonstrations' (`holdout_speed_ks`): of iterations that walk
    /// alike by arrival, length and walls, the one whose pace is the
    /// people's. Tried and left (docs/irl.md, change 20: it costs the
    /// paths' shape).
    SpeedKs,
}

/// Where IRL's episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeStart {
    /// The scenario's start rule (region, heading rule, `initial_speed`),
    /// as the reference study did.
    #[default]
    Scenario,
    /// A fitted demonstration's first state (position, speed and heading),
    /// drawn uniformly: the initial-state distribution of the
    /// demonstrations, which maximum-entropy IRL matches f_pi under. From
    /// the scenario's standing start the learned pedestrian had to learn to
    /// set off, which no demonstration shows (people enter a recorded
    /// corridor walking): on HERMES uo-050-180-180 seed 2 it stood still in
    /// 38% of its steps (docs/irl.md, change 12).
    Demonstrated,
}

impl IrlConfig {
    /// The fast protocol: a few minutes on a 2-core laptop.
    pub fn fast() -> Self {
        Self {
            iterations: 30,
            first_episodes: 3_000,
            // 1,800: with 600 the warm-started learner stopped far from the
            // soft-optimal policy for theta: the maze's corridor came only
            // after a plateau of 10-25 iterations on the shortcut, and walls
            // were touched in more than 1% of the steps in 5 of 40 runs
            // (seeds 0-4); with 1,800 in none (docs/irl.md, change 15).
            episodes: 1_800,
            warm_start: true,
            learning_rate: 0.6,
            learning_rate_decay: 0.05,
            weight_decay: 0.2,
            // No penalty on the wall weight: with 0.2 it fell back towards 0
            // as soon as the policy stopped touching walls, and the contacts
            // came back (bo-360-050-050 seed 5: -6.3 at iteration 3, -0.6
            // at 29). Over the 80 runs of docs/irl.md (change 14), steps
            // clear of walls >= 99% in 72 runs against 55.
            wall_weight_decay: Some(0.0),
            // No penalty on the action weights either: the policy can
            // always match how often the demonstrators change speed and
            // heading, and with 0.2 it took changes no demonstrator takes
            // (bo-360-050-050: 5.8 in f_pi against 0.04 in f_demo). Over
            // the 80 runs of docs/irl.md (change 18) the calibrated
            // held-out likelihood rose in 75 and the paths came at least
            // as close as the baseline's in all 80 (before: 78).
            action_weight_decay: Some(0.0),
            rollouts: 200,
            prototypes: PrototypeConfig::default(),
            sigma: None,
            sigma_per_spacing: None,
            sigma_max: None,
            bias_feature: true,
            goal_feature: true,
            action_features: true,
            wall_feature: true,
            wall_margin: default_wall_margin(),
            // Touching walls priced apart from passing close: the
            // wall-proximity feature alone cannot tell the two where the
            // demonstrators walk close to walls (boa-300-050-070), and with
            // paces walls were touched in more than 1% of the steps in 14
            // of 80 runs (docs/irl.md, change 16).
            contact_feature: true,
            speed_bands: 0,
            // Each walker keeps a pace: speed KS <= 0.2 in 57 of 80 runs
            // without, as every rollout settled at the one speed the reward
            // preferred where it walked (docs/irl.md, change 16).
            pace: true,
            pace_sensing: PaceSensing::Speed,
            pace_share: default_pace_share(),
            lane: false,
            lane_share: default_lane_share(),
            lane_sensing: LaneSensing::Scale,
            destination_neighbours: 0,
            destination_beyond: 0.0,
            holdout: HoldOut::Share(0.2),
            adaptive_step: false,
            // gamma 0.97: a look-ahead of 1 / (1 - gamma) = 33 control steps
            // (8 s on the HERMES corridors, 17 s in the maze) spans a whole
            // demonstrated walk, so f_demo and f_pi see how and when a walk
            // arrives. At the study's 0.9 (2.5 s on HERMES) arriving late
            // cost almost nothing: the goal feature of a 9 s walk is 0.2,
            // and on the longer corridors the learned pedestrian wandered
            // (uo-060-180-180: path length up to 1.34 times the real).
            soft_q: SoftQConfig { gamma: 0.97, uniform_start: true, shared_update: 1.0, ..SoftQConfig::default() },
            // 1,800 episodes per iteration are below any sensible minimum.
            early_stop: None,
            episode_start: EpisodeStart::Demonstrated,
            // A fifth of the forward learner's episodes start near states
            // the demonstrations visit: with paces and the contact feature
            // the maze's learner found the corridor the reward favoured
            // only at iterations 14-29, and lost it again in the last ten
            // iterations of 5 of 10 seeds (docs/irl.md, change 16).
            exploring_starts: 0.2,
            exploring_radius: default_exploring_radius(),
            // Each demonstrated start drawn in proportion to one over the
            // fitted starts within 1 m: where a few walkers started away
            // from the crowd, the learner trained from their starts so
            // rarely that it missed their ways (the reward prefers them),
            // and its paths from there strayed from every real one
            // (docs/irl.md, change 21). Starts all within 1 m of each
            // other (the maze, most HERMES corridors) train as before.
            start_balance_radius: 1.0,
            // The best iteration: the walk score counts walls and ties
            // within 0.01 go to the held-out log-likelihood; the exact
            // maximum picked iterations 2-5 in 4 of 80 runs, whose
            // rollouts touched walls and strayed past the goal
            // (docs/irl.md, change 17).
            walk_score_walls: true,
            walk_score_speed: false,
            walk_score_tolerance: 0.01,
            // Not widened to the held-out walks' noise: it mends one run
            // and breaks two (docs/irl.md, "Tried: the tolerance at the
            // held-out walks' noise").
            walk_score_noise_tolerance: false,
            walk_score_held_out_starts: false,
            // Near ties go to the path shape against the held-out
            // demonstrations: the likeliest of the near ties walked no
            // closer to the people's paths than the others
            // (docs/irl.md, change 19).
            walk_score_tie_break: TieBreak::PathShape,
            // Walk scores averaged over 3 iterations: on seeds not used to
            // choose it, one iteration's score alone still picked early
            // iterations whose later ones walked like the people, and ties
            // to the speeds instead cost the paths' shape (docs/irl.md,
            // change 20).
            walk_score_window: 3,
            revisit_stuck: 0.0,
            seed: 0,
        }
    }

    /// The reference study's budget: 100 iterations of up to 20,000 Soft Q
    /// episodes each, 128 prototypes, 64 tilings. Each iteration starts
    /// from the previous Q-function and ends once its learning curve is
    /// flat ([`ConvergenceRule::default`]); the learning rate decays as in
    /// the fast protocol. The study's own choices are [`Self::study`]:
    /// learning from scratch takes 51 s per iteration here (85 minutes in
    /// all), and with a constant learning rate the route share, once at
    /// 100%, collapses again (measured at iteration 14 of a warm-started
    /// run), the oscillation the study reported.
    pub fn full() -> Self {
        Self {
            iterations: 100,
            first_episodes: 20_000,
            episodes: 20_000,
            early_stop: Some(ConvergenceRule::default()),
            ..Self::fast()
        }
    }

    /// The reference study's protocol as published: 100 iterations of
    /// 20,000 episodes from scratch, constant learning rate, no stop rule.
    pub fn study() -> Self {
        let full = Self::full();
        Self {
            warm_start: false,
            learning_rate_decay: 0.0,
            weight_decay: 0.0,
            wall_weight_decay: None,
            action_weight_decay: None,
            early_stop: None,
            holdout: HoldOut::default(),
            adaptive_step: false,
            goal_feature: false,
            action_features: false,
            wall_feature: false,
            contact_feature: false,
            speed_bands: 0,
            pace: false,
            pace_sensing: PaceSensing::Speed,
            pace_share: default_pace_share(),
            lane: false,
            lane_share: default_lane_share(),
            lane_sensing: LaneSensing::Scale,
            destination_neighbours: 0,
            destination_beyond: 0.0,
            episode_start: EpisodeStart::Scenario,
            exploring_starts: 0.0,
            start_balance_radius: 0.0,
            walk_score_walls: false,
            walk_score_speed: false,
            walk_score_tolerance: 0.0,
            walk_score_noise_tolerance: false,
            walk_score_held_out_starts: false,
            walk_score_tie_break: TieBreak::Likelihood,
            walk_score_window: 1,
            revisit_stuck: 0.0,
            soft_q: SoftQConfig {
                gamma: SoftQConfig::default().gamma,
                uniform_start: false,
                shared_update: 0.0,
                ..full.soft_q.clone()
            },
            ..full
        }
    }

    /// Checks the settings; the message names the field.
    pub fn validate(&self) -> Result<(), IrlError> {
        let bad = |m: String| Err(IrlError::Config(m));
        if self.iterations == 0 {
            return bad("iterations must be at least 1".into());
        }
        if self.first_episodes == 0 || self.episodes == 0 {
            return bad("episodes per iteration must be at least 1".into());
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(format!("the learning rate must be positive, got {}", self.learning_rate));
        }
        if !(self.learning_rate_decay.is_finite() && self.learning_rate_decay >= 0.0) {
            return bad(format!("the learning-rate decay must be non-negative, got {}", self.learning_rate_decay));
        }
        if let Some(problem) = self.holdout.problem() {
            return bad(problem);
        }
        if !(self.weight_decay.is_finite() && self.weight_decay >= 0.0) {
            return bad(format!("weight_decay must be non-negative, got {}", self.weight_decay));
        }
        for (name, decay) in
            [("wall_weight_decay", self.wall_weight_decay), ("action_weight_decay", self.action_weight_decay)]
        {
            if let Some(decay) = decay {
                if !(decay.is_finite() && decay >= 0.0) {
                    return bad(format!("{name} must be non-negative, got {decay}"));
                }
            }
        }
        if !(self.wall_margin.is_finite() && self.wall_margin > 0.0) {
            return bad(format!("wall_margin must be a positive distance in metres, got {}", self.wall_margin));
        }
        if !self.pace_sensing.is_speed() && !self.pace {
            return bad("pace_sensing needs pace = true: without paces there is none to sense".into());
        }
        if !is_share(self.pace_share) {
            return bad(format!("pace_share must be a share in (0, 1], got {}", self.pace_share));
        }
        if self.pace_share != PaceModel::FULL_SHARE && !self.pace {
            return bad("pace_share needs pace = true: without paces there is none to share".into());
        }
        if self.lane && !self.pace {
            return bad("lane needs pace = true: a walker's lane is sensed with their pace".into());
        }
        if self.destination_neighbours > 0 && !self.pace {
            return bad(
                "destination_neighbours needs pace = true: a walker's destination is drawn with their pace".into()
            );
        }
        if !(self.destination_beyond.is_finite() && self.destination_beyond >= 0.0) {
            return bad(format!("destination_beyond must be a distance >= 0 m, got {}", self.destination_beyond));
        }
        if self.destination_beyond != 0.0 && self.destination_neighbours == 0 {
            return bad(
                "destination_beyond needs destination_neighbours > 0: without destinations there is none to move"
                    .into(),
            );
        }
        if !is_share(self.lane_share) {
            return bad(format!("lane_share must be a share in (0, 1], got {}", self.lane_share));
        }
        if self.lane_share != crate::world::LaneModel::FULL_SHARE && !self.lane {
            return bad("lane_share needs lane = true: without lanes there is none to share".into());
        }
        if !self.lane_sensing.is_scale() && !self.lane {
            return bad("lane_sensing needs lane = true: without lanes there is none to sense".into());
        }
        if self.lane_sensing == LaneSensing::Offset && !self.pace_sensing.is_speed() {
            return bad("lane_sensing = \"offset\" needs pace_sensing = \"speed\": a state holds one walker's own \
                        dimension, the pace or the lane offset"
                .into());
        }
        if self.speed_bands == 1 {
            return bad("speed_bands must be 0 (none) or at least 2: a band is as wide as the bands' spacing".into());
        }
        if !(0.0..=1.0).contains(&self.revisit_stuck) {
            return bad(format!("revisit_stuck must be a share in [0, 1], got {}", self.revisit_stuck));
        }
        if self.walk_score_window == 0 {
            return bad("walk_score_window must be at least 1 iteration (1 compares each iteration's own score)".into());
        }
        if !(0.0..1.0).contains(&self.walk_score_tolerance) {
            return bad(format!(
                "walk_score_tolerance must be a walk-score difference in [0, 1), got {}",
                self.walk_score_tolerance
            ));
        }
        if !(0.0..=1.0).contains(&self.exploring_starts) {
            return bad(format!("exploring_starts must be a share in [0, 1], got {}", self.exploring_starts));
        }
        if !(self.exploring_radius.is_finite() && self.exploring_radius > 0.0) {
            return bad(format!(
                "exploring_radius must be a positive distance in metres, got {}",
                self.exploring_radius
            ));
        }
        if !(self.start_balance_radius.is_finite() && self.start_balance_radius >= 0.0) {
            return bad(format!(
                "start_balance_radius must be a distance in metres, 0 or more, got {}",
                self.start_balance_radius
            ));
        }
        if self.exploring_starts > 0.0 && self.episode_start != EpisodeStart::Demonstrated {
            return bad("exploring_starts needs episode_start = \"demonstrated\" (it moves the demonstrations' \
                        visited states)"
                .into());
        }
        if self.rollouts < 2 {
            return bad("rollouts must be at least 2 (for a standard error)".into());
        }
        if let Some(sigma) = self.sigma {
            if !(sigma.is_finite() && sigma > 0.0) {
                return bad(format!("sigma must be positive, got {sigma}"));
            }
        }
        // Both shape only the width derived from the prototype spacing.
        for (key, value) in [("sigma_per_spacing", self.sigma_per_spacing), ("sigma_max", self.sigma_max)] {
            let Some(value) = value else { continue };
            if !(value.is_finite() && value > 0.0) {
                return bad(format!("{key} must be positive, got {value}"));
            }
            if self.sigma.is_some() {
                return bad(format!(
                    "sigma and {key} both set: {key} shapes only the width derived from the prototype spacing, \
                     sigma is the width itself"
                ));
            }
        }
        if let Some(rule) = &self.early_stop {
            rule.validate().map_err(IrlError::Config)?;
        }
        self.soft_q.validate().map_err(IrlError::Config)
    }

    /// Learning rate of iteration `i`.
    pub fn learning_rate_at(&self, i: u32) -> f64 {
        self.learning_rate / (1.0 + self.learning_rate_decay * f64::from(i))
    }

    /// Soft Q-learning episodes of iteration `i`.
    pub fn episodes_at(&self, i: u32) -> u64 {
        if i == 0 || !self.warm_start {
            self.first_episodes
        } else {
            self.episodes
        }
    }
}

/// IRL settings that passed [`IrlConfig::check`]: only these start a run,
/// so no run ever validates by convention. The discount `gamma` (also that
/// of the feature expectations), the soft-max temperature and the goal
/// bonus are the run's own.
#[derive(Debug, Clone, PartialEq)]
pub struct IrlParams(IrlConfig);

impl IrlConfig {
    /// Checks the settings and returns them as [`IrlParams`]; the message
    /// names the field.
    pub fn check(self) -> Result<IrlParams, IrlError> {
        self.validate()?;
        Ok(IrlParams(self))
    }
}

impl IrlParams {
    /// The settings.
    pub fn config(&self) -> &IrlConfig {
        &self.0
    }

    /// Discount per control step of the forward learner and of the feature
    /// expectations.
    pub fn gamma(&self) -> f64 {
        self.0.soft_q.gamma
    }

    /// Soft-max temperature of the learned policy.
    pub fn temperature(&self) -> f64 {
        self.0.soft_q.temperature
    }

    /// Reward bonus on reaching the goal.
    pub fn goal_bonus(&self) -> f64 {
        self.0.soft_q.goal_bonus
    }
}

impl std::ops::Deref for IrlParams {
    type Target = IrlConfig;

    fn deref(&self) -> &IrlConfig {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn change_16_is_on_in_fast_and_full_and_off_in_the_study() {
        for config in [IrlConfig::fast(), IrlConfig::full()] {
            assert_eq!(config.exploring_starts, 0.2);
            assert!(config.pace && config.contact_feature);
            assert!(config.validate().is_ok());
        }
        let study = IrlConfig::study();
        assert_eq!(study.exploring_starts, 0.0);
        assert!(!study.pace && !study.contact_feature && !study.walk_score_walls);
        // Settings and checkpoints written before the keys existed load
        // with them off, as those runs ran.
        let mut json = serde_json::to_value(IrlConfig::fast()).unwrap();
        let object = json.as_object_mut().unwrap();
        for key in ["exploring_starts", "exploring_radius", "walk_score_walls", "pace", "contact_feature"] {
            object.remove(key);
        }
        let old = serde_json::from_value::<IrlConfig>(json).unwrap();
        let before = IrlConfig {
            exploring_starts: 0.0,
            pace: false,
            contact_feature: false,
            walk_score_walls: false,
            ..IrlConfig::fast()
        };
        assert_eq!(old, before);
    }

    #[test]
    fn change_17_picks_with_walls_and_a_tolerance_in_fast_and_full_and_not_in_the_study() {
        for config in [IrlConfig::fast(), IrlConfig::full()] {
            assert!(config.walk_score_walls);
            assert_eq!(config.walk_score_tolerance, 0.01);
        }
        let study = IrlConfig::study();
        assert!(!study.walk_score_walls);
        assert_eq!(study.walk_score_tolerance, 0.0);
        // Run files written before change 17 pick as they did.
        let mut json = serde_json::to_value(IrlConfig::fast()).unwrap();
        let object = json.as_object_mut().unwrap();
        for key in ["walk_score_walls", "walk_score_tolerance"] {
            object.remove(key);
        }
        let old = serde_json::from_value::<IrlConfig>(json).unwrap();
        assert_eq!(old, IrlConfig { walk_score_walls: false, walk_score_tolerance: 0.0, ..IrlConfig::fast() });
        for tolerance in [-0.01, 1.0, f64::NAN] {
            let config = IrlConfig { walk_score_tolerance: tolerance, ..IrlConfig::fast() };
            let message = config.validate().unwrap_err().to_string();
            assert!(message.contains("walk_score_tolerance"), "{message}");
        }
    }

    #[test]
    fn the_tried_pick_options_are_off_and_unwritten_by_default_and_round_trip_when_on() {
        for config in [IrlConfig::fast(), IrlConfig::full(), IrlConfig::study()] {
            assert!(!config.walk_score_noise_tolerance && !config.walk_score_held_out_starts);
            // Off, run files are written as before they existed.
            let json = serde_json::to_value(&config).unwrap();
            for key in ["walk_score_noise_tolerance", "walk_score_held_out_starts"] {
                assert!(json.get(key).is_none(), "{key}: {json}");
            }
        }
        let noise = IrlConfig { walk_score_noise_tolerance: true, ..IrlConfig::fast() };
        let starts = IrlConfig { walk_score_held_out_starts: true, ..IrlConfig::fast() };
        for (key, on) in [("walk_score_noise_tolerance", noise), ("walk_score_held_out_starts", starts)] {
            let json = serde_json::to_value(&on).unwrap();
            assert_eq!(json[key], serde_json::json!(true));
            assert_eq!(serde_json::from_value::<IrlConfig>(json).unwrap(), on);
        }
    }

    #[test]
    fn changes_19_and_20_break_ties_by_the_path_shape_of_a_3_iteration_walk_score_in_fast_and_full_only() {
        for config in [IrlConfig::fast(), IrlConfig::full()] {
            assert_eq!(config.walk_score_tie_break, TieBreak::PathShape);
            assert_eq!(config.walk_score_window, 3);
            config.validate().unwrap();
        }
        assert_eq!(IrlConfig::study().walk_score_tie_break, TieBreak::Likelihood);
        assert_eq!(IrlConfig::study().walk_score_window, 1);
        // Run files written before changes 19 and 20 pick as they did.
        let mut json = serde_json::to_value(IrlConfig::fast()).unwrap();
        assert_eq!(json["walk_score_window"], serde_json::json!(3), "written when not 1");
        json.as_object_mut().unwrap().remove("walk_score_tie_break");
        json.as_object_mut().unwrap().remove("walk_score_window");
        let old = serde_json::from_value::<IrlConfig>(json).unwrap();
        assert_eq!(
            old,
            IrlConfig { walk_score_tie_break: TieBreak::Likelihood, walk_score_window: 1, ..IrlConfig::fast() }
        );
        // Without a hold-out there are no walk scores to tie, and the route
        // share picks, whatever breaks ties.
        IrlConfig { holdout: HoldOut::Share(0.0), ..IrlConfig::fast() }.validate().unwrap();
    }

    #[test]
    fn speeds_stay_out_of_the_walk_score_unless_asked_for() {
        for config in [IrlConfig::fast(), IrlConfig::full(), IrlConfig::study()] {
            assert!(!config.walk_score_speed);
        }
        // Run files written before the option pick as they did.
        let mut json = serde_json::to_value(IrlConfig { walk_score_speed: true, ..IrlConfig::fast() }).unwrap();
        json.as_object_mut().unwrap().remove("walk_score_speed");
        assert_eq!(serde_json::from_value::<IrlConfig>(json).unwrap(), IrlConfig::fast());
        IrlConfig { walk_score_speed: true, ..IrlConfig::fast() }.validate().unwrap();
    }

    #[test]
    fn change_18_leaves_the_action_weights_undecayed_in_fast_and_full_and_not_in_the_study() {
        for config in [IrlConfig::fast(), IrlConfig::full()] {
            assert_eq!(config.action_weight_decay, Some(0.0));
            assert_eq!(config.weight_decay, 0.2, "the other weights keep theirs");
        }
        assert_eq!(IrlConfig::study().action_weight_decay, None);
        // Run files written before change 18 decay them as they did.
        let mut json = serde_json::to_value(IrlConfig::fast()).unwrap();
        json.as_object_mut().unwrap().remove("action_weight_decay");
        let old = serde_json::from_value::<IrlConfig>(json).unwrap();
        assert_eq!(old, IrlConfig { action_weight_decay: None, ..IrlConfig::fast() });
    }

    #[test]
    fn exploring_starts_are_checked() {
        let with = |share: f64, radius: f64, start: EpisodeStart| IrlConfig {
            exploring_starts: share,
            exploring_radius: radius,
            episode_start: start,
            ..IrlConfig::fast()
        };
        assert!(with(0.2, 1.0, EpisodeStart::Demonstrated).validate().is_ok());
        for (bad, field) in [
            (with(1.5, 1.0, EpisodeStart::Demonstrated), "exploring_starts"),
            (with(-0.1, 1.0, EpisodeStart::Demonstrated), "exploring_starts"),
            (with(0.2, 0.0, EpisodeStart::Demonstrated), "exploring_radius"),
            (with(0.2, f64::NAN, EpisodeStart::Demonstrated), "exploring_radius"),
            (with(0.2, 1.0, EpisodeStart::Scenario), "episode_start"),
        ] {
            let message = bad.validate().unwrap_err().to_string();
            assert!(message.contains(field), "{message}");
        }
        assert!(with(0.0, 1.0, EpisodeStart::Scenario).validate().is_ok(), "off, any start");
    }

    #[test]
    fn change_21_balances_the_starts_within_a_metre_in_fast_and_full_only() {
        for config in [IrlConfig::fast(), IrlConfig::full()] {
            assert_eq!(config.start_balance_radius, 1.0);
            config.validate().unwrap();
        }
        assert_eq!(IrlConfig::study().start_balance_radius, 0.0);
        // Always written: a settings file that pins 0 on the fast protocol
        // reads back as 0, not as the protocol's 1.
        let off = IrlConfig { start_balance_radius: 0.0, ..IrlConfig::fast() };
        assert_eq!(serde_json::to_value(&off).unwrap()["start_balance_radius"], 0.0);
        // Run files written before change 21 train as they did.
        let mut json = serde_json::to_value(IrlConfig::fast()).unwrap();
        json.as_object_mut().unwrap().remove("start_balance_radius");
        assert_eq!(serde_json::from_value::<IrlConfig>(json).unwrap(), off);
        let with = |radius: f64| IrlConfig { start_balance_radius: radius, ..IrlConfig::fast() };
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let message = with(bad).validate().unwrap_err().to_string();
            assert!(message.contains("start_balance_radius"), "{message}");
        }
    }
}
