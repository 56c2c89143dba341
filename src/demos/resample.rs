//! Putting recorded trajectories on the simulator's control step.
//!
//! Inverse RL compares feature expectations of demonstrations with those of
//! simulated episodes, and the simulator produces one sample per control
//! step `dt`. A demonstration recorded at 16 fps (or 2.5 fps, or at uneven
//! times) must therefore be resampled to the same `dt`, or every per-step
//! feature (speed, turning, distances covered per step) would mean something
//! else for the two.
//!
//! The pipeline, per trajectory:
//!
//! 1. **Native grid.** Positions are linearly interpolated (on time) onto a
//!    uniform grid at the recording's own step: the median time step of the
//!    trajectory, adjusted so that the grid ends on the last sample. For a frame-based recording after import this is the
//!    recording itself; for uneven CSV times it makes the smoothing below
//!    meaningful.
//! 2. **Smoothing.** Tracking noise (frame-to-frame jitter of the detected
//!    head) is removed with a quadratic Savitzky-Golay filter: a
//!    least-squares parabola over a centred window, evaluated at the centre.
//!    It is chosen over a moving average because it keeps straight and
//!    uniformly curving walks unchanged (a moving average cuts corners and,
//!    near the ends, pulls positions inwards). Near the ends the parabola of
//!    the first or last full window is evaluated, as SciPy's `interp` mode
//!    does, so the ends are not biased. The window is given in seconds,
//!    [`DEFAULT_SMOOTHING_WINDOW`] by default, and converted to the nearest
//!    odd number of native samples. Smoothing runs at the native rate, before
//!    downsampling, so jitter is not aliased into the control steps.
//! 3. **Control grid.** The smoothed positions are linearly interpolated
//!    onto `t0, t0 + dt, t0 + 2 dt, ...` up to the last native sample; a
//!    remainder shorter than `dt` at the end is not represented.
//! 4. **Velocities** are central differences of the resampled, smoothed
//!    positions, `(p[k+1] - p[k-1]) / (2 dt)`, one-sided at the two ends,
//!    i.e. the mean velocity around each control step.
//!
//! Recorded velocities, headings and simulator-only fields are not carried
//! over: the output has time, position and velocity.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySet};

/// Default smoothing window, seconds: 9 samples at 16 fps. Long enough to
/// average out frame-to-frame tracking jitter, short compared with the
/// second or so over which walkers turn, so turns are kept.
pub const DEFAULT_SMOOTHING_WINDOW: f64 = 0.5;

/// Grid points within this fraction of a step of the end still count, so
/// that float rounding of `n * step` does not drop the last sample.
const GRID_TOLERANCE: f64 = 1e-6;

/// Most samples one resampled trajectory may have, at the native rate or
/// at the control step: a million are 28 hours at a 0.1 s control step or
/// 17 hours at 16 fps, longer than any recorded walk; more means a time
/// jump, a wrong time unit or a tiny `dt`, and would allocate without bound
/// (a 1e9 s jump asked for 8e18 bytes).
pub const MAX_RESAMPLED_SAMPLES: usize = 1_000_000;

/// Longest smoothing window, in samples at the recording's native step:
/// the filter costs a window's worth of work per sample, so a window as
/// long as the data (say `window = 1e300`, which used to shrink to the data)
/// made a long trajectory quadratic (hours at the 1,000,000-sample limit).
/// 501 samples are 5 s at 100 fps, 31 s at 16 fps, far beyond the tenths of
/// a second over which tracking jitter is averaged.
pub const MAX_SMOOTHING_SAMPLES: usize = 501;

/// How positions are smoothed before resampling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum Smoothing {
    /// No smoothing: linear interpolation of the recorded positions only.
    None,
    /// Quadratic Savitzky-Golay filter over a centred window of `window`
    /// seconds at the recording's native rate.
    SavitzkyGolay {
        /// Window length, seconds (0 disables smoothing).
        window: f64,
    },
}

impl Default for Smoothing {
    fn default() -> Self {
        Smoothing::SavitzkyGolay { window: DEFAULT_SMOOTHING_WINDOW }
    }
}

/// Options of [`resample`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResampleOptions {
    /// Output time step, seconds: the simulator's control step.
    pub dt: f64,
    /// Smoothing of tracking noise.
    #[serde(default)]
    pub smoothing: Smoothing,
}

