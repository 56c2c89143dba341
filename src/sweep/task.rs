//! A task's folder and what running a task needs beyond `pedirl run`: its
//! import step, whether its run resumes, and the files that say how it
//! ended (`result.json` when done, `error.txt` when it failed).

use std::path::{Path, PathBuf};

use super::plan::{ImportStep, PlannedTask, TASKS_DIR};
use super::SweepError;
use crate::demos::import::{import_file, ImportOptions, TraceFormat};
use crate::irl::IrlFiles;
use crate::store::atomic::write_bytes_atomically;
use crate::store::mcap::{write_trajectories, Scene};
use crate::trajectory::DatasetTransform;

/// The files of one task's folder, `ROOT/tasks/NAME/`.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskFiles {
    dir: PathBuf,
}

impl TaskFiles {
    /// The folder of task `name` in the sweep folder `root`.
    pub fn new(root: &Path, name: &str) -> Self {
        Self { dir: root.join(TASKS_DIR).join(name) }
    }
    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
    /// `config.toml`: the study settings (`pedirl run --config`).
    pub fn config(&self) -> PathBuf {
        self.dir.join("config.toml")
    }
    /// `demos.mcap`: the imported recording (tasks with an import step).
    pub fn demos(&self) -> PathBuf {
        self.dir.join("demos.mcap")
    }
    /// `run/`: the `pedirl run` output folder.
    pub fn run_dir(&self) -> PathBuf {
        self.dir.join("run")
    }
    /// `result.json`: written last, when the task is done.
    pub fn result(&self) -> PathBuf {
        self.dir.join("result.json")
    }
    /// `error.txt`: the error of the last attempt that failed.
    pub fn error(&self) -> PathBuf {
        self.dir.join("error.txt")
    }
    /// `log.txt`: the output of local attempts (Slurm writes its own).
    pub fn log(&self) -> PathBuf {
        self.dir.join("log.txt")
    }
    /// Whether the task is done.
    pub fn is_done(&self) -> bool {
        self.result().is_file()
    }
    /// Whether an interrupted run left an IRL checkpoint to resume from.
    pub fn has_checkpoint(&self) -> bool {
        IrlFiles::new(&self.run_dir()).checkpoint().state_path().is_file()
    }
    /// IRL iterations the run has recorded so far.
    pub fn iterations_done(&self) -> usize {
        let csv = self.run_dir().join(crate::irl::run::ITERATIONS_CSV_FILE.name());
        std::fs::read_to_string(csv).map(|t| t.lines().count().saturating_sub(1)).unwrap_or(0)
    }
    /// The recorded error line of a failed attempt.
    pub fn error_line(&self) -> Option<String> {
        std::fs::read_to_string(self.error()).ok().map(|t| t.trim().to_string()).filter(|t| !t.is_empty())
    }
    /// Records `message` as the task's error.
    pub fn write_error(&self, message: &str) -> Result<(), SweepError> {
        write_bytes_atomically(&self.error(), format!("{message}\n").as_bytes())
            .map_err(|source| SweepError::Write { path: self.error(), source })
    }
    /// Forgets an earlier attempt's error.
    pub fn clear_error(&self) -> Result<(), SweepError> {
        match std::fs::remove_file(self.error()) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(SweepError::Write { path: self.error(), source: e })
            }
            _ => Ok(()),
        }
    }
}

/// What an import step did.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// Trajectories written.
    pub trajectories: usize,
    /// Pedestrians read.
    pub pedestrians_read: usize,
    /// The file written.
    pub out: PathBuf,
}

/// Runs `task`'s import step into its `demos.mcap`, as `pedirl import
/// --format F FILE --scenario S [--options O] --out demos.mcap` does (an
/// import is deterministic, so an existing file, written atomically, is
/// kept); `None` when there is nothing to import or it is done.
pub fn run_import(task: &PlannedTask, files: &TaskFiles) -> Result<Option<Imported>, SweepError> {
    let Some(step) = &task.import else { return Ok(None) };
    let out = files.demos();
    if out.is_file() {
        return Ok(None);
    }
    let failed = |message: String| SweepError::Import { task: task.name.clone(), file: step.file.clone(), message };
    let scenario = crate::study::load_scenario(step.scenario.as_deref()).map_err(|e| failed(e.to_string()))?;
    let options = import_options(step, &scenario).map_err(failed)?;
    let (mut set, report) = import_file(&step.file, step.format, &options).map_err(|e| failed(e.to_string()))?;
    if step.format != TraceFormat::Mcap {
        set.description = format!("{} in the frame of scenario `{}`", set.description, scenario.name);
    }
    let walls = scenario.wall_segments();
    let scene = Scene { walls: &walls, goal: Some(scenario.goal), agent_radius: scenario.agent.radius };
    write_trajectories(&out, &set, Some(&scene)).map_err(|e| failed(e.to_string()))?;
    Ok(Some(Imported { trajectories: set.trajectories.len(), pedestrians_read: report.pedestrians_read, out }))
}

/// The options file (or the defaults) with the scenario's transform, as
/// `pedirl import` combines them.
fn import_options(step: &ImportStep, scenario: &crate::scenario::Scenario) -> Result<ImportOptions, String> {
    let mut options = match &step.options {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            toml::from_str(&text).map_err(|e| format!("import options {}: {e}", path.display()))?
        }
        None => ImportOptions::default(),
    };
    if step.format != TraceFormat::Mcap && scenario.demo_transform != DatasetTransform::default() {
        if options.transform != DatasetTransform::default() {
            return Err(format!(
                "both the options file's [transform] and scenario `{}`'s [demo_transform] set a transform; keep one",
                scenario.name
            ));
        }
        options.transform = scenario.demo_transform;
    }
    Ok(options)
}
