//! Seconds to frames: the grid both ecosystem formats count in.

use std::collections::HashSet;
use std::path::Path;

use super::ExportError;
use crate::trajectory::TrajectorySet;

/// Largest distance of `time x fps` from a whole number still taken as on
/// the grid, in frames: far above the rounding of `k / fps` in f64 and far
/// below any real offset.
pub const GRID_TOLERANCE: f64 = 1e-6;

/// Largest frame number written: f64 holds every whole number up to 2^53,
/// so frames up to here are exact (at 1,000 fps, 285,000 years).
pub const MAX_FRAME: f64 = 9.0e15;

/// The frame grid of an export: frame `k` is at `k / fps` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameGrid {
    /// Frames per second.
    pub fps: f64,
}

/// One sample on the grid, in the order of the set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRow {
    /// Frame number, `round(time x fps)`.
    pub frame: i64,
    /// Pedestrian id.
    pub id: i64,
    /// Position, metres.
    pub position: [f64; 2],
    /// Unit direction the pedestrian faces: the heading when known, else
    /// the velocity, else the direction of motion to the next (or from the
    /// previous) sample, else +x.
    pub orientation: [f64; 2],
}

impl FrameGrid {
    /// The grid of `set`: `fps` when given, else the set's frame rate, else
    /// one frame per median time step of all its trajectories.
    pub fn of(path: &Path, set: &TrajectorySet, fps: Option<f64>) -> Result<Self, ExportError> {
        if set.sample_count() == 0 {
            return Err(ExportError::Empty { path: path.to_path_buf() });
        }
        let fps = match fps.or(set.frame_rate) {
            Some(fps) => fps,
            None => 1.0 / median_interval(set).ok_or_else(|| ExportError::NoFrameRate { path: path.to_path_buf() })?,
        };
        if !(fps.is_finite() && fps > 0.0) {
            return Err(ExportError::BadFrameRate { path: path.to_path_buf(), fps });
        }
        Ok(Self { fps })
    }

    /// Every sample of `set` as a row on this grid, trajectory by
    /// trajectory; refuses off-grid times, two samples on one frame and
    /// repeated ids.
    pub fn rows(&self, path: &Path, set: &TrajectorySet) -> Result<Vec<FrameRow>, ExportError> {
        let mut ids = HashSet::new();
        let mut rows = Vec::with_capacity(set.sample_count());
        for t in &set.trajectories {
            if !ids.insert(t.id) {
                return Err(ExportError::DuplicateId { path: path.to_path_buf(), id: t.id });
            }
            let id = i64::try_from(t.id).map_err(|_| ExportError::IdTooLarge { path: path.to_path_buf(), id: t.id })?;
            let mut last: Option<i64> = None;
            for (i, s) in t.samples.iter().enumerate() {
                let frames = s.time * self.fps;
                let frame = frames.round();
                if !((frames - frame).abs() <= GRID_TOLERANCE && frame.abs() <= MAX_FRAME) {
                    return Err(ExportError::OffGrid {
                        path: path.to_path_buf(),
                        id: t.id,
                        sample: i,
                        time: s.time,
                        fps: self.fps,
                        frames,
                    });
                }
                let frame = frame as i64;
                if last.is_some_and(|l| frame <= l) {
                    return Err(ExportError::SameFrame { path: path.to_path_buf(), id: t.id, frame, fps: self.fps });
                }
                last = Some(frame);
                rows.push(FrameRow { frame, id, position: s.position, orientation: orientation(&t.samples, i) });
            }
        }
        Ok(rows)
    }
}

/// The unit direction sample `i` faces (see [`FrameRow::orientation`]).
fn orientation(samples: &[crate::trajectory::TrajectorySample], i: usize) -> [f64; 2] {
    let unit = |v: [f64; 2]| {
        let n = v[0].hypot(v[1]);
        (n > 0.0 && n.is_finite()).then(|| [v[0] / n, v[1] / n])
    };
    let s = &samples[i];
    let step = |a: usize, b: usize| {
        let (p, q) = (samples[a].position, samples[b].position);
        unit([q[0] - p[0], q[1] - p[1]])
    };
    s.heading
        .map(|h| [h.cos(), h.sin()])
        .or_else(|| s.velocity.and_then(unit))
        .or_else(|| (i + 1 < samples.len()).then(|| step(i, i + 1)).flatten())
        .or_else(|| (i > 0).then(|| step(i - 1, i)).flatten())
        .unwrap_or([1.0, 0.0])
}

/// Median time between consecutive samples over every trajectory of
/// `set`; `None` without a positive step. The median, so a gap or a short
/// last step does not set the grid.
fn median_interval(set: &TrajectorySet) -> Option<f64> {
    let mut steps: Vec<f64> = set
        .trajectories
        .iter()
        .flat_map(|t| t.samples.windows(2).map(|w| w[1].time - w[0].time))
        .filter(|dt| dt.is_finite() && *dt > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(steps[steps.len() / 2])
}
