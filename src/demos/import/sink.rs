//! Where a streamed import hands its trajectories: into a set in memory
//! ([`CollectSink`], behind [`import_file`](super::import_file)) or one at
//! a time into an MCAP file ([`McapSink`], behind `pedirl import`).

use std::path::{Path, PathBuf};

use super::error::ImportError;
use crate::store::mcap::{McapError, Scene, TrajectorySetMeta, TrajectoryWriter};
use crate::trajectory::{Trajectory, TrajectorySet};

/// Receives a streamed import's results
/// ([`import_file_into`](super::import_file_into)).
pub trait TrajectorySink {
    /// Called once, after the whole input was read and before the first
    /// trajectory, with the set's frame rate and description.
    fn begin(&mut self, meta: TrajectorySetMeta) -> Result<(), ImportError>;
    /// Called with each kept trajectory, in order of first appearance.
    fn trajectory(&mut self, trajectory: Trajectory) -> Result<(), ImportError>;
}

/// Collects the trajectories into a [`TrajectorySet`].
#[derive(Debug, Default)]
pub struct CollectSink {
    set: TrajectorySet,
}

impl CollectSink {
    /// The set collected.
    pub fn into_set(self) -> TrajectorySet {
        self.set
    }
}

impl TrajectorySink for CollectSink {
    fn begin(&mut self, meta: TrajectorySetMeta) -> Result<(), ImportError> {
        self.set.frame_rate = meta.frame_rate;
        self.set.description = meta.description;
        Ok(())
    }

    fn trajectory(&mut self, trajectory: Trajectory) -> Result<(), ImportError> {
        self.set.trajectories.push(trajectory);
        Ok(())
    }
}

/// Writes each trajectory into an MCAP file as it comes, through the
/// atomic [`TrajectoryWriter`]: the file appears only on
/// [`McapSink::finish`]; dropped before (an import error), it leaves
/// nothing behind.
pub struct McapSink<'a> {
    out: PathBuf,
    scene: Option<Scene<'a>>,
    suffix: String,
    writer: Option<TrajectoryWriter>,
    written: usize,
}

impl<'a> McapSink<'a> {
    /// A sink writing to `out`, with `scene` drawn under the trajectories
    /// and `suffix` appended to the set's description.
    pub fn new(out: &Path, scene: Option<Scene<'a>>, suffix: String) -> Self {
        Self { out: out.to_path_buf(), scene, suffix, writer: None, written: 0 }
    }

    /// Finishes the file (renamed into place); returns the trajectories
    /// written.
    pub fn finish(self) -> Result<usize, ImportError> {
        let writer = self.writer.ok_or_else(|| {
            ImportError::Write(Box::new(McapError::InvalidInput {
                path: self.out.clone(),
                what: "the imported set".to_string(),
                reason: "the import handed nothing to write",
            }))
        })?;
        writer.finish().map_err(|e| ImportError::Write(Box::new(e)))?;
        Ok(self.written)
    }
}

impl TrajectorySink for McapSink<'_> {
    fn begin(&mut self, mut meta: TrajectorySetMeta) -> Result<(), ImportError> {
        meta.description.push_str(&self.suffix);
        let writer = TrajectoryWriter::create(&self.out, meta, self.scene.as_ref())
            .map_err(|e| ImportError::Write(Box::new(e)))?;
        self.writer = Some(writer);
        Ok(())
    }

    fn trajectory(&mut self, trajectory: Trajectory) -> Result<(), ImportError> {
        let writer = self.writer.as_mut().ok_or_else(|| {
            ImportError::Write(Box::new(McapError::InvalidInput {
                path: self.out.clone(),
                what: format!("trajectory {}", trajectory.id),
                reason: "it came before the set's description",
            }))
        })?;
        writer.write_trajectory(&trajectory).map_err(|e| ImportError::Write(Box::new(e)))?;
        self.written += 1;
        Ok(())
    }
}
