//! How close a set of simulated walks comes in speed to a set of reference
//! walks: the Kolmogorov-Smirnov statistic between their pooled individual
//! speeds, each measured with PedPy's window as
//! [`compare`](super::compare) measures it. The IRL loop uses it to rate an
//! iteration's rollouts against the held-out demonstrations.

use super::metrics::{evenly_timed_speeds, frame_step_of, ks_statistic};
use crate::geometry::Point;

/// Reference speeds, pooled once, to measure other walks against; every
/// walk is sampled every `interval` seconds (one position per control step).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedReference {
    speeds: Vec<f64>,
    interval: f64,
    frame_step: usize,
}

impl SpeedReference {
    /// The pooled individual speeds of `paths`, sampled every `interval`
    /// seconds, over the frame step whose window is closest to `window`
    /// seconds. `None` when no path is long enough for one speed (or the
    /// interval or window is not positive).
    pub fn new<'a>(paths: impl IntoIterator<Item = &'a [Point]>, interval: f64, window: f64) -> Option<Self> {
        if interval.is_nan() || window.is_nan() || interval <= 0.0 || window <= 0.0 {
            return None;
        }
        let frame_step = frame_step_of(interval, window)?;
        let speeds: Vec<f64> = paths.into_iter().flat_map(|p| evenly_timed_speeds(p, interval, frame_step)).collect();
        (!speeds.is_empty()).then_some(Self { speeds, interval, frame_step })
    }

    /// Number of pooled reference speeds.
    pub fn len(&self) -> usize {
        self.speeds.len()
    }

    /// Whether there is no reference speed (never true for a built value).
    pub fn is_empty(&self) -> bool {
        self.speeds.is_empty()
    }

    /// The KS statistic between the pooled speeds of `paths` (sampled as
    /// the references) and the references'; `None` when no path is long
    /// enough for one speed.
    pub fn ks<'a>(&self, paths: impl IntoIterator<Item = &'a [Point]>) -> Option<f64> {
        let speeds: Vec<f64> =
            paths.into_iter().flat_map(|p| evenly_timed_speeds(p, self.interval, self.frame_step)).collect();
        ks_statistic(&speeds, &self.speeds).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight walk at `speed` m/s, a position every `dt` seconds.
    fn walk(speed: f64, dt: f64, steps: usize) -> Vec<Point> {
        (0..=steps).map(|k| [speed * dt * k as f64, 0.0]).collect()
    }

    #[test]
    fn walks_at_the_reference_speeds_are_at_zero_and_other_speeds_are_not() {
        let (slow, fast) = (walk(1.0, 0.25, 20), walk(1.5, 0.25, 20));
        let reference = SpeedReference::new([slow.as_slice(), fast.as_slice()], 0.25, 1.0).unwrap();
        // A 1 s window at 0.25 s: two steps each side, 21 - 4 speeds a walk.
        assert_eq!(reference.len(), 2 * 17);
        assert_eq!(reference.ks([fast.as_slice(), slow.as_slice()]), Some(0.0));
        // Only the fast walkers: half the reference lies below every speed.
        assert!((reference.ks([fast.as_slice()]).unwrap() - 0.5).abs() < 1e-12);
        let faster = walk(2.0, 0.25, 20);
        assert_eq!(reference.ks([faster.as_slice()]), Some(1.0));
        // The window averages the zigzag of a walk that alternates its
        // steps, as PedPy's speed does: 0.5 and 1.5 m/s steps walk 1 m/s.
        let zigzag: Vec<Point> =
            (0..=20).map(|k| [0.25 * k as f64 + if k % 2 == 1 { -0.0625 } else { 0.0 }, 0.0]).collect();
        let speeds = evenly_timed_speeds(&zigzag, 0.25, 2);
        assert_eq!(speeds.len(), 17);
        assert!(speeds.iter().all(|v| (v - 1.0).abs() < 1e-12), "{speeds:?}");
    }

    #[test]
    fn walks_too_short_for_the_window_give_no_speed() {
        let short = walk(1.0, 0.25, 3);
        assert_eq!(SpeedReference::new([short.as_slice()], 0.25, 1.0), None);
        assert_eq!(SpeedReference::new(std::iter::empty::<&[Point]>(), 0.25, 1.0), None);
        let long = walk(1.0, 0.25, 20);
        assert_eq!(SpeedReference::new([long.as_slice()], 0.0, 1.0), None);
        let reference = SpeedReference::new([long.as_slice()], 0.25, 1.0).unwrap();
        assert_eq!(reference.ks([short.as_slice()]), None);
    }
}