impl ResampleOptions {
    /// Resampling to `dt` with the default smoothing.
    pub fn new(dt: f64) -> Self {
        Self { dt, smoothing: Smoothing::default() }
    }

    /// Sets the smoothing.
    pub fn with_smoothing(mut self, smoothing: Smoothing) -> Self {
        self.smoothing = smoothing;
        self
    }
}

/// Why a trajectory could not be resampled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ResampleError {
    /// The time step is not finite and positive.
    #[error("dt must be finite and positive, got {0}")]
    Step(f64),
    /// The smoothing window is negative or not finite.
    #[error("smoothing window must be finite and >= 0 seconds, got {0}")]
    Window(f64),
    /// The smoothing window spans more than [`MAX_SMOOTHING_SAMPLES`].
    #[error(
        "trajectory {id}: a smoothing window of {window} s is {samples:.0} samples at its step of {step} s, \
         more than {limit}; use a shorter window"
    )]
    WindowTooLong {
        /// Trajectory id.
        id: u64,
        /// The window, seconds.
        window: f64,
        /// The window in native samples.
        samples: f64,
        /// The native step, seconds.
        step: f64,
        /// [`MAX_SMOOTHING_SAMPLES`].
        limit: usize,
    },
    /// The step is below the resolution of f64 at the trajectory's times
    /// (say 0.01 s steps at t = 1e17 s): grid times would repeat.
    #[error(
        "trajectory {id}: a step of {step} s is below the resolution of its times (about {time} s); \
         shift the recording's clock or use a larger step"
    )]
    BelowTimeResolution {
        /// Trajectory id.
        id: u64,
        /// The grid's step, seconds.
        step: f64,
        /// The largest time magnitude, seconds.
        time: f64,
    },
    /// Fewer than two samples.
    #[error("trajectory {id} has {count} samples; resampling needs at least 2")]
    TooFewSamples {
        /// Trajectory id.
        id: u64,
        /// Its number of samples.
        count: usize,
    },
    /// Times are not strictly increasing or not finite.
    #[error("trajectory {id}: sample {index} does not come strictly after the previous one")]
    TimeNotIncreasing {
        /// Trajectory id.
        id: u64,
        /// Index of the offending sample.
        index: usize,
    },
    /// Resampling would produce more than [`MAX_RESAMPLED_SAMPLES`].
    #[error(
        "trajectory {id} lasts {duration} s: at a step of {step} s that is more than {limit} samples \
         (a time jump or a wrong time unit in the recording, or a tiny dt?)"
    )]
    TooManySamples {
        /// Trajectory id.
        id: u64,
        /// Its duration, seconds.
        duration: f64,
        /// The step of the grid, seconds.
        step: f64,
        /// [`MAX_RESAMPLED_SAMPLES`].
        limit: usize,
    },
    /// The trajectory is shorter than one step, so it has no velocity.
    #[error("trajectory {id} lasts {duration} s, shorter than dt = {dt} s; filter by min_duration first")]
    TooShort {
        /// Trajectory id.
        id: u64,
        /// Its duration, seconds.
        duration: f64,
        /// The step asked for.
        dt: f64,
    },
}

