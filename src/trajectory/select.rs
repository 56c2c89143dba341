//! Choosing the recorded trajectories that demonstrate a scenario's task:
//! people walking the right way, from the right place to the right place,
//! during the steady part of an experiment, long enough to learn from.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{Disc, Point};
use crate::trajectory::{Trajectory, TrajectorySet};

/// An axis-aligned box on the floor, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    /// Corner with the smallest coordinates.
    pub min: Point,
    /// Corner with the largest coordinates.
    pub max: Point,
}

impl Aabb {
    /// True when `p` lies inside or on the box.
    pub fn contains(&self, p: Point) -> bool {
        (self.min[0]..=self.max[0]).contains(&p[0]) && (self.min[1]..=self.max[1]).contains(&p[1])
    }
}

/// A region a trajectory must start or end in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// An axis-aligned box: `{ box = { min = [x, y], max = [x, y] } }`.
    Box(Aabb),
    /// A disc: `{ disc = { center = [x, y], radius = r } }`.
    Disc(Disc),
}

impl Region {
    /// True when `p` lies inside or on the region.
    pub fn contains(&self, p: Point) -> bool {
        match self {
            Region::Box(b) => b.contains(p),
            Region::Disc(d) => d.contains(p),
        }
    }

    fn is_valid(&self) -> bool {
        match self {
            Region::Box(b) => {
                b.min.iter().chain(&b.max).all(|v| v.is_finite()) && b.min[0] <= b.max[0] && b.min[1] <= b.max[1]
            }
            Region::Disc(d) => d.center.iter().all(|v| v.is_finite()) && d.radius.is_finite() && d.radius >= 0.0,
        }
    }
}

/// Direction of travel: the net displacement (last minus first position)
/// must make an angle with `direction` whose cosine is at least
/// `min_cosine` (1 = exactly that way, 0 = within 90 degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionFilter {
    /// The wanted direction; any non-zero length.
    pub direction: Point,
    /// Smallest accepted cosine, in [-1, 1].
    pub min_cosine: f64,
}

/// A time window, seconds on the recording's clock; a trajectory must lie
/// entirely inside it (first and last sample).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeWindow {
    /// Earliest accepted time.
    pub start: f64,
    /// Latest accepted time.
    pub end: f64,
}

/// Why a trajectory was not selected. A rejected trajectory is counted
/// under the first failing criterion, in the order of this enum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// The trajectory has no samples.
    Empty,
    /// Shorter in time than `min_duration`.
    Duration,
    /// Shorter in path length than `min_path_length`.
    PathLength,
    /// Not entirely inside the time window.
    TimeWindow,
    /// Net displacement points the wrong way (or is zero).
    Direction,
    /// First sample outside the start region.
    StartRegion,
    /// Last sample outside the end region.
    EndRegion,
}

/// Criteria for [`TrajectoryFilter::select`]; absent criteria accept
/// everything. Built in code with the builder methods or read from a
/// scenario file (all keys optional).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryFilter {
    /// Direction of travel.
    pub direction: Option<DirectionFilter>,
    /// Region the first sample must lie in.
    pub start_region: Option<Region>,
    /// Region the last sample must lie in.
    pub end_region: Option<Region>,
    /// Time window the whole trajectory must lie in.
    pub time_window: Option<TimeWindow>,
    /// Smallest path length, metres.
    pub min_path_length: Option<f64>,
    /// Smallest duration, seconds.
    pub min_duration: Option<f64>,
}

