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

use super::destination::DestinationModel;
use super::lane::LaneModel;
use super::preference::{full_share, is_full_share, is_share, PreferenceLine, WalkPreference, FULL_SHARE};
use super::state::StateVector;
use crate::geometry::Point;

/// Paces of demonstrated walkers: a least-squares line of pace on entry
/// speed and the walks' residuals about it, drawn from at random; with
/// `irl.lane`, their wall clearances too ([`LaneModel`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "PaceFile", into = "PaceFile")]
pub struct PaceModel {
    /// Paces (m/s) on entry speeds (m/s); its reference is the mean
    /// demonstrated pace, which a walker at their own pace senses.
    pub line: PreferenceLine,
    /// How a walker senses their pace (`irl.pace_sensing`).
    pub sensing: PaceSensing,
    /// How much of a walker's difference from the reference pace they sense
    /// (`irl.pace_share`): 1 senses their pace fully, 0 not at all.
    pub share: f64,
    /// The wall clearance each walker keeps, with `irl.lane`.
    pub lane: Option<LaneModel>,
    /// Where each walker heads for in the goal, with
    /// `irl.destination_neighbours`.
    pub destination: Option<DestinationModel>,
}

/// [`PaceModel`] as `best/policy.json` and the checkpoints hold it: the
/// line's numbers flat beside the sensing, as before the line was a type.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PaceFile {
    reference: f64,
    intercept: f64,
    slope: f64,
    residuals: Vec<f64>,
    range: [f64; 2],
    entry_range: [f64; 2],
    #[serde(default, skip_serializing_if = "PaceSensing::is_speed")]
    sensing: PaceSensing,
    #[serde(default = "full_share", skip_serializing_if = "is_full_share")]
    share: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    lane: Option<LaneModel>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    destination: Option<DestinationModel>,
}

impl From<PaceFile> for PaceModel {
    fn from(f: PaceFile) -> Self {
        let line = PreferenceLine {
            reference: f.reference,
            intercept: f.intercept,
            slope: f.slope,
            residuals: f.residuals,
            range: f.range,
            entry_range: f.entry_range,
        };
        Self { line, sensing: f.sensing, share: f.share, lane: f.lane, destination: f.destination }
    }
}

impl From<PaceModel> for PaceFile {
    fn from(m: PaceModel) -> Self {
        let PreferenceLine { reference, intercept, slope, residuals, range, entry_range } = m.line;
        Self {
            reference,
            intercept,
            slope,
            residuals,
            range,
            entry_range,
            sensing: m.sensing,
            share: m.share,
            lane: m.lane,
            destination: m.destination,
        }
    }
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

/// What a walker of some pace (and lane) senses of it: the factors on
/// their sensed speed and wall distances, and their own dimension appended
/// to their state when they sense one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkerSenses {
    /// What the sensed speed is multiplied by.
    pub speed_scale: f64,
    /// What the sensed wall distances are multiplied by (see
    /// [`LaneModel`]).
    pub wall_scale: f64,
    /// The pace (m/s) appended after the walls, if it is a dimension.
    pub pace: Option<f64>,
    /// The clearance (m) whose difference to the nearest wall is appended
    /// after the walls, with [`LaneSensing::Offset`](super::LaneSensing).
    pub lane_clearance: Option<f64>,
    /// Where the walker heads for in the goal, if they have a destination
    /// of their own ([`DestinationModel`]): the
    /// goal line runs there instead of to the goal's centre.
    pub destination: Option<Point>,
}

impl WalkerSenses {
    /// A walker without a pace: plain speed and walls, nothing appended.
    pub const PLAIN: Self =
        Self { speed_scale: 1.0, wall_scale: 1.0, pace: None, lane_clearance: None, destination: None };

    /// `state`, sensed plainly, as this walker senses it.
    pub fn sense(&self, state: &StateVector) -> StateVector {
        self.append_own(state.with_speed_scaled(self.speed_scale).with_walls_scaled(self.wall_scale))
    }

