//! Measuring finished tasks again: a measure added to `pedirl compare`
//! after a sweep ran (the clearance KS, the shape energy, the paths unlike
//! any real walk) is filled in from the tasks' run folders without running
//! any study again.

use std::collections::BTreeMap;

use super::measures::{Measures, TaskResult};
use super::plan::{Plan, PlannedTask};
use super::SweepError;

/// What [`remeasure`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remeasured {
    /// Finished tasks measured again (their `result.json` rewritten).
    pub remeasured: usize,
    /// For each measure (its `result.json` key) that came out other than
    /// before, the tasks it changed in: a measure added since, or a
    /// changed way of measuring.
    pub changed: BTreeMap<String, Vec<String>>,
    /// Tasks not finished, left alone.
    pub unfinished: usize,
}

/// Measures every finished task of `plan` again from its run folder and
/// rewrites its `result.json` with the new [`Measures`]; where, when and
/// how long the task ran stay as they were. `on_task` is called before
/// each finished task. A task whose run cannot be measured stops it with
/// that task's error; the tasks before it are already rewritten, each
/// file atomically.
pub fn remeasure(plan: &Plan, mut on_task: impl FnMut(&PlannedTask)) -> Result<Remeasured, SweepError> {
    let mut done = Remeasured { remeasured: 0, changed: BTreeMap::new(), unfinished: 0 };
    for task in &plan.tasks {
        let files = plan.files(task);
        if !files.is_done() {
            done.unfinished += 1;
            continue;
        }
        on_task(task);
        let old = TaskResult::read(&files)?;
        let measures = Measures::of_run(&files.run_dir(), &task.name)?;
        for key in changed_keys(&old.measures, &measures) {
            done.changed.entry(key).or_default().push(task.name.clone());
        }
        TaskResult { measures, ..old }.write(&files)?;
        done.remeasured += 1;
    }
    Ok(done)
}

/// The keys of the measures whose values differ between `old` and `new`.
fn changed_keys(old: &Measures, new: &Measures) -> Vec<String> {
    let (Ok(serde_json::Value::Object(old)), Ok(serde_json::Value::Object(new))) =
        (serde_json::to_value(old), serde_json::to_value(new))
    else {
        return Vec::new();
    };
    new.iter().filter(|(key, value)| old.get(*key) != Some(value)).map(|(key, _)| key.clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::FidelityMeasures;

    #[test]
    fn the_changed_measures_are_named() {
        let old: Measures = serde_json::from_value(serde_json::json!({
            "success_irl": 1.0, "route_irl": 1.0, "success_baseline": 1.0, "route_baseline": 1.0,
            "length_ratio": 1.0, "speed_ratio": 1.0, "time_ratio": 1.0, "speed_ks": 0.1,
            "min_clearance": 0.0, "procrustes_irl": 1e-4, "procrustes_baseline": 1e-3,
            "procrustes_real": 1e-4, "p": 1e-5, "p_random": 1e-2, "log_likelihood_calibrated": -3.0,
            "irl_learned": true, "best_iteration": 3, "iterations": 30
        }))
        .unwrap();
        let paths = FidelityMeasures { shape_energy: Some(0.01), speed_ks: Some(0.2), ..old.paths.clone() };
        let new = Measures { paths, ..old.clone() };
        assert_eq!(changed_keys(&old, &new), vec!["shape_energy".to_string(), "speed_ks".to_string()]);
        assert!(changed_keys(&old, &old).is_empty());
    }
}
