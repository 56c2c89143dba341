//! Trajectory metrics: how a walked path compares with real ones.
//!
//! Paths are compared as polylines through their positions. Shape
//! distances resample both paths by arc length to the same number of
//! points first, so that sampling rate and walking speed do not matter.

use super::procrustes::procrustes;
use super::AnalysisError;
use crate::geometry::{Disc, Point, Wall};
use crate::trajectory::Trajectory;

/// The positions of a trajectory, in time order.
pub fn positions(trajectory: &Trajectory) -> Vec<Point> {
    trajectory.samples.iter().map(|s| s.position).collect()
}

/// Length of the polyline through `path`, metres.
pub fn polyline_length(path: &[Point]) -> f64 {
    path.windows(2).map(|w| distance(w[0], w[1])).sum()
}

fn distance(a: Point, b: Point) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// Fewest points of a path: both ends are kept, so fewer cannot describe
/// one.
pub const MIN_PATH_POINTS: usize = 2;
/// Most points per path a comparison resamples to: Fréchet and DTW cost
/// points^2 per pair of paths (1,000 points took 35 s on the maze
/// demonstrations, and `--points 18446744073709551615` panicked allocating);
/// 1,000 points are a point every 2 cm on a 20 m walk.
pub const MAX_PATH_POINTS: usize = 1_000;

/// `n` points equally spaced by arc length along `path`, from its first to
/// its last point.
pub fn resample_by_arc_length(path: &[Point], n: usize) -> Result<Vec<Point>, AnalysisError> {
    const MIN_POINTS: usize = MIN_PATH_POINTS;
    if n < MIN_POINTS {
        return Err(AnalysisError::TooFewPoints { what: "arc-length resampling (output)", needed: MIN_POINTS, got: n });
    }
    if path.len() < MIN_POINTS {
        return Err(AnalysisError::TooFewPoints {
            what: "arc-length resampling (path)",
            needed: MIN_POINTS,
            got: path.len(),
        });
    }
    if path.iter().flatten().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "the path" });
    }
    let total = polyline_length(path);
    if total == 0.0 {
        return Err(AnalysisError::ZeroSpread { which: "resampled" });
    }
    let mut out = Vec::with_capacity(n);
    let mut segment = 0;
    // Arc length at the start of `segment`.
    let mut start = 0.0;
    for k in 0..n {
        let target = total * k as f64 / (n - 1) as f64;
        loop {
            let len = distance(path[segment], path[segment + 1]);
            if start + len >= target || segment + 2 == path.len() {
                let t = if len > 0.0 { ((target - start) / len).clamp(0.0, 1.0) } else { 0.0 };
                let (a, b) = (path[segment], path[segment + 1]);
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                break;
            }
            start += len;
            segment += 1;
        }
    }
    // The last point is the path's end exactly, not up to rounding.
    if let (Some(last), Some(&end)) = (out.last_mut(), path.last()) {
        *last = end;
    }
    Ok(out)
}

/// Procrustes disparity (no reflection: a mirrored route is another route)
/// between two paths after resampling both to `n` points by arc length.
pub fn path_procrustes(a: &[Point], b: &[Point], n: usize) -> Result<f64, AnalysisError> {
    let ra = resample_by_arc_length(a, n)?;
    let rb = resample_by_arc_length(b, n)?;
    Ok(procrustes(&ra, &rb, false)?.disparity)
}

/// The point-wise mean of paths that all have the same number of points
/// (e.g. after [`resample_by_arc_length`]).
pub fn mean_path(paths: &[Vec<Point>]) -> Result<Vec<Point>, AnalysisError> {
    let first = paths.first().ok_or(AnalysisError::Empty { what: "the set of paths to average" })?;
    let mut mean = vec![[0.0, 0.0]; first.len()];
    for p in paths {
        if p.len() != first.len() {
            return Err(AnalysisError::LengthMismatch { left: first.len(), right: p.len() });
        }
        for (m, q) in mean.iter_mut().zip(p) {
            m[0] += q[0] / paths.len() as f64;
            m[1] += q[1] / paths.len() as f64;
        }
    }
    Ok(mean)
}

/// Length of `path` over `reference_length` (e.g. the mean length of the
/// real traces): 1 walks as far as the reference, 1.3 walks 30% further.
pub fn path_length_ratio(path: &[Point], reference_length: f64) -> Result<f64, AnalysisError> {
    if !(reference_length.is_finite() && reference_length > 0.0) {
        return Err(AnalysisError::ZeroSpread { which: "reference length" });
    }
    Ok(polyline_length(path) / reference_length)
}

