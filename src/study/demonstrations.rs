//! Reading a study's demonstrations: the real traces of a file selected by
//! the scenario's `[demo_selection]`, and their replay in the scenario.
//! Nothing here prints; what a user should hear (how many were selected,
//! which walk into a wall) comes back as [`notes`](ReplayedDemonstrations::notes).

use std::path::{Path, PathBuf};

use super::{StudyError, DEFAULT_DEMOS};
use crate::demos::replay::{replay_trajectories, ReplayOptions, ReplaySet};
use crate::irl::Demonstrations;
use crate::scenario::Scenario;
use crate::store::mcap::{read_trajectories, read_trajectories_from_bytes};
use crate::trajectory::TrajectorySet;

/// The shipped demonstrations of the default maze ([`DEFAULT_DEMOS`]),
/// embedded as the default scenario is, so that `run`, `irl`, `report` and
/// `view` work from any directory.
pub const EMBEDDED_DEMOS_MCAP: &[u8] = include_bytes!("../../data/maze-demos.mcap");

/// Reads a study's demonstrations file. [`DEFAULT_DEMOS`] names the shipped
/// file: when the working directory has no file of that name, the embedded
/// copy is read (as `--scenario NAME` reads a shipped scenario). Any other
/// missing file is an error naming it and the directory it was looked for
/// in.
pub fn read_demonstrations(path: &Path) -> Result<TrajectorySet, StudyError> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if path == Path::new(DEFAULT_DEMOS) {
                return Ok(read_trajectories_from_bytes(path, EMBEDDED_DEMOS_MCAP)?);
            }
            let place = match std::env::current_dir() {
                Ok(cwd) if path.is_relative() => format!(" (in {})", cwd.display()),
                _ => String::new(),
            };
            Err(StudyError::MissingDemonstrations { file: path.display().to_string(), place, source: e })
        }
        // Anything else (a directory, no permission) is read and reported
        // by the reader.
        _ => Ok(read_trajectories(path)?),
    }
}

/// The traces of a file that pass the scenario's `[demo_selection]`.
#[derive(Debug, Clone)]
pub struct SelectedTraces {
    /// The file.
    pub path: PathBuf,
    /// The kept traces.
    pub set: TrajectorySet,
    /// Traces in the file.
    pub total: usize,
}

impl SelectedTraces {
    /// Reads `path` and applies the scenario's `[demo_selection]`; fails
    /// when none is left.
    pub fn read(scenario: &Scenario, path: &Path) -> Result<Self, StudyError> {
        let selected = Self::read_allowing_none(scenario, path)?;
        if selected.set.trajectories.is_empty() {
            return Err(StudyError::NoneSelected { total: selected.total, file: path.display().to_string() });
        }
        Ok(selected)
    }

    /// [`Self::read`] that keeps an empty selection (the replay refuses it
    /// later, as no demonstrations).
    fn read_allowing_none(scenario: &Scenario, path: &Path) -> Result<Self, StudyError> {
        Self::select(scenario, read_demonstrations(path)?, path)
    }

    /// Applies the scenario's `[demo_selection]` to `set`, read from `path`.
    pub fn select(scenario: &Scenario, set: TrajectorySet, path: &Path) -> Result<Self, StudyError> {
        let total = set.trajectories.len();
        let selection = scenario
            .demo_selection
            .select(&set)
            .map_err(|source| StudyError::Selection { file: path.display().to_string(), source })?;
        Ok(Self { path: path.to_path_buf(), set: selection.set, total })
    }

    /// "selected K of N ..." when the selection dropped any.
    pub fn note(&self) -> Option<String> {
        (self.set.trajectories.len() < self.total).then(|| {
            format!(
                "selected {} of {} demonstrations by the scenario's [demo_selection]",
                self.set.trajectories.len(),
                self.total
            )
        })
    }
}

/// The selected demonstrations of a file, replayed in the scenario.
#[derive(Debug, Clone)]
pub struct ReplayedDemonstrations {
    /// What was selected.
    pub selected: SelectedTraces,
    /// Their replay.
    pub replay: ReplaySet,
}

impl ReplayedDemonstrations {
    /// Reads, selects and replays the demonstrations in `path`.
    pub fn load(scenario: &Scenario, path: &Path) -> Result<Self, StudyError> {
        let selected = SelectedTraces::read_allowing_none(scenario, path)?;
        let replay = replay_trajectories(scenario, &selected.set, &ReplayOptions::default())
            .map_err(|source| StudyError::Replay { file: path.display().to_string(), source })?;
        Ok(Self { selected, replay })
    }

    /// The states IRL learns from.
    pub fn demonstrations(&self, scenario: &Scenario) -> Demonstrations {
        Demonstrations::from_replay(&self.replay, scenario)
    }

    /// Demonstrations that walk into a wall.
    pub fn flagged(&self) -> usize {
        self.replay.flagged().count()
    }

    /// What a user should be told: the selection, and a warning per
    /// demonstration that walks into a wall.
    pub fn notes(&self) -> Vec<String> {
        let path = self.selected.path.display();
        let mut notes: Vec<String> = self.selected.note().into_iter().collect();
        notes.extend(self.replay.flagged().map(|demo| {
            format!(
                "warning: demonstration {} of {path} walks {:.3} m into a wall{}",
                demo.trajectory_id,
                demo.stats.max_penetration,
                demo.stats.max_penetration_time.map(|t| format!(" at t = {t:.2} s")).unwrap_or_default()
            )
        }));
        notes
    }
}
