//! Sweeps: many studies (recordings x settings x seeds) from one TOML file,
//! run locally or as a Slurm job array, and aggregated into one table.
//!
//! A [`SweepFile`] (docs/sweeps.md) is expanded by [`Plan::expand`] into
//! numbered [`PlannedTask`]s, each one `pedirl run` with its own settings
//! file and folder, written as `tasks.json` ([`Plan::write`]). A task's
//! result depends only on its plan entry: whoever runs it (the
//! [`local`] runner or a Slurm array task, see [`slurm`]) runs the same
//! `pedirl sweep task DIR --index I`, which resumes an unfinished run and
//! skips a finished one. [`status`] reads the task folders (and the Slurm
//! queue), [`collect`](mod@collect) aggregates the finished tasks into `sweep.csv`,
//! `sweep.md` and box plots; [`remeasure`](mod@remeasure) fills in measures
//! added after the tasks ran.

pub mod collect;
pub mod file;
pub mod local;
pub mod measures;
pub mod plan;
pub mod remeasure;
pub mod slurm;
pub mod status;
pub mod task;

pub use collect::{collect, Collected};
pub use file::{ImportSpec, SweepFile, TaskSpec};
pub use measures::{Measures, TaskResult};
pub use plan::{ImportStep, Plan, PlannedTask};
pub use remeasure::{remeasure, Remeasured};
pub use status::{SweepStatus, TaskState, TaskStatus};
pub use task::TaskFiles;

use std::path::PathBuf;

use crate::study::StudyError;

/// Errors of a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A sweep file that cannot be used: names the file and the key.
    #[error("{file}: {message}")]
    File {
        /// The sweep file.
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A sweep folder file that does not parse.
    #[error("{}: {message}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The output folder already holds another plan.
    #[error("{}: holds the plan of another sweep (or of an earlier version of this one); use a new --out", .dir.display())]
    OtherPlan {
        /// The sweep folder.
        dir: PathBuf,
    },
    /// No task of that index.
    #[error("the plan in {} has {count} tasks (0 to {}); there is no task {index}", .dir.display(), .count.saturating_sub(1))]
    NoTask {
        /// The sweep folder.
        dir: PathBuf,
        /// Index asked for.
        index: usize,
        /// Tasks in the plan.
        count: usize,
    },
    /// Importing a task's recording.
    #[error("importing {} for task {task}: {message}", .file.display())]
    Import {
        /// The task.
        task: String,
        /// The recording.
        file: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Reading or analysing a task's study.
    #[error("task {task}: {source}")]
    Study {
        /// The task.
        task: String,
        /// Cause.
        source: Box<StudyError>,
    },
    /// Analysing a finished task.
    #[error("task {task}: {message}")]
    Analysis {
        /// The task.
        task: String,
        /// Cause.
        message: String,
    },
    /// Another process runs this task.
    #[error(transparent)]
    Lock(#[from] crate::store::lock::LockError),
    /// A Slurm command failed.
    #[error("{command}: {message}")]
    Slurm {
        /// The command.
        command: String,
        /// Its error output or the cause.
        message: String,
    },
    /// A figure.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// Nothing finished yet.
    #[error("{}: none of the {total} tasks has finished; nothing to collect", .dir.display())]
    NothingFinished {
        /// The sweep folder.
        dir: PathBuf,
        /// Tasks in the plan.
        total: usize,
    },
}