/// Resamples one trajectory to `options.dt` (see the module docs).
pub fn resample(trajectory: &Trajectory, options: &ResampleOptions) -> Result<Trajectory, ResampleError> {
    let dt = options.dt;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ResampleError::Step(dt));
    }
    let id = trajectory.id;
    let samples = &trajectory.samples;
    if samples.len() < 2 {
        return Err(ResampleError::TooFewSamples { id, count: samples.len() });
    }
    let times: Vec<f64> = samples.iter().map(|s| s.time).collect();
    let positions: Vec<[f64; 2]> = samples.iter().map(|s| s.position).collect();
    for (index, pair) in times.windows(2).enumerate() {
        let increasing = pair[0].is_finite() && pair[1].is_finite() && pair[1] > pair[0];
        if !increasing {
            return Err(ResampleError::TimeNotIncreasing { id, index: index + 1 });
        }
    }
    let t0 = times[0];

    let (curve_times, curve) = match options.smoothing {
        Smoothing::None => (times, positions),
        Smoothing::SavitzkyGolay { window } => {
            if !(window.is_finite() && window >= 0.0) {
                return Err(ResampleError::Window(window));
            }
            let step = native_step(&times);
            let samples = window / step;
            if samples.is_nan() || samples > MAX_SMOOTHING_SAMPLES as f64 {
                return Err(ResampleError::WindowTooLong { id, window, samples, step, limit: MAX_SMOOTHING_SAMPLES });
            }
            let grid = uniform_grid(id, t0, times[times.len() - 1], step)?;
            let native: Vec<[f64; 2]> = grid.iter().map(|&t| interpolate(&times, &positions, t)).collect();
            // Nearest odd window: half-width in samples, rounded.
            let half_width = (window / (2.0 * step)).round() as usize;
            let xs: Vec<f64> = native.iter().map(|p| p[0]).collect();
            let ys: Vec<f64> = native.iter().map(|p| p[1]).collect();
            let xs = savitzky_golay_quadratic(&xs, half_width);
            let ys = savitzky_golay_quadratic(&ys, half_width);
            (grid, xs.into_iter().zip(ys).map(|(x, y)| [x, y]).collect())
        }
    };

    let end = curve_times[curve_times.len() - 1];
    let grid = uniform_grid(id, t0, end, dt)?;
    if grid.len() < 2 {
        return Err(ResampleError::TooShort { id, duration: end - t0, dt });
    }
    let points: Vec<[f64; 2]> = grid.iter().map(|&t| interpolate(&curve_times, &curve, t)).collect();
    let last = points.len() - 1;
    let resampled = grid
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let (before, after) = (k.saturating_sub(1), (k + 1).min(last));
            let span = (after - before) as f64 * dt;
            let velocity =
                [(points[after][0] - points[before][0]) / span, (points[after][1] - points[before][1]) / span];
            TrajectorySample { velocity: Some(velocity), ..TrajectorySample::at(t, points[k]) }
        })
        .collect();
    Ok(Trajectory { id, samples: resampled, source: trajectory.source.clone() })
}

/// Resamples every trajectory of `set`; the result's frame rate is `1/dt`.
/// Fails on the first trajectory that cannot be resampled (select with a
/// minimum duration of at least `dt` first).
pub fn resample_set(set: &TrajectorySet, options: &ResampleOptions) -> Result<TrajectorySet, ResampleError> {
    let trajectories = set.trajectories.iter().map(|t| resample(t, options)).collect::<Result<Vec<_>, _>>()?;
    Ok(TrajectorySet {
        trajectories,
        frame_rate: Some(1.0 / options.dt),
        description: format!("{} (resampled to dt = {} s)", set.description, options.dt),
    })
}

/// Quadratic Savitzky-Golay smoothing of equally spaced `values` over a
/// window of `2 * half_width + 1` samples.
///
/// Each output is the value at its own position of the least-squares
/// parabola through the window centred on it; within `half_width` of either
/// end the first or last full window is used instead. A window longer than
/// the data shrinks to the longest odd window that fits; with fewer than 3
/// samples (or `half_width == 0`) the values are returned unchanged.
pub fn savitzky_golay_quadratic(values: &[f64], half_width: usize) -> Vec<f64> {
    let n = values.len();
    // Longest odd window that fits, then at least 3 points for a parabola.
    let half_width = half_width.min(n.saturating_sub(1) / 2);
    if half_width == 0 {
        return values.to_vec();
    }
    let window = 2 * half_width + 1;
    let centre = fit_weights(window, half_width as f64);
    (0..n)
        .map(|i| {
            let (start, at) = if i < half_width {
                (0, i)
            } else if i + half_width >= n {
                (n - window, i + window - n)
            } else {
                (i - half_width, half_width)
            };
            let edge;
            let weights: &[f64] = if at == half_width {
                &centre
            } else {
                edge = fit_weights(window, at as f64);
                &edge
            };
            weights.iter().zip(&values[start..start + window]).map(|(w, v)| w * v).sum()
        })
        .collect()
}

