//! Importing recorded pedestrian trajectories.
//!
//! [`import_file`] reads one file in one of the [`TraceFormat`]s and returns
//! a [`TrajectorySet`] in metres and seconds, transformed into the scenario
//! frame by the options' [`DatasetTransform`](crate::trajectory::DatasetTransform),
//! together with an [`ImportReport`] that counts everything read, repaired
//! and dropped. Nothing is dropped or changed without being counted there.
//!
//! Every importer works in two halves: a format parser turns lines into rows
//! (one per sample, in file order), then a shared assembler groups rows by
//! pedestrian (rows of different pedestrians may interleave, as in the
//! frame-ordered ETH files; they are sorted by pedestrian through bounded
//! memory and temporary files, `spill`), checks that each pedestrian's
//! frames go forward in file order, removes exact duplicates, fills short
//! gaps, converts frames to seconds, rejects implausible speeds and drops
//! pedestrians with a single sample. Trajectories are handed on one at a
//! time ([`TrajectorySink`]), so an import into a file
//! ([`import_file_into`] with an [`McapSink`]) holds one pedestrian at a
//! time, whatever the file's size.

mod assemble;
mod csv;
mod error;
mod eth;
mod juelich;
mod jupedsim;
mod mcap;
mod options;
mod report;
mod sink;
mod spill;
mod text;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use assemble::{MAX_PEDESTRIANS, MAX_SAMPLES_PER_PEDESTRIAN};
pub use error::{ImportError, Stamp};
pub use options::{
    CsvOptions, DuplicatePolicy, ImportOptions, OptionsError, RepairPolicy, DEFAULT_MAX_GAP_FRAMES,
    MAX_GAP_FRAMES_LIMIT, MAX_PLAUSIBLE_SPEED,
};
pub use report::{ImportReport, Repair, RepairKind, TransformReport};
pub use sink::{CollectSink, McapSink, TrajectorySink};
pub use spill::{SpillOptions, DEFAULT_SPILL_BUFFER_ROWS, MAX_MERGE_RUNS};
pub use text::MAX_LINE_BYTES;

use crate::trajectory::TrajectorySet;

/// Frames per second of the Juelich PeTrack recordings.
pub const JUELICH_FRAME_RATE: f64 = 16.0;
/// Annotated frames per second of the ETH/UCY sets.
pub const ETH_FRAME_RATE: f64 = 2.5;
/// Metres per centimetre, the Juelich files' unit.
pub const CENTIMETRE: f64 = 0.01;
/// Metres per metre, the unit of CSV and ETH files.
pub const METRE: f64 = 1.0;

/// File formats [`import_file`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum TraceFormat {
    /// PeTrack text of the Juelich archive: `ID FRAME X Y [Z]`, centimetres,
    /// 16 fps.
    Juelich,
    /// CSV with a header naming id, time or frame, x and y; metres.
    Csv,
    /// ETH/UCY: obsmat `frame id x z y vx vz vy` or `frame id x y`; metres,
    /// 2.5 annotated frames per second.
    Eth,
    /// A pedirl MCAP trajectory file (as written by `pedirl import`,
    /// `rollout` or `demos synth`): metres and seconds, read as written and
    /// then transformed.
    Mcap,
    /// JuPedSim's SQLite trajectory file (`trajectory_data`, `metadata`
    /// with `fps`; metres), as JuPedSim 1.x and PedPy write it.
    #[serde(rename = "jupedsim-sqlite")]
    #[value(name = "jupedsim-sqlite")]
    JupedsimSqlite,
}

impl TraceFormat {
    /// Lower-case name, as used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            TraceFormat::Juelich => "juelich",
            TraceFormat::Csv => "csv",
            TraceFormat::Eth => "eth",
            TraceFormat::Mcap => "mcap",
            TraceFormat::JupedsimSqlite => "jupedsim-sqlite",
        }
    }

    /// Metres per file unit when the transform does not say otherwise.
    pub fn native_unit_scale(self) -> f64 {
        match self {
            TraceFormat::Juelich => CENTIMETRE,
            TraceFormat::Csv | TraceFormat::Eth | TraceFormat::Mcap | TraceFormat::JupedsimSqlite => METRE,
        }
    }

    /// Frame rate when the options do not say otherwise (CSV has none: a
    /// CSV file with frames needs the rate given; MCAP files hold seconds;
    /// a JuPedSim file gives its own in `metadata`).
    pub fn default_frame_rate(self) -> Option<f64> {
        match self {
            TraceFormat::Juelich => Some(JUELICH_FRAME_RATE),
            TraceFormat::Eth => Some(ETH_FRAME_RATE),
            TraceFormat::Csv | TraceFormat::Mcap | TraceFormat::JupedsimSqlite => None,
        }
    }
}

