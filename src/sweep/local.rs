//! Running a sweep's tasks on this machine, `jobs` at a time: each task is
//! `PEDIRL sweep task DIR --index I` in a child process (what a Slurm
//! array task runs too), its output appended to the task's `log.txt`.
//! Finished tasks are skipped, unfinished ones resume.

use std::collections::VecDeque;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::Instant;

use super::plan::{Plan, PlannedTask};
use super::SweepError;

/// What the local runner reports, as it happens.
#[derive(Debug, Clone, Copy)]
pub enum LocalEvent<'a> {
    /// The task was done already.
    Skipped {
        /// The task.
        task: &'a PlannedTask,
    },
    /// The task started (resuming an interrupted run, or from the start).
    Started {
        /// The task.
        task: &'a PlannedTask,
        /// Whether it resumes from a checkpoint.
        resume: bool,
    },
    /// The task ended.
    Finished {
        /// The task.
        task: &'a PlannedTask,
        /// Wall time, seconds.
        seconds: f64,
        /// `None` when it succeeded, else its error line.
        error: Option<&'a str>,
    },
}

/// How a local run of a sweep ended.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalSummary {
    /// Tasks that were done before.
    pub skipped: usize,
    /// Tasks run to the end now.
    pub finished: usize,
    /// Tasks that failed, by name.
    pub failed: Vec<String>,
    /// Wall time, seconds.
    pub wall_time_s: f64,
}

/// Runs tasks in child processes of `program` (the pedirl binary).
#[derive(Debug, Clone)]
pub struct LocalRunner {
    program: PathBuf,
    jobs: usize,
}

/// The arguments of `pedirl` that run task `index` of the sweep in `root`.
pub fn task_arguments(root: &Path, index: usize) -> Vec<std::ffi::OsString> {
    vec!["sweep".into(), "task".into(), root.as_os_str().to_owned(), "--index".into(), index.to_string().into()]
}

impl LocalRunner {
    /// `jobs` tasks at a time (at least one) with the pedirl binary `program`.
    pub fn new(program: PathBuf, jobs: usize) -> Self {
        Self { program, jobs: jobs.max(1) }
    }

    /// Runs every unfinished task of `plan`, or those of `only` when given.
    pub fn run(
        &self,
        plan: &Plan,
        only: Option<&[usize]>,
        on_event: &mut (dyn FnMut(LocalEvent<'_>) + Send),
    ) -> Result<LocalSummary, SweepError> {
        let started = Instant::now();
        let mut summary = LocalSummary::default();
        let mut queue = VecDeque::new();
        for task in &plan.tasks {
            if only.is_some_and(|o| !o.contains(&task.index)) {
                continue;
            }
            if plan.files(task).is_done() {
                summary.skipped += 1;
                on_event(LocalEvent::Skipped { task });
            } else {
                queue.push_back(task);
            }
        }
        let queue = Mutex::new(queue);
        let shared = Mutex::new((on_event, summary));
        let shared_ref = &shared;
        std::thread::scope(|scope| {
            for _ in 0..self.jobs {
                // The guard is consumed by `and_then`: the queue is not held
                // while the task runs.
                let next = || queue.lock().ok().and_then(|mut q| q.pop_front());
                let shared = shared_ref;
                scope.spawn(move || {
                    while let Some(task) = next() {
                        let files = plan.files(task);
                        if let Ok(mut s) = shared.lock() {
                            (s.0)(LocalEvent::Started { task, resume: files.has_checkpoint() });
                        }
                        let begun = Instant::now();
                        let error = self.run_one(plan, task).err();
                        let seconds = begun.elapsed().as_secs_f64();
                        if let Ok(mut s) = shared.lock() {
                            let (on_event, summary) = &mut *s;
                            on_event(LocalEvent::Finished { task, seconds, error: error.as_deref() });
                            match error {
                                None => summary.finished += 1,
                                Some(_) => summary.failed.push(task.name.clone()),
                            }
                        }
                    }
                });
            }
        });
        let (_, mut summary) = shared.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
        summary.wall_time_s = started.elapsed().as_secs_f64();
        Ok(summary)
    }

    /// Runs one task in a child process; `Err` holds its error line.
    fn run_one(&self, plan: &Plan, task: &PlannedTask) -> Result<(), String> {
        let files = plan.files(task);
        let log_path = files.log();
        let mut log = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
        let _ = writeln!(log, "== pedirl sweep task {} --index {} (local) ==", plan.root.display(), task.index);
        let err_log = log.try_clone().map_err(|e| format!("cannot open {}: {e}", log_path.display()))?;
        let status = Command::new(&self.program)
            .args(task_arguments(&plan.root, task.index))
            .stdin(Stdio::null())
            .stdout(log)
            .stderr(err_log)
            .status()
            .map_err(|e| format!("cannot start {}: {e}", self.program.display()))?;
        if status.success() && files.is_done() {
            return Ok(());
        }
        Err(files.error_line().unwrap_or_else(|| format!("{status}; see {}", log_path.display())))
    }
}