/// Weights `w` such that `sum(w[j] * y[j])` is the least-squares parabola
/// through `(j, y[j])`, `j = 0..window`, evaluated at `at`.
///
/// Uses the discrete orthogonal polynomials 1, u, u^2 - S2/n of the centred
/// abscissae u = j - (window-1)/2 (symmetric, so odd moments vanish), which
/// gives the fit without solving equations.
fn fit_weights(window: usize, at: f64) -> Vec<f64> {
    let n = window as f64;
    let middle = (n - 1.0) / 2.0;
    let u: Vec<f64> = (0..window).map(|j| j as f64 - middle).collect();
    let s2 = u.iter().map(|v| v * v).sum::<f64>();
    let p2 = |v: f64| v * v - s2 / n;
    let norm2 = u.iter().map(|&v| p2(v) * p2(v)).sum::<f64>();
    let a = at - middle;
    u.iter().map(|&v| 1.0 / n + a * v / s2 + p2(a) * p2(v) / norm2).collect()
}

/// The recording's own step: the median time step, adjusted so that a
/// whole number of steps spans the trajectory and the native grid ends on
/// the last sample (for frame-based recordings this is the frame period).
fn native_step(times: &[f64]) -> f64 {
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let duration = times[times.len() - 1] - times[0];
    let count = (duration / median).round().max(1.0);
    duration / count
}

/// `t0, t0 + step, ...` up to `end` (within [`GRID_TOLERANCE`] steps), or
/// [`ResampleError::TooManySamples`] before anything is allocated.
fn uniform_grid(id: u64, t0: f64, end: f64, step: f64) -> Result<Vec<f64>, ResampleError> {
    let steps = ((end - t0) / step + GRID_TOLERANCE).floor();
    // Nothing is allocated unless the count is known to be small.
    if steps.is_nan() || steps >= MAX_RESAMPLED_SAMPLES as f64 {
        return Err(ResampleError::TooManySamples { id, duration: end - t0, step, limit: MAX_RESAMPLED_SAMPLES });
    }
    // Consecutive grid times differ by more than two units in the last
    // place only if the step exceeds that much at the largest time (the
    // fuzz target `resample` found repeated times at t = 1e17 s).
    let time = t0.abs().max(end.abs());
    if step <= 2.0 * time * f64::EPSILON {
        return Err(ResampleError::BelowTimeResolution { id, step, time });
    }
    Ok((0..=steps as usize).map(|k| t0 + k as f64 * step).collect())
}