/// The trajectory up to and including its first sample inside `goal` (the
/// scenario's goal disc), or the whole trajectory when no sample is inside.
///
/// Simulated episodes end at that sample; real traces go on walking beyond
/// the goal. Every group (real, learned, imported peer) is cut by this one
/// function before it is measured, so that no group is measured over a
/// stretch of walk the others do not have.
pub fn cut_at_goal(trajectory: &Trajectory, goal: &Disc) -> Trajectory {
    let end =
        trajectory.samples.iter().position(|s| goal.contains(s.position)).map_or(trajectory.samples.len(), |i| i + 1);
    Trajectory { id: trajectory.id, samples: trajectory.samples[..end].to_vec(), source: trajectory.source.clone() }
}

/// Individual speeds as PedPy's `compute_individual_speed` defines them with
/// `frame_step` n and its default border handling (`BORDER_EXCLUDE`): at
/// sample i, the straight-line distance from sample i - n to sample i + n
/// over the time between them, metres per second. Samples closer than n to
/// either end have no speed. As in PedPy the window counts samples (rows of
/// the pedestrian), and the time is that of the samples, so a gap in the
/// recording widens the time window.
///
/// One value per sample from n to len - 1 - n; steps without a positive
/// time difference give no value.
pub fn individual_speeds(trajectory: &Trajectory, frame_step: usize) -> Result<Vec<f64>, AnalysisError> {
    if frame_step == 0 {
        return Err(AnalysisError::InvalidParameter { what: "the speed frame step", value: 0.0 });
    }
    let samples = &trajectory.samples;
    let window = 2 * frame_step;
    Ok(samples
        .windows(window + 1)
        .filter_map(|w| {
            let (past, future) = (&w[0], &w[window]);
            let dt = future.time - past.time;
            (dt > 0.0).then(|| distance(past.position, future.position) / dt)
        })
        .filter(|v| v.is_finite())
        .collect())
}

/// The frame step n that makes PedPy's speed window (2 n sample intervals)
/// closest to `window` seconds for this trajectory: n = round(window / (2
/// interval)), at least 1, where the interval is the median time between
/// consecutive samples. `None` with fewer than two samples or no positive
/// time step.
pub fn frame_step_for(trajectory: &Trajectory, window: f64) -> Option<usize> {
    frame_step_of(sample_interval(trajectory)?, window)
}

/// The frame step n of [`frame_step_for`] for samples `interval` seconds
/// apart: round(window / (2 interval)), at least 1; `None` when that is not
/// a finite number.
pub fn frame_step_of(interval: f64, window: f64) -> Option<usize> {
    // A ratio below 0.5 still needs one sample on each side.
    let steps = (window / (2.0 * interval)).round();
    (steps.is_finite()).then(|| (steps as usize).max(1))
}

/// [`individual_speeds`] of a path sampled every `interval` seconds (a
/// simulated walk, one position per control step): the distance from
/// position i - n to i + n over 2 n intervals. Empty for a path of at most
/// 2 n positions or a non-positive interval.
pub fn evenly_timed_speeds(path: &[Point], interval: f64, frame_step: usize) -> Vec<f64> {
    let window = 2 * frame_step;
    if frame_step == 0 || interval.is_nan() || interval <= 0.0 {
        return Vec::new();
    }
    let seconds = window as f64 * interval;
    path.windows(window + 1).map(|w| distance(w[0], w[window]) / seconds).filter(|v| v.is_finite()).collect()
}

/// Median time between consecutive samples, seconds; `None` with no positive
/// time step. The median, so that a single gap does not change it.
pub fn sample_interval(trajectory: &Trajectory) -> Option<f64> {
    let mut steps: Vec<f64> =
        trajectory.samples.windows(2).map(|w| w[1].time - w[0].time).filter(|dt| dt.is_finite() && *dt > 0.0).collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    let n = steps.len();
    Some(if n % 2 == 1 { steps[n / 2] } else { (steps[n / 2 - 1] + steps[n / 2]) / 2.0 })
}

/// A trajectory's individual speeds ([`individual_speeds`]) with the frame
/// step whose window is closest to the one asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowedSpeeds {
    /// Frame step n used (samples on each side).
    pub frame_step: usize,
    /// The window that step gives, 2 n sample intervals, seconds.
    pub window: f64,
    /// One speed per sample at least n samples from either end, m/s.
    pub speeds: Vec<f64>,
}

