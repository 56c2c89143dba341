//! pedirl's own MCAP trajectory files as an import format, so that a file
//! written by `pedirl import`, `rollout` or `demos synth` can be read back
//! through the same door (and moved into another frame by a transform).
//!
//! The file already holds metres and seconds: there are no rows, frames or
//! repairs. The transform of the options is applied to positions,
//! velocities and headings; with the identity transform the set comes back
//! bit for bit as it was written.

use std::path::Path;

use super::error::ImportError;
use super::options::{ImportOptions, OptionsError};
use super::report::{ImportReport, TransformReport};
use super::TraceFormat;
use crate::store::mcap::{read_trajectories, read_trajectories_from_bytes, FORMAT_VERSION};
use crate::trajectory::DatasetTransform;
use crate::trajectory::TrajectorySet;

/// Reads `path` with [`read_trajectories`] and transforms it.
pub(crate) fn import(path: &Path, options: &ImportOptions) -> Result<(TrajectorySet, ImportReport), ImportError> {
    check_options(path, options)?;
    let set = read_trajectories(path).map_err(|e| ImportError::Mcap(Box::new(e)))?;
    Ok(finish(path, set, options))
}

/// [`import`] for a file already in memory, named `name`.
pub(crate) fn import_bytes(
    name: &Path,
    bytes: &[u8],
    options: &ImportOptions,
) -> Result<(TrajectorySet, ImportReport), ImportError> {
    check_options(name, options)?;
    let set = read_trajectories_from_bytes(name, bytes).map_err(|e| ImportError::Mcap(Box::new(e)))?;
    Ok(finish(name, set, options))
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

/// Transforms the set read from `path` and reports it.
fn finish(path: &Path, mut set: TrajectorySet, options: &ImportOptions) -> (TrajectorySet, ImportReport) {
    let native = TraceFormat::Mcap.native_unit_scale();
    let transform = &options.transform;
    // Skipping the identity keeps every bit (even the sign of a zero).
    if !is_identity(transform, native) {
        for sample in set.trajectories.iter_mut().flat_map(|t| t.samples.iter_mut()) {
            sample.position = transform.apply_point(sample.position, native);
            sample.velocity = sample.velocity.map(|v| transform.apply_vector(v, native));
            sample.heading = sample.heading.map(|h| {
                // A heading is a direction: map its unit vector.
                let [x, y] = transform.apply_vector([h.cos(), h.sin()], native);
                y.atan2(x)
            });
        }
    }
    let samples = set.sample_count();
    let report = ImportReport {
        file: path.to_path_buf(),
        format: TraceFormat::Mcap,
        layout: format!("pedirl MCAP (format version {FORMAT_VERSION})"),
        lines_ignored: 0,
        pedestrians_read: set.trajectories.len(),
        samples_read: samples,
        pedestrians_kept: set.trajectories.len(),
        samples_kept: samples,
        frame_rate: set.frame_rate,
        frame_step: None,
        unit_scale: transform.scale_for(native),
        transform: TransformReport::of(transform, native),
        repairs: Vec::new(),
    };
    (set, report)
}

fn is_identity(transform: &DatasetTransform, native: f64) -> bool {
    transform.scale_for(native) == 1.0
        && !transform.swap_xy
        && !transform.flip_x
        && !transform.flip_y
        && transform.offset == [0.0, 0.0]
}
