//! Trajectory files of the pedestrian-dynamics ecosystem: PedPy's text
//! trajectory format (PeTrack `id frame x y z`, metres, with a
//! `# framerate:` header) and JuPedSim's SQLite trajectory file (the
//! schema, version 2, that JuPedSim 1.x writes and PedPy's
//! `load_trajectory_from_jupedsim_sqlite` reads). Both number frames, so a
//! [`TrajectorySet`] (seconds) is first laid on a frame grid
//! ([`FrameGrid`]); a time that is not on the grid is refused rather than
//! rounded.

mod frames;
mod jupedsim;
mod pedpy_txt;

use std::path::PathBuf;

use thiserror::Error;

pub use frames::{FrameGrid, FrameRow, GRID_TOLERANCE, MAX_FRAME};
pub use jupedsim::{
    read_jupedsim_sqlite, stream_jupedsim_sqlite, write_jupedsim_sqlite, JupedsimError, JupedsimFile, JupedsimHeader,
    JupedsimRow, JUPEDSIM_DB_VERSION,
};
pub use pedpy_txt::write_pedpy_txt;

use crate::trajectory::TrajectorySet;

/// The file formats [`export`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ExportFormat {
    /// PedPy's text trajectory format (`pedpy.load_trajectory_from_txt`).
    PedpyTxt,
    /// JuPedSim's SQLite trajectory file, version 2
    /// (`pedpy.load_trajectory_from_jupedsim_sqlite`, JuPedSim's viewer).
    JupedsimSqlite,
}

/// The floor an export to JuPedSim SQLite stores in `geometry`.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// The walkable area as WKT.
    pub wkt: String,
    /// `[xmin, ymin, xmax, ymax]` of it, metres.
    pub bounds: [f64; 4],
}

impl Geometry {
    /// The bounding box of every position of `set`, widened by `margin`
    /// metres: the geometry when no scenario gives one (as PedPy's own
    /// `write_trajectory_to_sqlite` does).
    pub fn bounding_box(set: &TrajectorySet, margin: f64) -> Self {
        let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for p in set.trajectories.iter().flat_map(|t| t.samples.iter().map(|s| s.position)) {
            b = [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])];
        }
        if !b.iter().all(|v| v.is_finite()) {
            b = [0.0; 4];
        }
        let [x0, y0, x1, y1] = [b[0] - margin, b[1] - margin, b[2] + margin, b[3] + margin];
        Self {
            wkt: format!("POLYGON (({x0} {y0}, {x1} {y0}, {x1} {y1}, {x0} {y1}, {x0} {y0}))"),
            bounds: [x0, y0, x1, y1],
        }
    }
}

/// Writes `set` to `path` as `format` at `fps` frames per second (default:
/// the set's rate, else its median step), atomically. `geometry` is used
/// by JuPedSim SQLite only.
pub fn export(
    path: &std::path::Path,
    format: ExportFormat,
    set: &TrajectorySet,
    fps: Option<f64>,
    geometry: &Geometry,
) -> Result<ExportSummary, ExportError> {
    match format {
        ExportFormat::PedpyTxt => write_pedpy_txt(path, set, fps),
        ExportFormat::JupedsimSqlite => write_jupedsim_sqlite(path, set, fps, &geometry.wkt, geometry.bounds),
    }
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ExportSummary {
    /// The file written.
    pub file: PathBuf,
    /// Frames per second of the frame grid.
    pub fps: f64,
    /// Trajectories written (one pedestrian id each).
    pub trajectories: usize,
    /// Rows written (one per sample).
    pub rows: usize,
    /// First and last frame written.
    pub frames: [i64; 2],
}

impl ExportSummary {
    /// The summary of `rows` of `set` written to `path` at `fps`.
    fn of(path: &std::path::Path, fps: f64, set: &TrajectorySet, rows: &[FrameRow]) -> Self {
        let first = rows.iter().map(|r| r.frame).min().unwrap_or(0);
        let last = rows.iter().map(|r| r.frame).max().unwrap_or(0);
        Self {
            file: path.to_path_buf(),
            fps,
            trajectories: set.trajectories.len(),
            rows: rows.len(),
            frames: [first, last],
        }
    }
}

/// Why trajectories could not be exported.
#[derive(Debug, Error)]
pub enum ExportError {
    /// The set holds no samples.
    #[error("{}: nothing to export: the set holds no samples", .path.display())]
    Empty {
        /// Output file.
        path: PathBuf,
    },
    /// No frame rate was given, the set has none and no positive time step
    /// exists to infer one from.
    #[error("{}: no frame rate: the set records none and has no positive time step; give one (--frame-rate)", .path.display())]
    NoFrameRate {
        /// Output file.
        path: PathBuf,
    },
    /// The frame rate is not finite and positive.
    #[error("{}: frame rate must be finite and positive, got {fps}", .path.display())]
    BadFrameRate {
        /// Output file.
        path: PathBuf,
        /// The rate.
        fps: f64,
    },
    /// A sample's time is not a whole number of frames.
    #[error(
        "{}: trajectory {id}, sample {sample}: time {time} s is not on the {fps} fps frame grid \
         ({frames} frames); give the rate the set was sampled at (--frame-rate)",
        .path.display()
    )]
    OffGrid {
        /// Output file.
        path: PathBuf,
        /// Trajectory id.
        id: u64,
        /// Index of the sample in its trajectory.
        sample: usize,
        /// Its time, seconds.
        time: f64,
        /// The frame rate.
        fps: f64,
        /// time x fps.
        frames: f64,
    },
    /// Two samples of one trajectory fall on the same frame.
    #[error("{}: trajectory {id} has two samples on frame {frame} at {fps} fps", .path.display())]
    SameFrame {
        /// Output file.
        path: PathBuf,
        /// Trajectory id.
        id: u64,
        /// The frame.
        frame: i64,
        /// The frame rate.
        fps: f64,
    },
    /// Two trajectories share an id (both formats key rows by id).
    #[error("{}: trajectory id {id} occurs twice; both formats need one id per pedestrian", .path.display())]
    DuplicateId {
        /// Output file.
        path: PathBuf,
        /// The id.
        id: u64,
    },
    /// An id does not fit the formats' signed 64-bit integers.
    #[error("{}: trajectory id {id} is larger than {}", .path.display(), i64::MAX)]
    IdTooLarge {
        /// Output file.
        path: PathBuf,
        /// The id.
        id: u64,
    },
    /// Writing failed.
    #[error("{}: cannot write: {source}", .path.display())]
    Io {
        /// Output file.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// SQLite refused a write.
    #[error("{}: SQLite: {source}", .path.display())]
    Sqlite {
        /// Output file.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: rusqlite::Error,
    },
}

/// Lays `set` on its frame grid for an export to `path` (see [`FrameGrid::of`]).
fn grid_rows(
    path: &std::path::Path,
    set: &TrajectorySet,
    fps: Option<f64>,
) -> Result<(FrameGrid, Vec<FrameRow>), ExportError> {
    let grid = FrameGrid::of(path, set, fps)?;
    let rows = grid.rows(path, set)?;
    Ok((grid, rows))
}
