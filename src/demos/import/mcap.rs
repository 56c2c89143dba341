//! pedirl's own MCAP trajectory files as an import format, so that a file
//! written by `pedirl import`, `rollout` or `demos synth` can be read back
//! through the same door (and moved into another frame by a transform).
//!
//! The file already holds metres and seconds: there are no rows, frames or
//! repairs. The transform of the options is applied to positions,
//! velocities and headings; with the identity transform the set comes back
//! bit for bit as it was written. Trajectories are read, transformed and
//! handed on one at a time.

use std::cell::RefCell;
use std::path::Path;

use super::error::ImportError;
use super::options::{ImportOptions, OptionsError};
use super::report::{ImportReport, TransformReport};
use super::sink::TrajectorySink;
use super::TraceFormat;
use crate::store::mcap::{
    read_trajectories_from_bytes_with, read_trajectories_with, TrajectorySetMeta, FORMAT_VERSION,
};
use crate::trajectory::{DatasetTransform, Trajectory};

/// Reads `path` (from `bytes` when given), transforms each trajectory and
/// hands it to `sink`.
pub(crate) fn import(
    path: &Path,
    bytes: Option<&[u8]>,
    options: &ImportOptions,
    sink: &mut dyn TrajectorySink,
) -> Result<ImportReport, ImportError> {
    check_options(path, options)?;
    let native = TraceFormat::Mcap.native_unit_scale();
    let transform = &options.transform;
    let mut frame_rate = None;
    let (mut trajectories, mut samples) = (0, 0);
    // `begin` and `each` both reach the sink; the reader calls them one
    // after the other, never both at once.
    let sink = RefCell::new(sink);
    let begin = |meta: TrajectorySetMeta| {
        frame_rate = meta.frame_rate;
        sink.borrow_mut().begin(meta)
    };
    let each = |mut t: Trajectory| {
        apply(transform, native, &mut t);
        trajectories += 1;
        samples += t.samples.len();
        sink.borrow_mut().trajectory(t)
    };
    match bytes {
        Some(bytes) => read_trajectories_from_bytes_with(path, bytes, begin, each)?,
        None => read_trajectories_with(path, begin, each)?,
    }
    Ok(ImportReport {
        file: path.to_path_buf(),
        format: TraceFormat::Mcap,
        layout: format!("pedirl MCAP (format version {FORMAT_VERSION})"),
        lines_ignored: 0,
        pedestrians_read: trajectories,
        samples_read: samples,
        pedestrians_kept: trajectories,
        samples_kept: samples,
        frame_rate,
        frame_step: None,
        unit_scale: transform.scale_for(native),
        transform: TransformReport::of(transform, native),
        repairs: Vec::new(),
    })
}

fn check_options(path: &Path, options: &ImportOptions) -> Result<(), ImportError> {
    // Frame options would silently mean nothing for a file of seconds.
    if options.frame_rate.is_some() || options.frame_step.is_some() {
        return Err(ImportError::InvalidOptions {
            path: path.to_path_buf(),
            source: OptionsError::NotForFormat { option: "frame_rate / frame_step", format: TraceFormat::Mcap.name() },
        });
    }
    Ok(())
}

/// Moves one trajectory read from the file by the transform.
fn apply(transform: &DatasetTransform, native: f64, trajectory: &mut Trajectory) {
    // Skipping the identity keeps every bit (even the sign of a zero).
    if is_identity(transform, native) {
        return;
    }
    for sample in &mut trajectory.samples {
        sample.position = transform.apply_point(sample.position, native);
        sample.velocity = sample.velocity.map(|v| transform.apply_vector(v, native));
        sample.heading = sample.heading.map(|h| {
            // A heading is a direction: map its unit vector.
            let [x, y] = transform.apply_vector([h.cos(), h.sin()], native);
            y.atan2(x)
        });
    }
}

fn is_identity(transform: &DatasetTransform, native: f64) -> bool {
    transform.scale_for(native) == 1.0
        && !transform.swap_xy
        && !transform.flip_x
        && !transform.flip_y
        && transform.offset == [0.0, 0.0]
}
