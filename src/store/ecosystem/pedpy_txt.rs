//! PedPy's text trajectory format: the PeTrack `id frame x y z` columns of
//! the Juelich archive, whitespace separated, in metres, with the comment
//! header PedPy's `load_trajectory_from_txt` takes its frame rate
//! (`# framerate: F`) and unit (`x/m`) from.

use std::io::{BufWriter, Write};
use std::path::Path;

use super::{grid_rows, ExportError, ExportSummary};
use crate::store::atomic::write_atomically;
use crate::trajectory::TrajectorySet;

/// Writes `set` to `path` (atomically) as PedPy text at `fps` frames per
/// second (default: see [`FrameGrid::of`](super::FrameGrid::of)). Rows go
/// trajectory by trajectory, frames ascending; z is 0. Coordinates are
/// written in Rust's shortest round-trip form, so PedPy reads back the
/// very f64 values.
pub fn write_pedpy_txt(path: &Path, set: &TrajectorySet, fps: Option<f64>) -> Result<ExportSummary, ExportError> {
    let (grid, rows) = grid_rows(path, set, fps)?;
    // Only fixed text in the header: PedPy reads the first number of any
    // comment line containing "framerate" as the rate, and any line with
    // "in cm" / "in m" as the unit, so a free-form description could
    // change either.
    write_atomically(path, |file| {
        let mut out = BufWriter::new(file);
        writeln!(out, "# pedirl trajectories, {} pedestrians", set.trajectories.len())?;
        writeln!(out, "# framerate: {} fps", grid.fps)?;
        writeln!(out, "# id frame x/m y/m z/m")?;
        for r in &rows {
            writeln!(out, "{} {} {:?} {:?} 0", r.id, r.frame, r.position[0], r.position[1])?;
        }
        out.flush()
    })
    .map_err(|source| ExportError::Io { path: path.to_path_buf(), source })?;
    Ok(ExportSummary::of(path, grid.fps, set, &rows))
}
