//! Errors of the importers. Every variant names the file, and every variant
//! about content names the line (1-based) it was found on.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

use super::options::OptionsError;

/// Position of a sample in a recording: a frame number for frame-based
/// formats, a time in seconds for CSV files with a time column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stamp {
    /// Frame number as written in the file.
    Frame(i64),
    /// Time in seconds as written in the file.
    Time(f64),
}

impl fmt::Display for Stamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stamp::Frame(frame) => write!(f, "frame {frame}"),
            Stamp::Time(time) => write!(f, "time {time} s"),
        }
    }
}

/// Why a recording could not be imported.
#[derive(Debug, Error)]
pub enum ImportError {
    /// The options are unusable (checked before the file is read).
    #[error("{}: invalid import options: {source}", .path.display())]
    InvalidOptions {
        /// File that was to be imported.
        path: PathBuf,
        /// What is wrong with the options.
        #[source]
        source: OptionsError,
    },
    /// The file could not be read.
    #[error("{}: cannot read file: {source}", .path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file holds no data rows (empty, only comments, or only a header).
    #[error("{}: no data rows ({detail})", .path.display())]
    Empty {
        /// File.
        path: PathBuf,
        /// What the file held instead, e.g. "header only".
        detail: &'static str,
    },
    /// Every pedestrian has fewer than two samples, so no trajectory is
    /// left (a walk needs a start and an end).
    #[error(
        "{}: none of its {pedestrians} pedestrians has two or more samples, so no trajectory is left \
         (single-sample pedestrians are dropped)",
        .path.display()
    )]
    NoTrajectories {
        /// File.
        path: PathBuf,
        /// Pedestrians read.
        pedestrians: usize,
    },
    /// A position (after the unit scale and transform) lies beyond the
    /// coordinates the simulator computes with.
    #[error(
        "{}: line {line}: position ({x}, {y}) m lies beyond {limit} m (the simulator computes in f32, whose \
         spacing there is too coarse; check --unit-scale and the transform)",
        .path.display()
    )]
    CoordinateOutOfRange {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// The limit, metres.
        limit: f64,
    },
    /// A CSV header names a column twice.
    #[error("{}: line {line}: header names column {column:?} twice (columns {first} and {second})", .path.display())]
    RepeatedColumn {
        /// File.
        path: PathBuf,
        /// Line number of the header.
        line: usize,
        /// The column name.
        column: String,
        /// 1-based position of its first occurrence.
        first: usize,
        /// 1-based position of the repeat.
        second: usize,
    },
    /// A line is not valid UTF-8.
    #[error("{}: line {line}: not valid UTF-8 text", .path.display())]
    InvalidUtf8 {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
    },
    /// A line is longer than [`super::MAX_LINE_BYTES`]: not a trace file,
    /// or a damaged one.
    #[error("{}: line {line}: longer than {limit} bytes, the limit for one line (not a trace file, or a damaged one)", .path.display())]
    LineTooLong {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// The limit, bytes.
        limit: usize,
    },
    /// A row has the wrong number of fields.
    #[error("{}: line {line}: expected {expected} columns, found {found}", .path.display())]
    WrongColumnCount {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// The accepted column counts, e.g. "4 or 5" or "8 (as on line 1)".
        expected: String,
        /// Number of fields on the line.
        found: usize,
    },
    /// A CSV header lacks a required column.
    #[error("{}: line {line}: header has no column {column:?} (header: {header})", .path.display())]
    MissingColumn {
        /// File.
        path: PathBuf,
        /// Line number of the header.
        line: usize,
        /// The required column, e.g. "x" or "time or frame".
        column: String,
        /// The header as read.
        header: String,
    },
    /// A field is not a number.
    #[error("{}: line {line}: field {field} is not a number: {text:?}", .path.display())]
    NotNumeric {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Column name, e.g. "X".
        field: String,
        /// The text found.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{}: line {line}: field {field} is not finite: {text:?}", .path.display())]
    NotFinite {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Column name.
        field: String,
        /// The text found.
        text: String,
    },
    /// An id or frame field is not a whole number (or an id is negative).
    #[error("{}: line {line}: field {field} must be {expected}: {text:?}", .path.display())]
    NotInteger {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Column name.
        field: String,
        /// The text found.
        text: String,
        /// What was expected, e.g. "a whole number >= 0".
        expected: &'static str,
    },
    /// Within one pedestrian, a row's frame (or time) is earlier than the
    /// previous row's, in file order.
    #[error("{}: line {line}: pedestrian {pedestrian} goes back from {previous} (line {previous_line}) to {current}", .path.display())]
    FramesBackwards {
        /// File.
        path: PathBuf,
        /// Line of the offending row.
        line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// Stamp of the previous row of this pedestrian.
        previous: Stamp,
        /// Line of that previous row.
        previous_line: usize,
        /// Stamp of the offending row.
        current: Stamp,
    },
    /// The same (pedestrian, frame) appears twice with identical values and
    /// the repair policy forbids removing duplicates.
    #[error("{}: line {line}: pedestrian {pedestrian} repeats {stamp} of line {first_line} (exact duplicate; the repair policy forbids removing it)", .path.display())]
    DuplicateSample {
        /// File.
        path: PathBuf,
        /// Line of the repeated row.
        line: usize,
        /// Line of the first occurrence.
        first_line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// The repeated stamp.
        stamp: Stamp,
    },
    /// The same (pedestrian, frame) appears twice with different values.
    #[error("{}: line {line}: pedestrian {pedestrian} has {stamp} twice with different values (first on line {first_line})", .path.display())]
    ConflictingDuplicate {
        /// File.
        path: PathBuf,
        /// Line of the second occurrence.
        line: usize,
        /// Line of the first occurrence.
        first_line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// The repeated stamp.
        stamp: Stamp,
    },
    /// A frame number is not on the file's frame grid (first frame plus a
    /// multiple of the frame step) relative to the pedestrian's previous row.
    #[error("{}: line {line}: pedestrian {pedestrian}: frame {frame} is not a whole number of frame steps ({step}) after frame {previous}", .path.display())]
    OffGrid {
        /// File.
        path: PathBuf,
        /// Line number, 1-based.
        line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// Previous frame of this pedestrian.
        previous: i64,
        /// The offending frame.
        frame: i64,
        /// The frame step in use.
        step: i64,
    },
    /// More frames are missing than the repair policy interpolates.
    #[error("{}: line {line}: pedestrian {pedestrian} has a gap from frame {from_frame} to frame {to_frame} ({missing} missing frames, at most {limit} are interpolated)", .path.display())]
    GapTooLarge {
        /// File.
        path: PathBuf,
        /// Line of the row after the gap.
        line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// Last frame before the gap.
        from_frame: i64,
        /// First frame after the gap.
        to_frame: i64,
        /// Number of missing frames.
        missing: i64,
        /// The policy's limit.
        limit: u32,
    },
    /// Two consecutive samples of a pedestrian imply a speed no walker
    /// reaches, which usually means the unit scale or frame rate is wrong.
    #[error("{}: line {line}: pedestrian {pedestrian} moves at {speed:.1} m/s (limit {limit} m/s); check the unit scale (0.01 for centimetres, 0.001 for millimetres) and the frame rate", .path.display())]
    ImplausibleSpeed {
        /// File.
        path: PathBuf,
        /// Line of the later sample.
        line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// The speed found, metres per second after scaling.
        speed: f64,
        /// The limit, metres per second.
        limit: f64,
    },
    /// One pedestrian has more rows (or, after gap filling, samples) than
    /// [`MAX_SAMPLES_PER_PEDESTRIAN`](super::MAX_SAMPLES_PER_PEDESTRIAN),
    /// which are held in memory while its trajectory is built.
    #[error(
        "{}: line {line}: pedestrian {pedestrian} has more than {limit} samples, the limit for one pedestrian \
         (its samples are held in memory; more is usually a wrong id column)",
        .path.display()
    )]
    TooManySamples {
        /// File.
        path: PathBuf,
        /// Line of the first row (or of the row after the gap) past the limit.
        line: usize,
        /// Pedestrian id.
        pedestrian: u64,
        /// The limit.
        limit: usize,
    },
    /// The file has more distinct pedestrians than
    /// [`MAX_PEDESTRIANS`](super::MAX_PEDESTRIANS).
    #[error(
        "{}: line {line}: pedestrian {pedestrian} is past the limit of {limit} distinct pedestrians in one file \
         (check the id column, or split the file)",
        .path.display()
    )]
    TooManyPedestrians {
        /// File.
        path: PathBuf,
        /// Line of the first row of the pedestrian past the limit.
        line: usize,
        /// Its id.
        pedestrian: u64,
        /// The limit.
        limit: usize,
    },
    /// Sorting the rows through temporary files failed (a full disk, or a
    /// folder that cannot be written).
    #[error("{}: sorting the rows by pedestrian through temporary files in {} failed: {source}", .path.display(), .dir.display())]
    Spill {
        /// File being imported.
        path: PathBuf,
        /// Folder of the temporary files.
        dir: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the imported trajectories failed (the message names the
    /// output file). Boxed like [`ImportError::Mcap`].
    #[error(transparent)]
    Write(Box<crate::store::mcap::McapError>),
    /// An MCAP input file could not be read (its message names the file
    /// and what is damaged).
    /// Boxed because it is large; it names the file itself.
    #[error(transparent)]
    Mcap(Box<crate::store::mcap::McapError>),
    /// A JuPedSim SQLite file could not be read (its message names the
    /// file, table, column and row). Boxed like [`ImportError::Mcap`].
    #[error(transparent)]
    Jupedsim(Box<crate::store::ecosystem::JupedsimError>),
    /// The CSV reader failed for another reason.
    #[error("{}: line {line}: {source}", .path.display())]
    Csv {
        /// File.
        path: PathBuf,
        /// Line number, 1-based (0 when the reader gave none).
        line: usize,
        /// Underlying error.
        #[source]
        source: csv::Error,
    },
}

impl From<crate::store::ecosystem::JupedsimError> for ImportError {
    fn from(e: crate::store::ecosystem::JupedsimError) -> Self {
        ImportError::Jupedsim(Box::new(e))
    }
}

impl From<crate::store::mcap::McapError> for ImportError {
    /// An error reading an MCAP input file.
    fn from(e: crate::store::mcap::McapError) -> Self {
        ImportError::Mcap(Box::new(e))
    }
}
