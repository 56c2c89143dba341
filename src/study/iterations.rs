//! Every iteration's policy against the real traces (`iteration_fidelity`):
//! each IRL iteration's Q-function walks the study's comparison rollouts
//! and is compared with the real traces exactly as the best iteration is
//! at the end, into `iteration-fidelity.jsonl`. This is what a different
//! pick of the best iteration would have delivered: the run keeps only the
//! best iteration's Q-function, so it can only be measured while the run
//! goes on. A diagnostic; the run itself is the same with it or without.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::analysis::FidelityMeasures;
use crate::analysis::compare::{compare_paths, DEFAULT_POINTS};
use crate::irl::read_json_lines;
use crate::irl::run::{io_at, json_lines};
use crate::irl::{EpisodeWorld, IrlModel, IrlRunError, IterationObserver, IterationRecord, PolicySettings};
use crate::learners::rollout::record_episodes;
use crate::learners::Softmax;
use crate::qfunction::QFunction;
use crate::scenario::Scenario;
use crate::store::atomic::write_bytes_atomically;
use crate::store::run_dir::RunFile;
use crate::trajectory::{Trajectory, TrajectorySet};
use crate::world::Env;

/// One iteration's policy on the comparison rollouts against the real
/// traces: a line of `iteration-fidelity.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationFidelity {
    /// Iteration index.
    pub iteration: u32,
    /// Share of the rollouts that reached the goal.
    pub success: f64,
    /// Share that took the demonstrated route to the goal (0 without one).
    pub route: f64,
    /// The paths against the real traces.
    #[serde(flatten)]
    pub paths: FidelityMeasures,
    /// Mean Procrustes disparity of the paths to their nearest real trace.
    pub procrustes: Option<f64>,
}

/// `iteration-fidelity.jsonl`: the [`IterationFidelity`] of every
/// iteration, one per line.
pub const ITERATION_FIDELITY_FILE: RunFile = RunFile::new("iteration-fidelity.jsonl");

/// Reads `iteration-fidelity.jsonl` (`Ok(None)` when there is none).
pub fn read_iteration_fidelity(path: &Path) -> Result<Option<Vec<IterationFidelity>>, IrlRunError> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        _ => read_json_lines(path, "an iteration's fidelity").map(Some),
    }
}

/// The observer that measures every iteration's policy as the study's
/// final comparison measures the best one: the same rollouts (count,
/// starts, seed) against the same real traces.
pub struct FidelityObserver<'a> {
    scenario: &'a Scenario,
    /// Where the comparison rollouts start (before the walkers' paces).
    world: &'a EpisodeWorld,
    real: &'a TrajectorySet,
    /// Rollouts per iteration, and their seed (the final comparison's).
    rollouts: u64,
    seed: u64,
    /// `iteration-fidelity.jsonl`.
    path: PathBuf,
    /// The rows so far.
    rows: Vec<IterationFidelity>,
}

impl<'a> FidelityObserver<'a> {
    /// An observer rolling out `rollouts` episodes per iteration with
    /// `seed` from `world` in `scenario`, against `real`, writing to `path`.
    pub fn new(
        scenario: &'a Scenario,
        world: &'a EpisodeWorld,
        real: &'a TrajectorySet,
        rollouts: u64,
        seed: u64,
        path: PathBuf,
    ) -> Self {
        Self { scenario, world, real, rollouts, seed, path, rows: Vec::new() }
    }

    /// Writes the rows so far, replacing the file.
    fn write(&self) -> Result<(), IrlRunError> {
        let text = json_lines(&self.rows, &self.path)?;
        write_bytes_atomically(&self.path, text.as_bytes()).map_err(io_at(&self.path))
    }
}

