//! JuPedSim's SQLite trajectory files ([`crate::store::ecosystem`]) as an
//! import format: the rows of `trajectory_data` (frame, id, pos_x, pos_y;
//! metres) in frame, id order go through the shared assembler like the
//! rows of a text file, at the `fps` of `metadata`. Row numbers stand in
//! for line numbers in errors. The rows are streamed, never held whole.

use std::path::Path;

use super::assemble::{Parsed, Row, RowSink, Timing};
use super::error::{ImportError, Stamp};
use super::options::ImportOptions;
use super::TraceFormat;
use crate::store::ecosystem::stream_jupedsim_sqlite;

/// Reads `file` (named `path` in errors) and hands its rows, transformed
/// by the options, to `sink`.
pub(crate) fn parse(
    file: &Path,
    path: &Path,
    options: &ImportOptions,
    sink: &mut RowSink<'_>,
) -> Result<Parsed, ImportError> {
    let native = TraceFormat::JupedsimSqlite.native_unit_scale();
    let transform = &options.transform;
    // Streamed: each row goes to the sink as SQLite reads it.
    let file = stream_jupedsim_sqlite(file, path, |r| {
        sink(Row {
            // Ids are checked non-negative by the reader.
            id: r.id as u64,
            stamp: Stamp::Frame(r.frame),
            position: transform.apply_point(r.position, native),
            velocity: None,
            extra: [0.0, 0.0],
            line: r.row,
        })
    })?;
    let version = file.version.map_or("no version".to_string(), |v| format!("version {v}"));
    Ok(Parsed {
        layout: format!("JuPedSim SQLite ({version}): trajectory_data(frame, id, pos_x, pos_y)"),
        lines_ignored: 0,
        timing: Timing::Frames {
            rate: options.frame_rate.unwrap_or(file.fps),
            step: i64::from(options.frame_step.unwrap_or(1)),
        },
        unit_scale: transform.scale_for(native),
    })
}