/// [`individual_speeds`] of `trajectory` with the frame step of
/// [`frame_step_for`] for `window` seconds; `None` for a trajectory without
/// a positive time step.
pub fn windowed_speeds(trajectory: &Trajectory, window: f64) -> Result<Option<WindowedSpeeds>, AnalysisError> {
    if !(window.is_finite() && window > 0.0) {
        return Err(AnalysisError::InvalidParameter { what: "the speed window (seconds)", value: window });
    }
    let (Some(frame_step), Some(interval)) = (frame_step_for(trajectory, window), sample_interval(trajectory)) else {
        return Ok(None);
    };
    let speeds = individual_speeds(trajectory, frame_step)?;
    Ok(Some(WindowedSpeeds { frame_step, window: 2.0 * frame_step as f64 * interval, speeds }))
}

/// Arithmetic mean, or `None` for an empty sample.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

/// Two-sample Kolmogorov-Smirnov statistic: the largest distance between
/// the empirical distribution functions of `a` and `b` (0 for identical
/// samples, 1 for samples that do not overlap).
pub fn ks_statistic(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    if a.is_empty() || b.is_empty() {
        return Err(AnalysisError::Empty { what: "a Kolmogorov-Smirnov sample" });
    }
    if a.iter().chain(b).any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "a Kolmogorov-Smirnov sample" });
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0_f64);
    while i < a.len() && j < b.len() {
        // Step past every copy of the smaller value in both samples, so
        // ties are compared after both distribution functions jumped.
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    Ok(d)
}

/// Time from the first sample to the first sample whose position lies in
/// `goal`, seconds; `None` when the trajectory never reaches it.
pub fn time_to_goal(trajectory: &Trajectory, goal: &Disc) -> Option<f64> {
    let start = trajectory.samples.first()?.time;
    trajectory.samples.iter().find(|s| goal.contains(s.position)).map(|s| s.time - start)
}

/// The smallest distance between the edge of a body of radius
/// `agent_radius` at any sample of `path` and the surface of any wall,
/// metres (negative when the body overlaps a wall); `None` without walls
/// or samples.
pub fn min_wall_clearance(path: &[Point], walls: &[Wall], agent_radius: f64) -> Option<f64> {
    wall_clearances(path, walls, agent_radius).min_by(f64::total_cmp)
}

/// The wall clearance of each sample of `path`: the distance between the
/// edge of a body of radius `agent_radius` there and the surface of the
/// nearest wall, metres (negative inside a wall); nothing without walls.
pub fn wall_clearances<'a>(path: &'a [Point], walls: &'a [Wall], agent_radius: f64) -> impl Iterator<Item = f64> + 'a {
    path.iter().filter_map(move |&p| walls.iter().map(|w| w.surface_distance(p) - agent_radius).min_by(f64::total_cmp))
}

/// Of `clearances` (as [`wall_clearances`] gives them), the samples whose
/// body is clear of every wall (clearance >= 0) and all of them: (clear,
/// measured).
pub fn count_clear(clearances: impl IntoIterator<Item = f64>) -> (usize, usize) {
    clearances.into_iter().fold((0, 0), |(clear, all), c| (clear + usize::from(c >= 0.0), all + 1))
}

/// Discrete Fréchet distance (Eiter and Mannila 1994): the shortest leash
/// with which two walkers, each stepping forward along its own path's
/// points, can stay connected. Metres.
pub fn discrete_frechet(a: &[Point], b: &[Point]) -> Result<f64, AnalysisError> {
    coupling(a, b, |d, best_previous| d.max(best_previous))
}

/// Dynamic time warping distance: the smallest sum of point distances over
/// a monotone alignment of the two paths' points. Metres (summed, so it
/// grows with the number of points; compare paths resampled to the same
/// count).
pub fn dtw(a: &[Point], b: &[Point]) -> Result<f64, AnalysisError> {
    coupling(a, b, |d, best_previous| d + best_previous)
}