/// Why a [`TrajectoryFilter`] cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FilterError {
    /// The direction is zero or not finite.
    #[error("direction must be a finite non-zero vector, got [{}, {}]", .0[0], .0[1])]
    Direction(Point),
    /// The minimum cosine is outside [-1, 1].
    #[error("min_cosine must lie in [-1, 1], got {0}")]
    MinCosine(f64),
    /// A region is degenerate (min above max, negative radius, not finite).
    #[error("{0} is not a valid region (box min must not exceed max; disc radius must be >= 0)")]
    Region(&'static str),
    /// The time window is empty or not finite.
    #[error("time window must have finite start <= end, got [{start}, {end}]")]
    TimeWindow {
        /// Window start.
        start: f64,
        /// Window end.
        end: f64,
    },
    /// A minimum is negative or not finite.
    #[error("{name} must be finite and >= 0, got {value}")]
    Minimum {
        /// Which minimum.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// The outcome of a selection.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// The selected trajectories, in their original order; frame rate and
    /// description carried over.
    pub set: TrajectorySet,
    /// Number of trajectories looked at.
    pub considered: usize,
    /// Rejections per reason (reasons with none are absent).
    pub rejected: BTreeMap<Rejection, usize>,
}

impl Selection {
    /// Number rejected for `reason`.
    pub fn rejected_for(&self, reason: Rejection) -> usize {
        self.rejected.get(&reason).copied().unwrap_or(0)
    }

    /// Number rejected for any reason.
    pub fn rejected_total(&self) -> usize {
        self.rejected.values().sum()
    }
}

impl TrajectoryFilter {
    /// A filter that accepts every non-empty trajectory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Requires travel towards `direction` with cosine at least `min_cosine`.
    pub fn towards(mut self, direction: Point, min_cosine: f64) -> Self {
        self.direction = Some(DirectionFilter { direction, min_cosine });
        self
    }

    /// Requires the first sample inside `region`.
    pub fn starting_in(mut self, region: Region) -> Self {
        self.start_region = Some(region);
        self
    }

    /// Requires the last sample inside `region`.
    pub fn ending_in(mut self, region: Region) -> Self {
        self.end_region = Some(region);
        self
    }

    /// Requires the whole trajectory inside `[start, end]` seconds.
    pub fn within_time(mut self, start: f64, end: f64) -> Self {
        self.time_window = Some(TimeWindow { start, end });
        self
    }

    /// Requires a path length of at least `metres`.
    pub fn min_path_length(mut self, metres: f64) -> Self {
        self.min_path_length = Some(metres);
        self
    }

    /// Requires a duration of at least `seconds`.
    pub fn min_duration(mut self, seconds: f64) -> Self {
        self.min_duration = Some(seconds);
        self
    }

    /// Checks the criteria themselves.
    pub fn validate(&self) -> Result<(), FilterError> {
        if let Some(d) = self.direction {
            let norm = d.direction[0].hypot(d.direction[1]);
            if !(norm.is_finite() && norm > 0.0) {
                return Err(FilterError::Direction(d.direction));
            }
            if !(-1.0..=1.0).contains(&d.min_cosine) {
                return Err(FilterError::MinCosine(d.min_cosine));
            }
        }
        if self.start_region.is_some_and(|r| !r.is_valid()) {
            return Err(FilterError::Region("start_region"));
        }
        if self.end_region.is_some_and(|r| !r.is_valid()) {
            return Err(FilterError::Region("end_region"));
        }
        if let Some(TimeWindow { start, end }) = self.time_window {
            if !(start.is_finite() && end.is_finite() && start <= end) {
                return Err(FilterError::TimeWindow { start, end });
            }
        }
        for (name, value) in [("min_path_length", self.min_path_length), ("min_duration", self.min_duration)] {
            if let Some(value) = value {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(FilterError::Minimum { name, value });
                }
            }
        }
        Ok(())
    }

    /// Accepts `trajectory` or names the first criterion it fails. The
    /// filter is assumed valid (see [`validate`](Self::validate)).
    pub fn check(&self, trajectory: &Trajectory) -> Result<(), Rejection> {
        let (Some(first), Some(last)) = (trajectory.samples.first(), trajectory.samples.last()) else {
            return Err(Rejection::Empty);
        };
        if self.min_duration.is_some_and(|m| trajectory.duration() < m) {
            return Err(Rejection::Duration);
        }
        if self.min_path_length.is_some_and(|m| trajectory.path_length() < m) {
            return Err(Rejection::PathLength);
        }
        if let Some(w) = self.time_window {
            if first.time < w.start || last.time > w.end {
                return Err(Rejection::TimeWindow);
            }
        }
        if let Some(d) = self.direction {
            let net = [last.position[0] - first.position[0], last.position[1] - first.position[1]];
            let norms = net[0].hypot(net[1]) * d.direction[0].hypot(d.direction[1]);
            // No net displacement has no direction, so it cannot match one.
            let cosine = (net[0] * d.direction[0] + net[1] * d.direction[1]) / norms;
            if norms == 0.0 || cosine < d.min_cosine {
                return Err(Rejection::Direction);
            }
        }
        if self.start_region.is_some_and(|r| !r.contains(first.position)) {
            return Err(Rejection::StartRegion);
        }
        if self.end_region.is_some_and(|r| !r.contains(last.position)) {
            return Err(Rejection::EndRegion);
        }
        Ok(())
    }

    /// Keeps the trajectories of `set` that pass [`check`](Self::check),
    /// counting the rejections per reason.
    pub fn select(&self, set: &TrajectorySet) -> Result<Selection, FilterError> {
        self.validate()?;
        let mut rejected = BTreeMap::new();
        let mut kept = Vec::new();
        for trajectory in &set.trajectories {
            match self.check(trajectory) {
                Ok(()) => kept.push(trajectory.clone()),
                Err(reason) => *rejected.entry(reason).or_insert(0) += 1,
            }
        }
        Ok(Selection {
            set: TrajectorySet { trajectories: kept, frame_rate: set.frame_rate, description: set.description.clone() },
            considered: set.trajectories.len(),
            rejected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{TrajectorySample, TrajectorySource};

    fn line(id: u64, from: Point, to: Point, t0: f64) -> Trajectory {
        Trajectory {
            id,
            samples: vec![TrajectorySample::at(t0, from), TrajectorySample::at(t0 + 5.0, to)],
            source: TrajectorySource::default(),
        }
    }

    fn set() -> TrajectorySet {
        TrajectorySet {
            trajectories: vec![
                line(1, [0.0, 0.0], [0.0, 5.0], 0.0),  // north, 5 m
                line(2, [0.0, 5.0], [0.0, 0.0], 10.0), // south
                line(3, [0.0, 0.0], [1.0, 0.5], 20.0), // east-ish, short
                line(4, [2.0, 2.0], [2.0, 2.0], 0.0),  // stands still
            ],
            ..Default::default()
        }
    }

    #[test]
    fn direction_counts_standing_still_as_wrong_direction() {
        let s = TrajectoryFilter::new().towards([0.0, 2.0], 0.9).select(&set()).unwrap();
        let ids: Vec<u64> = s.set.trajectories.iter().map(|t| t.id).collect();
        assert_eq!(ids, vec![1]);
        assert_eq!(s.rejected_for(Rejection::Direction), 3);
        assert_eq!(s.considered, 4);
    }

    #[test]
    fn first_failing_criterion_is_counted() {
        let s = TrajectoryFilter::new()
            .min_path_length(2.0)
            .starting_in(Region::Disc(Disc { center: [0.0, 0.0], radius: 0.5 }))
            .ending_in(Region::Box(Aabb { min: [-1.0, 4.0], max: [1.0, 6.0] }))
            .select(&set())
            .unwrap();
        assert_eq!(s.set.trajectories.len(), 1);
        assert_eq!(s.rejected_for(Rejection::PathLength), 2); // 3 and 4
        assert_eq!(s.rejected_for(Rejection::StartRegion), 1); // 2
        assert_eq!(s.rejected_total(), 3);
    }

    #[test]
    fn time_window_requires_the_whole_trajectory() {
        let s = TrajectoryFilter::new().within_time(0.0, 16.0).select(&set()).unwrap();
        let ids: Vec<u64> = s.set.trajectories.iter().map(|t| t.id).collect();
        assert_eq!(ids, vec![1, 2, 4]);
        assert_eq!(s.rejected_for(Rejection::TimeWindow), 1);
    }

    #[test]
    fn reads_from_toml_and_validates() {
        let f: TrajectoryFilter = toml::from_str(
            "min_duration = 1.0\n\
             direction = { direction = [0.0, -1.0], min_cosine = 0.8 }\n\
             start_region = { box = { min = [0.0, 5.0], max = [2.0, 8.0] } }\n",
        )
        .unwrap();
        assert!(f.validate().is_ok());
        assert!(toml::from_str::<TrajectoryFilter>("min_speed = 1.0").is_err());
        let bad = TrajectoryFilter::new().towards([0.0, 0.0], 0.5);
        assert_eq!(bad.validate(), Err(FilterError::Direction([0.0, 0.0])));
        let bad = TrajectoryFilter::new().within_time(3.0, 1.0);
        assert!(matches!(bad.select(&set()), Err(FilterError::TimeWindow { .. })));
    }
}
