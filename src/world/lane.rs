//! A walker's lane: the wall clearance they keep, and how the agent senses
//! the walls against it.
//!
//! Real walkers in a corridor keep the lane they enter in; one learned
//! reward over the sensed wall distances would have every walker seek the
//! one clearance it rewards most. With a [`LaneModel`] each walker keeps a
//! clearance `c` of their own and senses the walls against it, as
//! [`PaceModel`](super::PaceModel) has each at ease at their own pace:
//! [`LaneSensing`] says how.

use serde::{Deserialize, Serialize};

use super::preference::{full_share, is_full_share, is_share, PreferenceLine, WalkPreference, FULL_SHARE};

/// Wall clearances of demonstrated walkers: a least-squares line of the
/// clearance a walk keeps (its median nearest-wall distance) on the one it
/// enters with, and the walks' residuals about it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneModel {
    /// Kept clearances (m) on entry clearances (m); its reference is the
    /// mean kept clearance, which a walker at their own clearance senses.
    pub line: PreferenceLine,
    /// How much of a walker's difference from the reference clearance they
    /// sense (`irl.lane_share`): 1 senses their clearance fully.
    #[serde(default = "full_share", skip_serializing_if = "is_full_share")]
    pub share: f64,
    /// How a walker senses the walls against their clearance
    /// (`irl.lane_sensing`).
    #[serde(default, skip_serializing_if = "LaneSensing::is_scale")]
    pub sensing: LaneSensing,
}

/// How a walker senses the walls against the clearance they keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneSensing {
    /// Every wall distance `d` as `d * reference / c`, so that each walker
    /// is at ease at their own clearance in one learned reward; contact
    /// still reads as 0.
    #[default]
    Scale,
    /// The walls plainly, and the nearest wall's distance minus `c` (the
    /// lane offset) as a state dimension after them that the reward's
    /// prototypes and the Q-function both see.
    Offset,
}

impl LaneSensing {
    /// True for [`LaneSensing::Scale`], the default.
    pub fn is_scale(&self) -> bool {
        *self == Self::Scale
    }
}

impl LaneModel {
    /// [`Self::share`] of a walker sensing their clearance fully.
    pub const FULL_SHARE: f64 = FULL_SHARE;

    /// Fits the model to `walks` (entry clearance, median clearance);
    /// `None` with fewer than two walks that keep a positive clearance.
    pub fn fit(walks: &[WalkPreference]) -> Option<Self> {
        PreferenceLine::fit(walks).map(|line| Self { line, share: Self::FULL_SHARE, sensing: LaneSensing::Scale })
    }

    /// This model with its walkers sensing the walls as `sensing` says.
    pub fn sensed_as(mut self, sensing: LaneSensing) -> Self {
        self.sensing = sensing;
        self
    }

    /// This model with its walkers sensing `share` of their difference
    /// from the reference clearance.
    pub fn sharing(mut self, share: f64) -> Self {
        self.share = share;
        self
    }

    /// The clearance of a walker entering `entry` metres from the nearest
    /// wall, for `draw` uniform in `[0, 1)` (see [`PreferenceLine::draw`]).
    pub fn draw(&self, entry: f64, draw: f64) -> f64 {
        self.line.draw(entry, draw)
    }

    /// The clearance a walker keeping `clearance` senses: moved towards
    /// the reference by [`Self::share`].
    pub fn sensed_clearance(&self, clearance: f64) -> f64 {
        self.line.sensed(clearance, self.share)
    }

    /// What a walker keeping `clearance` multiplies wall distances by to
    /// sense them: with [`LaneSensing::Scale`] the reference over their
    /// sensed clearance, otherwise (or for a clearance that is not
    /// positive) 1.
    pub fn wall_scale(&self, clearance: f64) -> f64 {
        let sensed = self.sensed_clearance(clearance);
        if self.sensing.is_scale() && sensed > 0.0 {
            self.line.reference / sensed
        } else {
            1.0
        }
    }

    /// The clearance whose difference to the nearest wall a walker keeping
    /// `clearance` senses as a state dimension (with
    /// [`LaneSensing::Offset`]).
    pub fn offset_clearance(&self, clearance: f64) -> Option<f64> {
        (self.sensing == LaneSensing::Offset).then(|| self.sensed_clearance(clearance))
    }

    /// Whether every number is finite, the clearances positive and the
    /// share in `(0, 1]`.
    pub fn is_valid(&self) -> bool {
        self.line.is_valid() && is_share(self.share)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_walker_senses_the_walls_at_their_own_clearance_as_the_reference() {
        let walks = [(0.2, 0.25), (0.4, 0.45), (0.6, 0.62), (0.3, 0.3)]
            .map(|(entry, preferred)| WalkPreference { entry, preferred });
        let lane = LaneModel::fit(&walks).unwrap();
        assert!(lane.line.slope > 0.5, "people keep the lane they enter in: {:?}", lane.line);
        let reference = lane.line.reference;
        for clearance in [0.25, 0.45, 0.62] {
            assert!((clearance * lane.wall_scale(clearance) - reference).abs() < 1e-12);
        }
        // A walker entering near a wall keeps nearer it than one entering mid-way.
        assert!(lane.draw(0.2, 0.5) < lane.draw(0.6, 0.5));
        assert_eq!(lane.wall_scale(0.0), 1.0);
        assert!(lane.is_valid());
        // Half the difference sensed: nearer 1, on the same side of it.
        let half = lane.clone().sharing(0.5);
        assert!((half.wall_scale(0.25) - reference / (reference + 0.5 * (0.25 - reference))).abs() < 1e-12);
        assert!(1.0 < half.wall_scale(0.25) && half.wall_scale(0.25) < lane.wall_scale(0.25));
        assert!(!lane.clone().sharing(0.0).is_valid() && !lane.clone().sharing(1.5).is_valid());
        assert_eq!(lane.offset_clearance(0.25), None);
        // Sensing the offset, the walls are not scaled.
        let offset = lane.sensed_as(LaneSensing::Offset);
        assert_eq!((offset.wall_scale(0.25), offset.offset_clearance(0.25)), (1.0, Some(0.25)));
    }
}
