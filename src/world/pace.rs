//! A walker's pace: the speed they prefer, and how the agent senses its own
//! speed against it.
//!
//! Real walkers keep the speed they prefer, and preferences differ between
//! people more than a walker's speed drifts within a walk. With a
//! [`PaceModel`] the agent senses its speed scaled to the population's
//! reference pace (`speed * reference / pace`), so one learned reward and
//! Q-function serve slow and fast walkers alike; each episode draws the
//! walker's pace from what the demonstrations showed, given the speed the
//! walker enters with. [`PaceSensing`] gives the other ways tried: the
//! pace as a state dimension of the Q-function, the reward, or both.

use serde::{Deserialize, Serialize};

use super::state::StateVector;

/// One demonstrated walk as the pace model learns from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkPace {
    /// Speed at the walk's first state, m/s.
    pub entry_speed: f64,
    /// The walker's pace: the median speed over the walk, m/s.
    pub pace: f64,
}

/// Paces of demonstrated walkers: a least-squares line of pace on entry
/// speed and the walks' residuals about it, drawn from at random.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaceModel {
    /// The mean demonstrated pace, m/s: a walker at their own pace senses
    /// this speed.
    pub reference: f64,
    /// Pace at entry speed 0, m/s.
    pub intercept: f64,
    /// Pace gained per m/s of entry speed.
    pub slope: f64,
    /// Each demonstrated walk's pace minus the line's, m/s.
    pub residuals: Vec<f64>,
    /// Slowest and fastest demonstrated pace, m/s; drawn paces stay in it.
    pub range: [f64; 2],
    /// Slowest and fastest demonstrated entry speed, m/s: the line is not
    /// extended past them.
    pub entry_range: [f64; 2],
    /// How a walker senses their pace (`irl.pace_sensing`).
    #[serde(default, skip_serializing_if = "PaceSensing::is_speed")]
    pub sensing: PaceSensing,
    /// How much of a walker's difference from the reference pace they sense
    /// (`irl.pace_share`): 1 senses their pace fully, 0 not at all.
    #[serde(default = "full_share", skip_serializing_if = "is_full_share")]
    pub share: f64,
}

fn full_share() -> f64 {
    PaceModel::FULL_SHARE
}

fn is_full_share(share: &f64) -> bool {
    *share == PaceModel::FULL_SHARE
}

/// How a walker senses their pace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaceSensing {
    /// Their speed against it (`speed * reference / pace`), so that one
    /// reward and Q-function serve slow and fast walkers alike.
    #[default]
    Speed,
    /// Their speed against it, and the pace (m/s) as a state dimension of
    /// the learned Q-function after the walls, so that walkers of different
    /// paces in one sensed state can act differently; the reward does not
    /// see it.
    SpeedAndDimension,
    /// Their plain speed, and the pace (m/s) as a state dimension that
    /// both the reward's prototypes and the Q-function see: the reward can
    /// tell what speed a walker of each pace keeps where.
    Dimension,
    /// Their plain speed, and the pace (m/s) as a state dimension that
    /// only the reward's prototypes see; the Q-function does not tile it.
    RewardDimension,
}

impl PaceSensing {
    /// True for [`PaceSensing::Speed`], the default.
    pub fn is_speed(&self) -> bool {
        *self == Self::Speed
    }
}

/// What a walker of some pace senses of it: the factor on their sensed
/// speed, and the pace appended to their state when it is a dimension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkerSenses {
    /// What the sensed speed is multiplied by.
    pub speed_scale: f64,
    /// The pace (m/s) appended after the walls, if it is a dimension.
    pub pace: Option<f64>,
}

impl WalkerSenses {
    /// A walker without a pace: plain speed, nothing appended.
    pub const PLAIN: Self = Self { speed_scale: 1.0, pace: None };

    /// `state`, sensed plainly, as this walker senses it.
    pub fn sense(&self, state: &StateVector) -> StateVector {
        let state = state.with_speed_scaled(self.speed_scale);
        match self.pace {
            Some(pace) => state.with_pace(pace),
            None => state,
        }
    }
}

/// How many standard errors the line's slope must lie from 0 to be kept
/// (about the 95% two-sided level): a slope that noise could give, as from
/// walks that all start at rest, would spread paces by noise in entry
/// speeds.
pub const SLOPE_T_MIN: f64 = 2.0;

impl PaceModel {
    /// [`Self::share`] of a walker sensing their pace fully.
    pub const FULL_SHARE: f64 = 1.0;

