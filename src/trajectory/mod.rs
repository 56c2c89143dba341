//! Trajectories: the one type every stage uses for a walked path, whether it
//! was recorded from a real pedestrian or produced by a simulated one.
//!
//! Positions are always metres and times always seconds once a trajectory
//! exists; unit conversion happens in the importers, never later.

pub mod select;
pub mod transform;

pub use transform::DatasetTransform;

use serde::{Deserialize, Serialize};

/// One sample of a walked path.
///
/// The optional fields are present for simulated episodes (the simulator
/// knows its heading, chosen action and reward) and usually absent for real
/// recordings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Time since the start of the recording or episode, seconds.
    pub time: f64,
    /// Position on the floor, metres.
    pub position: [f64; 2],
    /// Velocity, metres per second, if measured or simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 2]>,
    /// Heading of the agent, radians in (-pi, pi], if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    /// Index of the action chosen at this sample (0..81), if simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action: Option<u8>,
    /// Reward received for the step that ended at this sample, if simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<f64>,
    /// Wall contacts counted during the step that ended at this sample.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_contacts: Option<u32>,
}

impl TrajectorySample {
    /// A sample with only time and position, as most recordings provide.
    pub fn at(time: f64, position: [f64; 2]) -> Self {
        Self { time, position, velocity: None, heading: None, action: None, reward: None, wall_contacts: None }
    }
}

/// Where a trajectory came from.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TrajectorySource {
    /// File or generator the trajectory was read from or produced by.
    pub origin: String,
    /// Format or kind, e.g. "juelich", "csv", "simulation".
    pub kind: String,
}

/// The walked path of one pedestrian (or one simulated episode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Pedestrian id within its recording, or episode index for simulations.
    pub id: u64,
    /// Samples ordered by strictly increasing time.
    pub samples: Vec<TrajectorySample>,
    /// Provenance.
    pub source: TrajectorySource,
}

impl Trajectory {
    /// A walk at constant `velocity` from `from` for `seconds`, sampled at
    /// `rate` Hz (positions only): a synthetic reference for tests and
    /// examples.
    pub fn straight(
        id: u64,
        from: [f64; 2],
        velocity: [f64; 2],
        seconds: f64,
        rate: f64,
        source: TrajectorySource,
    ) -> Self {
        let frames = (seconds * rate).round() as usize;
        let samples = (0..=frames)
            .map(|i| {
                let t = i as f64 / rate;
                TrajectorySample::at(t, [from[0] + velocity[0] * t, from[1] + velocity[1] * t])
            })
            .collect();
        Self { id, samples, source }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when the trajectory has no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Length of the polyline through the positions, metres.
    pub fn path_length(&self) -> f64 {
        self.samples
            .windows(2)
            .map(|w| {
                let [a, b] = [w[0].position, w[1].position];
                (b[0] - a[0]).hypot(b[1] - a[1])
            })
            .sum()
    }

    /// Time from the first to the last sample, seconds.
    pub fn duration(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(first), Some(last)) => last.time - first.time,
            _ => 0.0,
        }
    }
}

/// A set of trajectories from one recording or one batch of rollouts.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrajectorySet {
    /// The trajectories, in file order.
    pub trajectories: Vec<Trajectory>,
    /// Sampling rate of the recording in Hz, when it has a fixed one.
    pub frame_rate: Option<f64>,
    /// Free-form description of where the set came from.
    pub description: String,
}

impl TrajectorySet {
    /// Total number of samples over all trajectories.
    pub fn sample_count(&self) -> usize {
        self.trajectories.iter().map(Trajectory::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_length_and_duration_of_a_right_angle() {
        let t = Trajectory {
            id: 1,
            samples: vec![
                TrajectorySample::at(0.0, [0.0, 0.0]),
                TrajectorySample::at(1.0, [3.0, 0.0]),
                TrajectorySample::at(2.5, [3.0, 4.0]),
            ],
            source: TrajectorySource::default(),
        };
        assert_eq!(t.path_length(), 7.0);
        assert_eq!(t.duration(), 2.5);
    }
}