    /// `state`, sensed with this walker's scales, with their own dimension
    /// (pace or lane offset) appended, if they sense one.
    pub fn append_own(&self, state: StateVector) -> StateVector {
        match (self.pace, self.lane_clearance) {
            (Some(pace), _) => state.with_pace(pace),
            (None, Some(clearance)) => state.with_lane_offset(clearance),
            (None, None) => state,
        }
    }
}

/// The dimension a walker appends to their state after the walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OwnDimension {
    /// Their pace, m/s ([`PaceSensing`] other than `speed`).
    Pace,
    /// Their lane offset, m ([`LaneSensing::Offset`](super::LaneSensing)).
    LaneOffset,
}

impl PaceModel {
    /// [`Self::share`] of a walker sensing their pace fully.
    pub const FULL_SHARE: f64 = FULL_SHARE;

    /// Fits the model to `walks` (entry speed, median speed); `None` with
    /// fewer than two walks with a positive pace (no spread to learn).
    pub fn fit(walks: &[WalkPreference]) -> Option<Self> {
        let line = PreferenceLine::fit(walks)?;
        Some(Self { line, sensing: PaceSensing::Speed, share: full_share(), lane: None, destination: None })
    }

    /// The mean demonstrated pace, m/s.
    pub fn reference(&self) -> f64 {
        self.line.reference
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

    /// This model with its walkers keeping a wall clearance drawn from
    /// `lane` (`None`: they sense the walls plainly).
    pub fn with_lane(mut self, lane: Option<LaneModel>) -> Self {
        self.lane = lane;
        self
    }

    /// This model with its walkers heading for a destination drawn from
    /// `destination` (`None`: for the goal's centre).
    pub fn with_destination(mut self, destination: Option<DestinationModel>) -> Self {
        self.destination = destination;
        self
    }

    /// The pace a walker of `pace` senses, moved towards the reference by
    /// [`Self::share`].
    pub fn sensed_pace(&self, pace: f64) -> f64 {
        self.line.sensed(pace, self.share)
    }

    /// Whether the pace is a state dimension (after the walls).
    pub fn in_state(&self) -> bool {
        self.sensing != PaceSensing::Speed
    }

    /// Whether walkers sense their lane offset as a state dimension.
    fn lane_offset(&self) -> bool {
        self.lane.as_ref().is_some_and(|lane| lane.sensing == super::LaneSensing::Offset)
    }

    /// The walker's own dimension after the walls, if there is one: the
    /// pace when it is sensed as one, else the lane offset.
    pub fn own_dimension(&self) -> Option<OwnDimension> {
        if self.in_state() {
            Some(OwnDimension::Pace)
        } else {
            self.lane_offset().then_some(OwnDimension::LaneOffset)
        }
    }

    /// Whether the reward's prototypes see the walker's own dimension.
    pub fn in_reward(&self) -> bool {
        match self.own_dimension() {
            Some(OwnDimension::Pace) => matches!(self.sensing, PaceSensing::Dimension | PaceSensing::RewardDimension),
            Some(OwnDimension::LaneOffset) => true,
            None => false,
        }
    }

    /// Whether the learned Q-function tiles the walker's own dimension.
    pub fn in_q(&self) -> bool {
        match self.own_dimension() {
            Some(OwnDimension::Pace) => matches!(self.sensing, PaceSensing::SpeedAndDimension | PaceSensing::Dimension),
            Some(OwnDimension::LaneOffset) => true,
            None => false,
        }
    }

    /// What a walker of `pace` senses of it, as [`Self::sensing`] says,
    /// and of the walls, keeping `clearance` (metres; plain walls without
    /// a lane model or a clearance).
    pub fn senses(&self, pace: f64, clearance: Option<f64>) -> WalkerSenses {
        let pace = self.sensed_pace(pace);
        let (wall_scale, lane_clearance) = match (&self.lane, clearance) {
            (Some(lane), Some(clearance)) => (lane.wall_scale(clearance), lane.offset_clearance(clearance)),
            _ => (1.0, None),
        };
        WalkerSenses {
            speed_scale: self.speed_scale(pace),
            wall_scale,
            pace: self.in_state().then_some(pace),
            lane_clearance,
            destination: None,
        }
    }

    /// Whether walkers sense their speed against their pace.
    pub fn scales_speed(&self) -> bool {
        matches!(self.sensing, PaceSensing::Speed | PaceSensing::SpeedAndDimension)
    }

    /// The pace of a walker entering at `entry_speed`: the line (at the
    /// nearest demonstrated entry speed) plus the residual picked by `draw`
    /// (uniform in `[0, 1)`), kept within the demonstrated paces.
    pub fn draw(&self, entry_speed: f64, draw: f64) -> f64 {
        self.line.draw(entry_speed, draw)
    }

    /// What a walker of `pace` multiplies their speed by to sense it (1
    /// when they sense their plain speed).
    pub fn speed_scale(&self, pace: f64) -> f64 {
        if pace > 0.0 && self.scales_speed() {
            self.line.reference / pace
        } else {
            1.0
        }
    }

    /// Whether every number is finite and the paces positive (a model read
    /// from a file).
    pub fn is_valid(&self) -> bool {
        self.line.is_valid()
            && is_share(self.share)
            && self.lane.as_ref().is_none_or(LaneModel::is_valid)
            && self.destination.as_ref().is_none_or(DestinationModel::is_valid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(entry: f64, pace: f64) -> WalkPreference {
        WalkPreference { entry, preferred: pace }
    }

    #[test]
    fn a_walker_senses_their_speed_against_their_pace() {
        let walks = [walk(1.0, 1.1), walk(1.2, 1.3), walk(1.4, 1.5), walk(1.6, 1.7)];
        let model = PaceModel::fit(&walks).unwrap();
        assert!((model.reference() - 1.4).abs() < 1e-12);
        assert!((model.draw(1.2, 0.5) - 1.3).abs() < 1e-12);
        assert!((model.speed_scale(1.1) - 1.4 / 1.1).abs() < 1e-12);
        // Without a lane the walls are sensed plainly, clearance or not.
        assert_eq!(model.senses(1.1, Some(0.3)).wall_scale, 1.0);
    }

    #[test]
    fn a_share_of_the_pace_is_sensed_nearer_the_reference() {
        let walks = [walk(0.0, 1.0), walk(0.0, 1.2), walk(0.0, 1.6)];
        let full = PaceModel::fit(&walks).unwrap();
        assert_eq!(full.share, 1.0);
        assert_eq!(full.sensed_pace(1.0), 1.0);
        let half = full.clone().sharing(0.5);
        let reference = full.reference();
        assert!((half.sensed_pace(1.0) - (reference + 0.5 * (1.0 - reference))).abs() < 1e-12);
        assert!((half.senses(1.0, None).speed_scale - reference / half.sensed_pace(1.0)).abs() < 1e-12);
        assert!(half.senses(1.0, None).speed_scale < full.senses(1.0, None).speed_scale);
        // A walker at the reference pace senses it whatever the share.
        assert!((half.senses(reference, None).speed_scale - 1.0).abs() < 1e-12);
        // Drawing is not affected: the share acts on sensing alone.
        assert_eq!(half.draw(0.0, 0.1), full.draw(0.0, 0.1));
        assert!(half.is_valid() && !full.clone().sharing(1.5).is_valid() && !full.sharing(0.0).is_valid());
    }

    #[test]
    fn the_file_keeps_the_line_flat_and_reads_back() {
        let model = PaceModel::fit(&[walk(1.0, 1.2), walk(1.1, 1.3)]).unwrap();
        let text = serde_json::to_string(&model).unwrap();
        assert!(text.starts_with("{\"reference\":") && !text.contains("line") && !text.contains("lane"), "{text}");
        assert_eq!(serde_json::from_str::<PaceModel>(&text).unwrap(), model);
        assert!(serde_json::from_str::<PaceModel>(&text.replace("slope", "slop")).is_err());
    }
}