/// The dynamic programme both Fréchet and DTW share: cell (i, j) combines
/// the distance of `a[i]` and `b[j]` with the best of its three predecessors.
fn coupling(a: &[Point], b: &[Point], combine: impl Fn(f64, f64) -> f64) -> Result<f64, AnalysisError> {
    if a.is_empty() || b.is_empty() {
        return Err(AnalysisError::Empty { what: "a path to align" });
    }
    if a.iter().chain(b).flatten().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "a path to align" });
    }
    // Two rows of the table suffice.
    let mut previous = vec![f64::INFINITY; b.len()];
    let mut current = vec![0.0; b.len()];
    for (i, &p) in a.iter().enumerate() {
        for (j, &q) in b.iter().enumerate() {
            let d = distance(p, q);
            let best = match (i, j) {
                (0, 0) => 0.0,
                (0, _) => current[j - 1],
                (_, 0) => previous[0],
                _ => previous[j].min(previous[j - 1]).min(current[j - 1]),
            };
            current[j] = if (i, j) == (0, 0) { d } else { combine(d, best) };
        }
        std::mem::swap(&mut previous, &mut current);
    }
    Ok(previous[b.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{TrajectorySample, TrajectorySource};

    fn trajectory(samples: &[(f64, Point)]) -> Trajectory {
        Trajectory {
            id: 0,
            samples: samples.iter().map(|&(t, p)| TrajectorySample::at(t, p)).collect(),
            source: TrajectorySource::default(),
        }
    }

    #[test]
    fn resampling_a_straight_line_is_exact() {
        // Uneven input spacing, 5 output points every 1 m along 4 m.
        let line = [[0.0, 0.0], [0.5, 0.0], [3.0, 0.0], [4.0, 0.0]];
        let r = resample_by_arc_length(&line, 5).unwrap();
        assert_eq!(r.len(), 5);
        for (k, p) in r.iter().enumerate() {
            assert!((p[0] - k as f64).abs() < 1e-12 && p[1] == 0.0, "{r:?}");
        }
    }

    #[test]
    fn resampling_follows_corners_and_repeated_points() {
        let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 2.0]];
        let r = resample_by_arc_length(&l, 3).unwrap();
        assert_eq!(r, vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]]);
        assert!(resample_by_arc_length(&[[1.0, 1.0], [1.0, 1.0]], 3).is_err());
        assert!(resample_by_arc_length(&l, 1).is_err());
    }

    #[test]
    fn path_procrustes_ignores_sampling_and_position() {
        let a = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0]];
        let b = [[10.0, 10.0], [12.0, 10.0], [14.0, 10.0], [14.0, 11.0], [14.0, 12.0]];
        assert!(path_procrustes(&a, &b, 50).unwrap() < 1e-12);
    }

    #[test]
    fn mean_path_and_length_ratio() {
        let m = mean_path(&[vec![[0.0, 0.0], [2.0, 0.0]], vec![[0.0, 2.0], [2.0, 2.0]]]).unwrap();
        assert_eq!(m, vec![[0.0, 1.0], [2.0, 1.0]]);
        assert_eq!(path_length_ratio(&[[0.0, 0.0], [3.0, 4.0]], 2.5).unwrap(), 2.0);
        assert!(path_length_ratio(&[[0.0, 0.0]], 0.0).is_err());
    }

    #[test]
    fn individual_speeds_are_central_differences_over_the_frame_step() {
        // A zigzag: 1 m forward per second and 0.5 m sideways back and forth.
        let zigzag: Vec<(f64, Point)> = (0..7).map(|k| (k as f64, [k as f64, 0.5 * (k % 2) as f64])).collect();
        let t = trajectory(&zigzag);
        // n = 1: from sample k - 1 to k + 1 the sideways parts cancel: 2 m in 2 s.
        assert_eq!(individual_speeds(&t, 1).unwrap(), vec![1.0; 5]);
        // n = 3: samples 3 only (0 to 6), 6 m in 6 s.
        assert_eq!(individual_speeds(&t, 3).unwrap(), vec![1.0]);
        assert!(individual_speeds(&t, 4).unwrap().is_empty());
        assert!(individual_speeds(&t, 0).is_err());
        // A gap widens the time window, as in PedPy: 0 -> 3 m over 3 s.
        let gap = trajectory(&[(0.0, [0.0, 0.0]), (1.0, [1.0, 0.0]), (3.0, [3.0, 0.0])]);
        assert_eq!(individual_speeds(&gap, 1).unwrap(), vec![1.0]);
        assert_eq!(mean(&individual_speeds(&t, 1).unwrap()), Some(1.0));
        assert_eq!(mean(&[]), None);
    }

    #[test]
    fn frame_step_for_a_window_in_seconds() {
        let at = |dt: f64| trajectory(&(0..10).map(|k| (dt * k as f64, [k as f64, 0.0])).collect::<Vec<_>>());
        assert_eq!(frame_step_for(&at(1.0 / 16.0), 1.0), Some(8));
        assert_eq!(frame_step_for(&at(0.25), 1.0), Some(2));
        assert_eq!(frame_step_for(&at(0.5), 1.0), Some(1));
        // Too coarse for the window: still one sample on each side.
        assert_eq!(frame_step_for(&at(2.0), 1.0), Some(1));
        assert_eq!(frame_step_for(&trajectory(&[(0.0, [0.0, 0.0])]), 1.0), None);
    }

    #[test]
    fn cutting_at_the_goal_keeps_the_first_sample_inside() {
        let goal = Disc { center: [3.0, 0.0], radius: 0.5 };
        let t = trajectory(&[(0.0, [0.0, 0.0]), (1.0, [2.5, 0.0]), (2.0, [3.0, 0.0]), (3.0, [4.0, 0.0])]);
        let cut = cut_at_goal(&t, &goal);
        // [2.5, 0] is on the disc's edge: inside (inclusive).
        assert_eq!(cut.samples.len(), 2);
        assert_eq!(time_to_goal(&cut, &goal), time_to_goal(&t, &goal));
        let far = Disc { center: [30.0, 0.0], radius: 0.5 };
        assert_eq!(cut_at_goal(&t, &far), t);
    }

    #[test]
    fn ks_of_identical_disjoint_and_shifted_samples() {
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(ks_statistic(&a, &a).unwrap(), 0.0);
        assert_eq!(ks_statistic(&a, &[5.0, 6.0]).unwrap(), 1.0);
        // F_a - F_b is largest at x = 2: 2/4 - 0/2.
        assert_eq!(ks_statistic(&a, &[2.5, 10.0]).unwrap(), 0.5);
        assert!(ks_statistic(&a, &[]).is_err());
    }

    #[test]
    fn time_to_goal_and_clearance() {
        let goal = Disc { center: [3.0, 0.0], radius: 0.5 };
        let t = trajectory(&[(1.0, [0.0, 0.0]), (2.0, [1.5, 0.0]), (3.0, [2.8, 0.0]), (4.0, [3.0, 0.0])]);
        assert_eq!(time_to_goal(&t, &goal), Some(2.0));
        assert_eq!(time_to_goal(&trajectory(&[(0.0, [0.0, 0.0])]), &goal), None);
        // A wall 0.2 m thick along y = 1: surface at y = 0.9; body radius 0.25.
        let walls = [Wall { a: [-5.0, 1.0], b: [5.0, 1.0], thickness: 0.2 }];
        let c = min_wall_clearance(&positions(&t), &walls, 0.25).unwrap();
        assert!((c - 0.65).abs() < 1e-12, "{c}");
        assert_eq!(min_wall_clearance(&positions(&t), &[], 0.25), None);
        // Body edges at 0.9 - 0.25 - y: 0.65, 0.05, -0.05 (inside), 0.15.
        let near = [[0.0, 0.0], [0.0, 0.6], [0.0, 0.7], [0.0, 0.5]];
        assert_eq!(count_clear(wall_clearances(&near, &walls, 0.25)), (3, 4));
        assert_eq!(count_clear(wall_clearances(&near, &[], 0.25)), (0, 0));
    }

    #[test]
    fn frechet_and_dtw_of_known_examples() {
        // Two parallel lines 1 m apart: leash 1, DTW 3 x 1.
        let a = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        let b = [[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]];
        assert_eq!(discrete_frechet(&a, &b).unwrap(), 1.0);
        assert_eq!(dtw(&a, &b).unwrap(), 3.0);
        assert_eq!(discrete_frechet(&a, &a).unwrap(), 0.0);
        assert_eq!(dtw(&a, &a).unwrap(), 0.0);
        // On the x axis, a = 0, 1, 2 against c = 0, 0, 2: every alignment
        // must pair a1 = 1 with c1 = 0 or c2 = 2 (cost 1), the rest pair
        // exactly, so DTW = 1 and the shortest leash is 1.
        let c = [[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]];
        assert_eq!(dtw(&a, &c).unwrap(), 1.0);
        assert_eq!(discrete_frechet(&a, &c).unwrap(), 1.0);
        // Different lengths: a single point against a line: the farthest
        // point for Fréchet, the sum for DTW.
        assert_eq!(discrete_frechet(&[[0.0, 0.0]], &a).unwrap(), 2.0);
        assert_eq!(dtw(&[[0.0, 0.0]], &a).unwrap(), 3.0);
        assert!(dtw(&[], &a).is_err());
    }
}
