//! What each task of a sweep is doing, from its folder (done, failed with
//! its error line, interrupted with a checkpoint, running under its lock)
//! and, when the sweep was submitted to Slurm, the queue.

use std::collections::BTreeMap;

use super::plan::{Plan, PlannedTask};
use super::slurm::{queue_states, QueueState};
use crate::store::lock::DirLock;

/// The state of one task.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskState {
    /// `result.json` is written.
    Done,
    /// A process runs it now (its folder is locked, or Slurm says so).
    Running {
        /// IRL iterations recorded so far.
        iterations: usize,
    },
    /// Queued in Slurm and not started (or requeued).
    Pending {
        /// Slurm's reason, if any.
        reason: Option<String>,
    },
    /// The last attempt failed.
    Failed {
        /// Its error line.
        error: String,
    },
    /// Stopped before the end (killed, pre-empted, timed out) and not
    /// queued: the next run resumes it.
    Interrupted {
        /// IRL iterations recorded so far.
        iterations: usize,
    },
    /// Nothing has run yet.
    NotStarted,
}

impl TaskState {
    /// One word for tables.
    pub fn word(&self) -> &'static str {
        match self {
            Self::Done => "done",
            Self::Running { .. } => "running",
            Self::Pending { .. } => "pending",
            Self::Failed { .. } => "failed",
            Self::Interrupted { .. } => "interrupted",
            Self::NotStarted => "not started",
        }
    }
}

/// One task's status.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskStatus {
    /// Plan index.
    pub index: usize,
    /// Task name.
    pub name: String,
    /// Its state.
    pub state: TaskState,
    /// Slurm's view, when submitted.
    pub queue: Option<QueueState>,
}

/// The status of every task of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepStatus {
    /// By plan index.
    pub tasks: Vec<TaskStatus>,
}

impl SweepStatus {
    /// Reads the task folders of `plan` and the Slurm queue.
    pub fn read(plan: &Plan) -> Self {
        let queue = queue_states(plan);
        Self { tasks: plan.tasks.iter().map(|t| task_status(plan, t, &queue)).collect() }
    }

    /// Tasks per state word, in the order of [`TaskState::word`]'s states.
    pub fn counts(&self) -> Vec<(&'static str, usize)> {
        let words = ["done", "running", "pending", "failed", "interrupted", "not started"];
        words.iter().map(|w| (*w, self.tasks.iter().filter(|t| t.state.word() == *w).count())).collect()
    }

    /// Whether every task is done.
    pub fn all_done(&self) -> bool {
        self.tasks.iter().all(|t| t.state == TaskState::Done)
    }
}

fn task_status(plan: &Plan, task: &PlannedTask, queue: &BTreeMap<usize, QueueState>) -> TaskStatus {
    let files = plan.files(task);
    let queued = queue.get(&task.index).cloned();
    let slurm = queued.as_ref().map(|q| q.state.as_str());
    let iterations = files.iterations_done();
    let state = if files.is_done() {
        TaskState::Done
    } else if DirLock::is_held(files.dir()) || matches!(slurm, Some("RUNNING" | "COMPLETING")) {
        TaskState::Running { iterations }
    } else if matches!(slurm, Some("PENDING" | "REQUEUED" | "CONFIGURING" | "REQUEUE_HOLD" | "REQUEUE_FED")) {
        TaskState::Pending { reason: queued.as_ref().and_then(|q| q.reason.clone()) }
    } else if let Some(error) = files.error_line() {
        TaskState::Failed { error }
    } else if let Some(state @ ("FAILED" | "TIMEOUT" | "OUT_OF_MEMORY" | "NODE_FAIL" | "CANCELLED")) = slurm {
        TaskState::Failed { error: format!("Slurm: {state}") }
    } else if iterations > 0 || files.run_dir().exists() {
        TaskState::Interrupted { iterations }
    } else {
        TaskState::NotStarted
    };
    TaskStatus { index: task.index, name: task.name.clone(), state, queue: queued }
}