    /// Fits the model to `walks`; `None` with fewer than two walks with a
    /// positive pace (no spread to learn).
    pub fn fit(walks: &[WalkPace]) -> Option<Self> {
        let walks: Vec<WalkPace> =
            walks.iter().copied().filter(|w| w.pace.is_finite() && w.pace > 0.0 && w.entry_speed.is_finite()).collect();
        if walks.len() < 2 {
            return None;
        }
        let n = walks.len() as f64;
        let mean_entry = walks.iter().map(|w| w.entry_speed).sum::<f64>() / n;
        let reference = walks.iter().map(|w| w.pace).sum::<f64>() / n;
        let covariance: f64 = walks.iter().map(|w| (w.entry_speed - mean_entry) * (w.pace - reference)).sum();
        let entry_variance: f64 = walks.iter().map(|w| (w.entry_speed - mean_entry).powi(2)).sum();
        let pace_variance: f64 = walks.iter().map(|w| (w.pace - reference).powi(2)).sum();
        // The slope's t statistic from the correlation r:
        // t = r sqrt((n - 2) / (1 - r^2)); flat unless it is significant.
        let r2 = if entry_variance > 0.0 && pace_variance > 0.0 {
            covariance * covariance / (entry_variance * pace_variance)
        } else {
            0.0
        };
        // Two walks always lie on a line: no degree of freedom to test it.
        let t2 = match n {
            n if n <= 2.0 => 0.0,
            n if r2 < 1.0 => r2 * (n - 2.0) / (1.0 - r2),
            _ => f64::INFINITY,
        };
        let slope = if r2 > 0.0 && t2 >= SLOPE_T_MIN * SLOPE_T_MIN { covariance / entry_variance } else { 0.0 };
        let intercept = reference - slope * mean_entry;
        let residuals = walks.iter().map(|w| w.pace - (intercept + slope * w.entry_speed)).collect();
        let span = |value: fn(&WalkPace) -> f64| {
            walks.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], w| [lo.min(value(w)), hi.max(value(w))])
        };
        Some(Self {
            reference,
            intercept,
            slope,
            residuals,
            range: span(|w| w.pace),
            entry_range: span(|w| w.entry_speed),
            sensing: PaceSensing::Speed,
            share: full_share(),
        })
    }

    /// This model with its walkers sensing their pace as `sensing` says.
    pub fn sensed_as(mut self, sensing: PaceSensing) -> Self {
        self.sensing = sensing;
        self
    }

    /// This model with its walkers sensing `share` of their difference from
    /// the reference pace.
    pub fn sharing(mut self, share: f64) -> Self {
        self.share = share;
        self
    }

    /// The pace a walker of `pace` senses, moved towards the reference by
    /// [`Self::share`].
    pub fn sensed_pace(&self, pace: f64) -> f64 {
        // The full share returns `pace` itself: `reference + 1 * (pace -
        // reference)` can differ in the last bit, and runs with it stay as
        // they were before the share existed.
        if self.share == Self::FULL_SHARE {
            pace
        } else {
            self.reference + self.share * (pace - self.reference)
        }
    }

    /// Whether the pace is a state dimension (after the walls).
    pub fn in_state(&self) -> bool {
        self.sensing != PaceSensing::Speed
    }

    /// Whether the reward's prototypes see the pace dimension.
    pub fn in_reward(&self) -> bool {
        matches!(self.sensing, PaceSensing::Dimension | PaceSensing::RewardDimension)
    }

    /// Whether the learned Q-function tiles the pace dimension.
    pub fn in_q(&self) -> bool {
        matches!(self.sensing, PaceSensing::SpeedAndDimension | PaceSensing::Dimension)
    }

    /// What a walker of `pace` senses of it, as [`Self::sensing`] says.
    pub fn senses(&self, pace: f64) -> WalkerSenses {
        let pace = self.sensed_pace(pace);
        WalkerSenses { speed_scale: self.speed_scale(pace), pace: self.in_state().then_some(pace) }
    }

    /// Whether walkers sense their speed against their pace.
    pub fn scales_speed(&self) -> bool {
        matches!(self.sensing, PaceSensing::Speed | PaceSensing::SpeedAndDimension)
    }

    /// The pace of a walker entering at `entry_speed`: the line (at the
    /// nearest demonstrated entry speed) plus the residual picked by `draw`
    /// (uniform in `[0, 1)`), kept within the demonstrated paces.
    pub fn draw(&self, entry_speed: f64, draw: f64) -> f64 {
        let residual = match self.residuals.len() {
            0 => 0.0,
            n => self.residuals[((draw * n as f64) as usize).min(n - 1)],
        };
        let entry = entry_speed.clamp(self.entry_range[0], self.entry_range[1]);
        (self.intercept + self.slope * entry + residual).clamp(self.range[0], self.range[1])
    }

    /// What a walker of `pace` multiplies their speed by to sense it (1
    /// when they sense their plain speed).
    pub fn speed_scale(&self, pace: f64) -> f64 {
        if pace > 0.0 && self.scales_speed() {
            self.reference / pace
        } else {
            1.0
        }
    }

    /// Whether every number is finite and the paces positive (a model read
    /// from a file).
    pub fn is_valid(&self) -> bool {
        let finite = [
            self.reference,
            self.intercept,
            self.slope,
            self.range[0],
            self.range[1],
            self.entry_range[0],
            self.entry_range[1],
        ]
        .iter()
        .chain(&self.residuals)
        .all(|v| v.is_finite());
        finite
            && self.share > 0.0
            && self.share <= 1.0
            && self.reference > 0.0
            && self.range[0] > 0.0
            && self.range[0] <= self.range[1]
            && self.entry_range[0] <= self.entry_range[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(entry_speed: f64, pace: f64) -> WalkPace {
        WalkPace { entry_speed, pace }
    }

    #[test]
    fn a_pace_follows_the_entry_speed_and_spreads_by_the_residuals() {
        let walks = [walk(1.0, 1.1), walk(1.2, 1.3), walk(1.4, 1.5), walk(1.6, 1.7)];
        let model = PaceModel::fit(&walks).unwrap();
        assert!((model.reference - 1.4).abs() < 1e-12);
        assert!((model.slope - 1.0).abs() < 1e-12 && (model.intercept - 0.1).abs() < 1e-12);
        assert!(model.residuals.iter().all(|r| r.abs() < 1e-12));
        assert!((model.draw(1.2, 0.5) - 1.3).abs() < 1e-12);
        // The line stops at the demonstrated entry speeds.
        assert!((model.draw(3.0, 0.5) - 1.7).abs() < 1e-12);
        assert!((model.draw(0.0, 0.5) - 1.1).abs() < 1e-12);
        assert!((model.speed_scale(1.1) - 1.4 / 1.1).abs() < 1e-12);
    }

    #[test]
    fn walks_starting_at_rest_draw_the_demonstrated_paces() {
        let walks = [walk(0.0, 1.0), walk(0.0, 1.2), walk(0.0, 1.6)];
        let model = PaceModel::fit(&walks).unwrap();
        assert_eq!(model.slope, 0.0);
        let drawn: Vec<f64> = [0.1, 0.5, 0.9].iter().map(|&u| model.draw(0.0, u)).collect();
        for (d, want) in drawn.iter().zip([1.0, 1.2, 1.6]) {
            assert!((d - want).abs() < 1e-12, "{drawn:?}");
        }
    }

    #[test]
    fn a_slope_noise_could_give_is_left_flat() {
        // Paces unrelated to entry speeds that hardly differ (walks that
        // start at rest): r = 0.26 on 4 walks, t = 0.38.
        let walks = [walk(0.10, 1.0), walk(0.11, 1.6), walk(0.12, 1.0), walk(0.13, 1.4)];
        let model = PaceModel::fit(&walks).unwrap();
        assert_eq!(model.slope, 0.0);
        assert!((model.intercept - model.reference).abs() < 1e-12);
        // A strong relation on as few walks is kept.
        let walks = [walk(1.0, 1.11), walk(1.2, 1.29), walk(1.4, 1.52), walk(1.6, 1.69)];
        assert!(PaceModel::fit(&walks).unwrap().slope > 0.9);
    }

    #[test]
    fn a_share_of_the_pace_is_sensed_nearer_the_reference() {
        let walks = [walk(0.0, 1.0), walk(0.0, 1.2), walk(0.0, 1.6)];
        let full = PaceModel::fit(&walks).unwrap();
        assert_eq!(full.share, 1.0);
        assert_eq!(full.sensed_pace(1.0), 1.0);
        let half = full.clone().sharing(0.5);
        let reference = full.reference;
        assert!((half.sensed_pace(1.0) - (reference + 0.5 * (1.0 - reference))).abs() < 1e-12);
        assert!((half.senses(1.0).speed_scale - reference / half.sensed_pace(1.0)).abs() < 1e-12);
        assert!(half.senses(1.0).speed_scale < full.senses(1.0).speed_scale);
        // A walker at the reference pace senses it whatever the share.
        assert!((half.senses(reference).speed_scale - 1.0).abs() < 1e-12);
        // Drawing is not affected: the share acts on sensing alone.
        assert_eq!(half.draw(0.0, 0.1), full.draw(0.0, 0.1));
        assert!(half.is_valid() && !full.clone().sharing(1.5).is_valid() && !full.sharing(0.0).is_valid());
    }

    #[test]
    fn too_few_walks_fit_no_model() {
        assert!(PaceModel::fit(&[]).is_none());
        assert!(PaceModel::fit(&[walk(1.0, 1.2), walk(1.0, 0.0)]).is_none());
        let two = PaceModel::fit(&[walk(1.0, 1.2), walk(1.1, 1.3)]).unwrap();
        assert!(two.is_valid());
        assert_eq!(two.slope, 0.0, "two walks test no line");
    }
}