/// Linear interpolation of `positions` at time `t`, clamped to the ends.
fn interpolate(times: &[f64], positions: &[[f64; 2]], t: f64) -> [f64; 2] {
    let upper = times.partition_point(|&x| x < t);
    if upper == 0 {
        return positions[0];
    }
    if upper >= times.len() {
        return positions[positions.len() - 1];
    }
    let (ta, tb) = (times[upper - 1], times[upper]);
    let (a, b) = (positions[upper - 1], positions[upper]);
    let s = (t - ta) / (tb - ta);
    [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::TrajectorySource;

    /// The fuzz target `resample` timed out on a window of 1e300 s over a
    /// long native grid (tests/fixtures/fuzz/resample/): such windows are
    /// refused before any work, at every length, and the longest accepted
    /// one over the longest accepted grid stays linear.
    /// The fuzz target `resample` found a trajectory at t = 1e17 s whose
    /// 0.01 s grid repeated times (tests/fixtures/fuzz/resample/crash-*):
    /// refused, and a step just above the resolution still increases.
    #[test]
    fn steps_below_the_time_resolution_are_refused() {
        for t0 in [1e17, -1e17, 4.5e15] {
            let samples = vec![TrajectorySample::at(t0, [0.0, 0.0]), TrajectorySample::at(t0 + 64.0, [0.0, 0.0])];
            let t = Trajectory { id: 3, samples, source: TrajectorySource::default() };
            let options = ResampleOptions::new(0.01).with_smoothing(Smoothing::None);
            let err = resample(&t, &options).unwrap_err();
            assert!(matches!(err, ResampleError::BelowTimeResolution { id: 3, .. }), "{t0}: {err:?}");
        }
        let t0 = 1e12;
        let samples = vec![TrajectorySample::at(t0, [0.0, 0.0]), TrajectorySample::at(t0 + 1.0, [0.1, 0.0])];
        let t = Trajectory { id: 3, samples, source: TrajectorySource::default() };
        let out = resample(&t, &ResampleOptions::new(0.01).with_smoothing(Smoothing::None)).unwrap();
        assert!(out.samples.windows(2).all(|w| w[1].time > w[0].time));
    }

    #[test]
    fn smoothing_windows_beyond_the_limit_are_refused_before_any_work() {
        // Three samples 0.01 s apart, then a jump: a native grid of
        // 999,999 steps of 0.01 s.
        let mut samples: Vec<_> = (0..3).map(|k| TrajectorySample::at(k as f64 * 0.01, [0.0, 0.0])).collect();
        samples.push(TrajectorySample::at(9_999.99, [1.0, 0.0]));
        let t = Trajectory { id: 7, samples, source: TrajectorySource::default() };
        for window in [1e300, f64::MAX, 5.02, 1e6] {
            let options = ResampleOptions::new(0.5).with_smoothing(Smoothing::SavitzkyGolay { window });
            let err = resample(&t, &options).unwrap_err();
            assert!(
                matches!(err, ResampleError::WindowTooLong { id: 7, limit: MAX_SMOOTHING_SAMPLES, .. }),
                "{window}: {err:?}"
            );
        }
        let longest = (MAX_SMOOTHING_SAMPLES - 1) as f64 * 0.01;
        let options = ResampleOptions::new(0.5).with_smoothing(Smoothing::SavitzkyGolay { window: longest });
        let out = resample(&t, &options).unwrap();
        assert_eq!(out.samples.len(), 20_000);
    }

    #[test]
    fn classic_five_point_coefficients() {
        // -3, 12, 17, 12, -3 over 35: the textbook quadratic window of 5.
        let w = fit_weights(5, 2.0);
        let expected = [-3.0, 12.0, 17.0, 12.0, -3.0].map(|c| c / 35.0);
        for (a, b) in w.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn parabolas_pass_through_unchanged_including_the_ends() {
        let values: Vec<f64> = (0..20).map(|i| 0.3 * (i * i) as f64 - 2.0 * i as f64 + 1.0).collect();
        let smoothed = savitzky_golay_quadratic(&values, 4);
        for (a, b) in values.iter().zip(&smoothed) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn short_series_shrink_the_window() {
        assert_eq!(savitzky_golay_quadratic(&[1.0, 2.0], 4), vec![1.0, 2.0]);
        let noisy = [0.0, 1.0, 0.0, 1.0, 0.0];
        assert_eq!(savitzky_golay_quadratic(&noisy, 10).len(), 5);
    }

    #[test]
    fn jitter_is_reduced() {
        let values: Vec<f64> = (0..40).map(|i| if i % 2 == 0 { 0.01 } else { -0.01 }).collect();
        let smoothed = savitzky_golay_quadratic(&values, 4);
        let interior = &smoothed[4..36];
        assert!(interior.iter().all(|v| v.abs() < 0.002));
    }

    #[test]
    fn velocities_of_uniform_motion() {
        let t = Trajectory {
            id: 7,
            samples: (0..=32)
                .map(|i| {
                    let time = i as f64 / 16.0;
                    TrajectorySample::at(time, [1.2 * time, 0.5])
                })
                .collect(),
            source: TrajectorySource::default(),
        };
        let r = resample(&t, &ResampleOptions::new(0.25)).unwrap();
        assert_eq!(r.len(), 9);
        for s in &r.samples {
            let v = s.velocity.unwrap();
            assert!((v[0] - 1.2).abs() < 1e-9 && v[1].abs() < 1e-9);
        }
    }

    #[test]
    fn rejects_bad_input() {
        let one = Trajectory {
            id: 3,
            samples: vec![TrajectorySample::at(0.0, [0.0, 0.0])],
            source: TrajectorySource::default(),
        };
        assert_eq!(resample(&one, &ResampleOptions::new(0.1)), Err(ResampleError::TooFewSamples { id: 3, count: 1 }));
        let mut two = one.clone();
        two.samples.push(TrajectorySample::at(0.05, [0.0, 0.1]));
        assert!(matches!(resample(&two, &ResampleOptions::new(0.1)), Err(ResampleError::TooShort { id: 3, .. })));
        assert_eq!(resample(&two, &ResampleOptions::new(0.0)), Err(ResampleError::Step(0.0)));
        two.samples[1].time = 0.0;
        assert!(matches!(
            resample(&two, &ResampleOptions::new(0.01)),
            Err(ResampleError::TimeNotIncreasing { index: 1, .. })
        ));
    }
}