/// Reads `path` as `format` and returns the trajectories (metres, seconds,
/// scenario frame) and a report of what was read and repaired.
///
/// Rows are grouped by pedestrian id; the set lists pedestrians in order of
/// first appearance. See [`ImportError`] for what is rejected and
/// [`RepairPolicy`] for what is repaired. The set is collected from
/// [`import_file_into`], the streaming import (which `pedirl import` uses
/// to write a file of any size with bounded memory).
pub fn import_file(
    path: &Path,
    format: TraceFormat,
    options: &ImportOptions,
) -> Result<(TrajectorySet, ImportReport), ImportError> {
    let mut sink = CollectSink::default();
    let report = import_file_into(path, format, options, &SpillOptions::default(), &mut sink)?;
    Ok((sink.into_set(), report))
}

/// [`import_file`] for a file already in memory; `name` stands for the
/// file in errors and in the report. Text is held to the same
/// [`MAX_LINE_BYTES`] limit as a file.
pub fn import_bytes(
    name: &Path,
    bytes: &[u8],
    format: TraceFormat,
    options: &ImportOptions,
) -> Result<(TrajectorySet, ImportReport), ImportError> {
    let mut sink = CollectSink::default();
    let report = import_bytes_into(name, bytes, format, options, &SpillOptions::default(), &mut sink)?;
    Ok((sink.into_set(), report))
}

/// The streaming import: reads `path` as `format` and hands the set's
/// fields, then each trajectory as soon as it is built, to `sink`; returns
/// the report.
///
/// Memory is bounded whatever the file's size: text is read a line at a
/// time, rows are sorted by pedestrian through temporary files (`spill`
/// says where and from how many rows on; they are removed on every exit),
/// and only one pedestrian's rows and samples are held at once, at most
/// [`MAX_SAMPLES_PER_PEDESTRIAN`] of them, with at most
/// [`MAX_PEDESTRIANS`] pedestrians a file. MCAP input is read a record at
/// a time and handed on a trajectory at a time.
///
/// Errors: the whole file is read first, so errors of a line's format or
/// range (and the limits) are found in file order before any error of a
/// pedestrian's sequence (repeats, backward steps, gaps, speeds), which is
/// found per pedestrian in order of first appearance.
pub fn import_file_into(
    path: &Path,
    format: TraceFormat,
    options: &ImportOptions,
    spill: &SpillOptions,
    sink: &mut dyn TrajectorySink,
) -> Result<ImportReport, ImportError> {
    import_from(path, None, format, options, spill, sink)
}

/// [`import_file_into`] for a file already in memory, named `name`.
pub fn import_bytes_into(
    name: &Path,
    bytes: &[u8],
    format: TraceFormat,
    options: &ImportOptions,
    spill: &SpillOptions,
    sink: &mut dyn TrajectorySink,
) -> Result<ImportReport, ImportError> {
    import_from(name, Some(bytes), format, options, spill, sink)
}

/// Imports `path`, from `bytes` when given and from the file otherwise.
fn import_from(
    path: &Path,
    bytes: Option<&[u8]>,
    format: TraceFormat,
    options: &ImportOptions,
    spill: &SpillOptions,
    sink: &mut dyn TrajectorySink,
) -> Result<ImportReport, ImportError> {
    options.validate().map_err(|source| ImportError::InvalidOptions { path: path.to_path_buf(), source })?;
    if format == TraceFormat::JupedsimSqlite {
        // SQLite reads files, so bytes in memory go through a temporary one.
        let mut grouper = assemble::Grouper::new(path, spill);
        let mut rows = |row| grouper.push(row);
        let parsed = match bytes {
            Some(bytes) => {
                let mut tmp = tempfile::NamedTempFile::new()
                    .map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
                std::io::Write::write_all(&mut tmp, bytes)
                    .map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
                jupedsim::parse(tmp.path(), path, options, &mut rows)?
            }
            None => jupedsim::parse(path, path, options, &mut rows)?,
        };
        return assemble::assemble(path, format, parsed, grouper, options, sink);
    }
    let Some(parse) = text_parser(format) else {
        // Already trajectories: no rows to group or repair.
        return mcap::import(path, bytes, options, sink);
    };
    // Streamed: only the current line, the sort buffer and one
    // pedestrian's rows are held, never the whole text or all rows (a
    // 353 MB trace took 4.4 GB when they were).
    let mut text = match bytes {
        Some(bytes) => text::TextSource::new(path, bytes),
        None => text::TextSource::open(path)?,
    };
    let mut grouper = assemble::Grouper::new(path, spill);
    let parsed = parse(path, &mut text, options, &mut |row| grouper.push(row))?;
    // The text source's buffer is not needed past the parse.
    drop(text);
    assemble::assemble(path, format, parsed, grouper, options, sink)
}

/// A text format's parser: the file's lines to rows, handed to the sink.
type TextParser = fn(
    &Path,
    &mut text::TextSource<'_>,
    &ImportOptions,
    &mut assemble::RowSink<'_>,
) -> Result<assemble::Parsed, ImportError>;

/// The parser of a text format; `None` for MCAP, which holds trajectories,
/// and JuPedSim's SQLite, which is no text.
fn text_parser(format: TraceFormat) -> Option<TextParser> {
    match format {
        TraceFormat::Juelich => Some(juelich::parse),
        TraceFormat::Csv => Some(csv::parse),
        TraceFormat::Eth => Some(eth::parse),
        TraceFormat::Mcap | TraceFormat::JupedsimSqlite => None,
    }
}