impl IterationObserver for FidelityObserver<'_> {
    fn starting(&mut self, first: u32) -> Result<(), IrlRunError> {
        // A resumed run measures again from its checkpoint on.
        self.rows = if first == 0 { Vec::new() } else { read_iteration_fidelity(&self.path)?.unwrap_or_default() };
        self.rows.retain(|row| row.iteration < first);
        // The iterations before the checkpoint cannot be measured again (their
        // Q-functions are gone), so a run that began without the option
        // cannot take it up halfway; refused before anything is written.
        if !self.rows.iter().map(|row| row.iteration).eq(0..first) {
            return Err(IrlRunError::Observer {
                iteration: first,
                message: format!(
                    "{} does not hold iterations 0-{} (the run began without iteration_fidelity?); \
                     their policies are gone, so start the run afresh in a new directory to measure every iteration",
                    self.path.display(),
                    first - 1
                ),
            });
        }
        self.write()
    }

    fn iterated(
        &mut self,
        model: &IrlModel,
        record: &IterationRecord,
        q: &QFunction,
        settings: &PolicySettings,
    ) -> Result<(), IrlRunError> {
        let world = self.world.clone().with_pace(settings.pace.as_ref());
        let mut env = Env::new(&world.world);
        let policy = Softmax { temperature: settings.temperature };
        let mut paths: Vec<Trajectory> = Vec::new();
        let evaluation = record_episodes(
            &mut env,
            &world.routes,
            q,
            &policy,
            self.rollouts,
            self.seed,
            "",
            |t| {
                paths.push(t);
                Ok::<(), std::convert::Infallible>(())
            },
            |_| {},
        )
        .unwrap_or_else(|never| match never {});
        let learned = TrajectorySet {
            trajectories: paths,
            frame_rate: Some(1.0 / self.scenario.simulation.dt),
            description: String::new(),
        };
        let comparison =
            compare_paths(self.scenario, self.real, &learned, DEFAULT_POINTS).map_err(|e| IrlRunError::Observer {
                iteration: record.iteration,
                message: format!("comparing its paths with the real traces: {e}"),
            })?;
        self.rows.push(IterationFidelity {
            iteration: record.iteration,
            success: evaluation.success_rate,
            route: model.demonstrated_route.as_deref().map_or(0.0, |r| evaluation.route_goal_share(r)),
            paths: FidelityMeasures::of(&comparison),
            procrustes: comparison.learned.procrustes_nearest_real.map(|s| s.mean),
        });
        self.write()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(iteration: u32) -> IterationFidelity {
        let paths = FidelityMeasures {
            length_ratio: Some(1.0),
            speed_ratio: None,
            time_ratio: None,
            speed_ks: Some(0.1),
            min_clearance: None,
            clear_steps: None,
            clearance_ks: None,
            shape_energy: None,
            unlike_any_real: None,
        };
        IterationFidelity { iteration, success: 1.0, route: 0.5, paths, procrustes: Some(1e-3) }
    }

    #[test]
    fn a_resumed_run_measures_again_from_its_checkpoint() {
        let dir = tempfile::tempdir().unwrap();
        let scenario = Scenario::default_maze().unwrap();
        let demos = crate::irl::Demonstrations { demos: Vec::new() };
        let world = EpisodeWorld::new(&scenario, crate::irl::EpisodeStart::Scenario, &demos);
        let real = TrajectorySet { trajectories: Vec::new(), frame_rate: None, description: String::new() };
        let path = dir.path().join(ITERATION_FIDELITY_FILE.name());
        let mut observer = FidelityObserver::new(&scenario, &world, &real, 1, 0, path.clone());
        observer.rows = (0..4).map(row).collect();
        observer.write().unwrap();
        assert_eq!(read_iteration_fidelity(&path).unwrap().unwrap().len(), 4, "one line per row, read back");
        // Killed after iteration 3 was measured but checkpointed after 2.
        observer.starting(2).unwrap();
        assert_eq!(read_iteration_fidelity(&path).unwrap().unwrap(), vec![row(0), row(1)]);
        // A checkpoint past what was measured: refused, the file untouched.
        let error = observer.starting(3).unwrap_err().to_string();
        assert!(
            error.contains("does not hold iterations 0-2") && error.contains("iteration-fidelity.jsonl"),
            "{error}"
        );
        assert_eq!(read_iteration_fidelity(&path).unwrap().unwrap(), vec![row(0), row(1)]);
        std::fs::remove_file(&path).unwrap();
        assert!(observer.starting(1).is_err(), "a resumed run that never measured is refused");
        observer.starting(0).unwrap();
        assert_eq!(read_iteration_fidelity(&path).unwrap().unwrap(), Vec::new(), "a fresh run starts empty");
        // A damaged line is named.
        std::fs::write(&path, "{\"iteration\":0}\n").unwrap();
        let error = read_iteration_fidelity(&path).unwrap_err().to_string();
        assert!(error.contains("iteration-fidelity.jsonl line 1"), "{error}");
        assert!(read_iteration_fidelity(&dir.path().join("absent.jsonl")).unwrap().is_none());
    }
}
