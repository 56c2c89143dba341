//! Expanding a sweep file into numbered tasks (tasks x settings x seeds)
//! and the plan file `tasks.json` that holds them. Every check a sweep
//! file needs happens here, before anything runs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::file::{LoadedSweep, Origin};
use super::task::TaskFiles;
use super::SweepError;
use crate::demos::import::TraceFormat;
use crate::irl::HoldOut;
use crate::store::atomic::write_bytes_atomically;
use crate::study::config::set_key;
use crate::study::{StudyConfig, DEFAULT_DEMOS};

/// The plan file in a sweep folder.
pub const PLAN_FILE: &str = "tasks.json";
/// The folder of the task folders.
pub const TASKS_DIR: &str = "tasks";
/// Version of the plan file's layout.
const PLAN_VERSION: u32 = 1;
/// Name of the setting of a sweep that varies nothing.
pub const DEFAULT_SETTING: &str = "default";
/// Keys the sweep file sets elsewhere than in its settings.
const RESERVED_KEYS: [(&str, &str); 3] =
    [("seed", "the top-level `seeds`"), ("scenario", "each [[task]]"), ("demos", "each [[task]]")];

/// The numbered tasks of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Layout version.
    pub version: u32,
    /// The sweep file it was made from (absolute).
    pub sweep_file: PathBuf,
    /// The sweep folder (absolute): task folders are `ROOT/tasks/NAME`.
    pub root: PathBuf,
    /// The tasks, by index.
    pub tasks: Vec<PlannedTask>,
}

/// One task: one `pedirl run` with its own settings into its own folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedTask {
    /// Index (the Slurm array index).
    pub index: usize,
    /// Unique name, also the folder under `tasks/`.
    pub name: String,
    /// The sweep file's task (the recording).
    pub task: String,
    /// The setting: variant and grid values, or `default`.
    pub setting: String,
    /// Master seed.
    pub seed: u64,
    /// The fold it holds out, with the sweep's `folds` (k-fold
    /// cross-validation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold: Option<usize>,
    /// Import step, run before the study.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub import: Option<ImportStep>,
    /// The study's settings (written as the task's `config.toml`).
    pub config: StudyConfig,
}

/// `pedirl import --format FORMAT FILE --scenario SCENARIO [--options F]`
/// into the task folder's `demos.mcap`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImportStep {
    /// Format of the recording.
    pub format: TraceFormat,
    /// The recording.
    pub file: PathBuf,
    /// The scenario whose frame the traces are moved into (absent: the
    /// default maze).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<PathBuf>,
    /// Import options file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub options: Option<PathBuf>,
}

/// One combination of varied settings.
#[derive(Debug, Clone)]
struct Setting {
    name: String,
    /// Dotted keys and their values, applied in order.
    keys: Vec<(String, toml::Value)>,
}

/// The leaves of `table`, as dotted keys under `prefix`.
fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match value {
            // A tagged table (the learners' behaviour) is one value.
            toml::Value::Table(t) if !t.contains_key("kind") => leaves(t, &path, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// A value as it appears in a setting's name.
fn label(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Letters, digits and `-_.=,` kept; anything else becomes `_`.
fn folder_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.=,".contains(c) { c } else { '_' }).collect()
}

impl Plan {
    /// Expands `sweep` into numbered tasks, with the sweep folder `root`
    /// (absolute); refuses, naming the file and key, unknown settings, an
    /// empty grid or seed list, missing files and duplicate names.
    pub fn expand(sweep: &LoadedSweep, root: &Path) -> Result<Self, SweepError> {
        let file = &sweep.file;
        if file.seeds.is_empty() {
            return Err(sweep.error("seeds", "no seeds: list at least one, e.g. seeds = [0, 1, 2]"));
        }
        let mut seen = BTreeSet::new();
        for seed in &file.seeds {
            if !seen.insert(seed) {
                return Err(sweep.error("seeds", format!("seed {seed} is listed twice")));
            }
        }
        if sweep.tasks.is_empty() {
            return Err(sweep.error("task", "no [[task]] and no include_tasks: the sweep has nothing to run"));
        }
        let mut shared = Vec::new();
        leaves(&file.settings, "", &mut shared);
        check_keys(sweep, "settings", &shared)?;
        let settings = settings(sweep)?;
        let folds: Vec<Option<usize>> = match file.folds {
            None => vec![None],
            Some(k) if k < 2 => {
                return Err(sweep.error("folds", format!("{k}: k-fold cross-validation needs at least 2 folds")))
            }
            Some(k) => {
                let holdout = |key: &String| key == "irl.holdout" || key.starts_with("irl.holdout.");
                if shared.iter().chain(settings.iter().flat_map(|s| &s.keys)).any(|(key, _)| holdout(key)) {
                    return Err(sweep.error("folds", "the folds set irl.holdout: do not set it as well"));
                }
                (0..k).map(Some).collect()
            }
        };

        let mut names = BTreeMap::new();
        let mut tasks = Vec::new();
        for loaded in &sweep.tasks {
            let (spec, origin) = (&loaded.spec, &loaded.origin);
            let key = |field: &str| loaded.key(field);
            if spec.name.trim().is_empty() {
                return Err(origin.error(&format!("task[{}].name", loaded.position), "empty task name"));
            }
            if let Some(first) = names.insert(spec.name.clone(), &origin.path) {
                let also =
                    if *first == origin.path { String::new() } else { format!(" (also in {})", first.display()) };
                return Err(origin.error(&key("name"), format!("duplicate task name `{}`{also}", spec.name)));
            }
            let scenario = match &spec.scenario {
                Some(raw) => Some(scenario_path(origin, raw, &key("scenario"))?),
                None => None,
            };
            let import = match &spec.import {
                Some(import) => {
                    if spec.demos.is_some() {
                        return Err(origin.error(&key("demos"), "give either `demos` or `import`, not both"));
                    }
                    Some(ImportStep {
                        format: import.format,
                        file: origin.existing_file(&import.file, &key("import.file"))?,
                        scenario: scenario.clone(),
                        options: import
                            .options
                            .as_deref()
                            .map(|raw| origin.existing_file(raw, &key("import.options")))
                            .transpose()?,
                    })
                }
                None => None,
            };
            let demos = match (&spec.demos, &import) {
                (Some(raw), _) => Some(origin.existing_file(raw, &key("demos"))?),
                (None, Some(_)) => None,
                (None, None) => {
                    let default = std::path::absolute(DEFAULT_DEMOS)
                        .map_err(|source| SweepError::Read { path: DEFAULT_DEMOS.into(), source })?;
                    if !default.is_file() {
                        return Err(origin.error(
                            &key("demos"),
                            format!("absent, and the default {} does not exist here", default.display()),
                        ));
                    }
                    Some(default)
                }
            };
            for setting in &settings {
                for (&seed, &fold) in file.seeds.iter().flat_map(|s| folds.iter().map(move |f| (s, f))) {
                    let index = tasks.len();
                    let fold_suffix = fold.map_or(String::new(), |f| format!("-f{f}"));
                    let name = folder_safe(&format!("{index:03}-{}-{}-s{seed}{fold_suffix}", spec.name, setting.name));
                    let files = TaskFiles::new(root, &name);
                    let mut config = setting_config(sweep, &setting.keys, &shared, &spec.name, &setting.name)?;
                    config.set_seed(seed);
                    config.scenario.clone_from(&scenario);
                    config.demos = Some(demos.clone().unwrap_or_else(|| files.demos()));
                    if let (Some(fold), Some(folds)) = (fold, file.folds) {
                        config.irl.holdout = HoldOut::Fold { fold, folds };
                    }
                    tasks.push(PlannedTask {
                        index,
                        name,
                        task: spec.name.clone(),
                        setting: setting.name.clone(),
                        seed,
                        fold,
                        import: import.clone(),
                        config,
                    });
                }
            }
        }
        let path = sweep.path();
        let sweep_file = std::path::absolute(path).map_err(|source| SweepError::Read { path: path.into(), source })?;
        Ok(Self { version: PLAN_VERSION, sweep_file, root: root.to_path_buf(), tasks })
    }

    /// Writes the task folders with their `config.toml` and then
    /// `tasks.json` into the plan's root. A folder holding this very plan
    /// is left as it is; one holding another plan is refused.
    pub fn write(&self) -> Result<(), SweepError> {
        let plan_file = self.root.join(PLAN_FILE);
        if plan_file.exists() {
            let existing = Self::read(&self.root)?;
            return if existing == *self { Ok(()) } else { Err(SweepError::OtherPlan { dir: self.root.clone() }) };
        }
        for task in &self.tasks {
            let files = self.files(task);
            let dir = files.dir();
            std::fs::create_dir_all(dir).map_err(|source| SweepError::Write { path: dir.to_path_buf(), source })?;
            let text = task
                .config
                .to_toml()
                .map_err(|e| SweepError::Study { task: task.name.clone(), source: Box::new(e) })?;
            write_bytes_atomically(&files.config(), text.as_bytes())
                .map_err(|source| SweepError::Write { path: files.config(), source })?;
        }
        let json = serde_json::to_vec_pretty(self)
            .map_err(|e| SweepError::Parse { path: plan_file.clone(), message: e.to_string() })?;
        write_bytes_atomically(&plan_file, &json).map_err(|source| SweepError::Write { path: plan_file, source })
    }

    /// Reads the plan of the sweep folder `dir`.
    pub fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| SweepError::Read { path: path.clone(), source })?;
        let plan: Self = serde_json::from_str(&text).map_err(|e| SweepError::Parse {
            path: path.clone(),
            message: format!("not a sweep plan (made by `pedirl sweep plan`): {e}"),
        })?;
        if plan.version != PLAN_VERSION {
            return Err(SweepError::Parse {
                path,
                message: format!("plan version {}, this pedirl reads version {PLAN_VERSION}", plan.version),
            });
        }
        Ok(plan)
    }

    /// Task `index`.
    pub fn task(&self, index: usize) -> Result<&PlannedTask, SweepError> {
        self.tasks.get(index).ok_or(SweepError::NoTask { dir: self.root.clone(), index, count: self.tasks.len() })
    }

    /// The files of `task`.
    pub fn files(&self, task: &PlannedTask) -> TaskFiles {
        TaskFiles::new(&self.root, &task.name)
    }

    /// The tasks' names of the sweep file, in order.
    pub fn task_names(&self) -> Vec<&str> {
        first_seen(self.tasks.iter().map(|t| t.task.as_str()))
    }

    /// The settings' names, in order.
    pub fn setting_names(&self) -> Vec<&str> {
        first_seen(self.tasks.iter().map(|t| t.setting.as_str()))
    }
}

/// The distinct `names`, in the order they first appear.
fn first_seen<'a>(names: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen: Vec<&str> = Vec::new();
    for name in names {
        if !seen.contains(&name) {
            seen.push(name);
        }
    }
    seen
}

/// A scenario: a file (resolved against the folder of the sweep file it
/// is written in) or a shipped scenario's name.
fn scenario_path(origin: &Origin, raw: &str, key: &str) -> Result<PathBuf, SweepError> {
    let path = origin.resolve(raw, key)?;
    if path.is_file() {
        return Ok(path);
    }
    let bare = Path::new(raw);
    if bare.components().count() == 1 && bare.extension().is_none() && crate::scenario::Scenario::shipped(raw).is_some()
    {
        return Ok(bare.to_path_buf());
    }
    Err(origin.error(key, format!("{} does not exist and `{raw}` is no shipped scenario", path.display())))
}

/// Refuses reserved keys and keys the study does not know, naming them.
fn check_keys(sweep: &LoadedSweep, section: &str, keys: &[(String, toml::Value)]) -> Result<(), SweepError> {
    for (key, value) in keys {
        let named = format!("{section}.{key}");
        if let Some((_, owner)) = RESERVED_KEYS.iter().find(|(k, _)| k == key) {
            return Err(sweep.error(&named, format!("is set by {owner}, not as a setting")));
        }
        let mut table = toml::Table::new();
        set_key(&mut table, key, value.clone());
        let text = toml::to_string(&table).map_err(|e| sweep.error(&named, e))?;
        StudyConfig::layered(None, Some((&text, "")), toml::Table::new())
            .map_err(|e| sweep.error(&named, study_message(&e)))?;
    }
    Ok(())
}

/// The variants x the grid's combinations, each with its keys checked.
fn settings(sweep: &LoadedSweep) -> Result<Vec<Setting>, SweepError> {
    let file = &sweep.file;
    let mut combos: Vec<Setting> = vec![Setting { name: String::new(), keys: Vec::new() }];
    if let Some(grid) = &file.grid {
        let mut axes = Vec::new();
        leaves(grid, "", &mut axes);
        if axes.is_empty() {
            return Err(sweep.error("grid", "empty grid: list the values of at least one setting, or leave [grid] out"));
        }
        for (key, values) in axes {
            let named = format!("grid.{key}");
            let toml::Value::Array(values) = values else {
                return Err(sweep.error(&named, "expected a list of values, e.g. [0.9, 0.95]"));
            };
            if values.is_empty() {
                return Err(sweep.error(&named, "empty list of values: the grid would have no task"));
            }
            let checked: Vec<(String, toml::Value)> = values.iter().map(|v| (key.clone(), v.clone())).collect();
            check_keys(sweep, "grid", &checked)?;
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    let key = &key;
                    values.iter().map(move |v| {
                        let part = format!("{key}={}", label(v));
                        let name = if c.name.is_empty() { part } else { format!("{},{part}", c.name) };
                        let mut keys = c.keys.clone();
                        keys.push((key.clone(), v.clone()));
                        Setting { name, keys }
                    })
                })
                .collect();
        }
    }
    let mut variants = Vec::new();
    let mut names = BTreeSet::new();
    for (position, v) in file.variants.iter().enumerate() {
        let named = format!("variant[{position}].name");
        if v.name.trim().is_empty() {
            return Err(sweep.error(&named, "empty variant name"));
        }
        if v.name == DEFAULT_SETTING {
            return Err(sweep.error(&named, format!("`{DEFAULT_SETTING}` names the sweep's unvaried setting")));
        }
        if !names.insert(v.name.clone()) {
            return Err(sweep.error(&named, format!("duplicate variant name `{}`", v.name)));
        }
        let mut keys = Vec::new();
        leaves(&v.set, "", &mut keys);
        check_keys(sweep, &format!("variant[{position}] ({}).set", v.name), &keys)?;
        variants.push(Setting { name: v.name.clone(), keys });
    }
    if variants.is_empty() {
        variants.push(Setting { name: String::new(), keys: Vec::new() });
    }
    let mut out = Vec::new();
    for v in &variants {
        for c in &combos {
            let name = match (v.name.is_empty(), c.name.is_empty()) {
                (true, true) => DEFAULT_SETTING.to_string(),
                (false, true) => v.name.clone(),
                (true, false) => c.name.clone(),
                (false, false) => format!("{},{}", v.name, c.name),
            };
            out.push(Setting { name, keys: v.keys.iter().chain(&c.keys).cloned().collect() });
        }
    }
    Ok(out)
}

/// The study settings of one setting: the shared settings, then its keys.
fn setting_config(
    sweep: &LoadedSweep,
    keys: &[(String, toml::Value)],
    shared: &[(String, toml::Value)],
    task: &str,
    setting: &str,
) -> Result<StudyConfig, SweepError> {
    let mut table = toml::Table::new();
    for (key, value) in shared.iter().chain(keys) {
        set_key(&mut table, key, value.clone());
    }
    let named = format!("task {task}, setting {setting}");
    let text = toml::to_string(&table).map_err(|e| sweep.error(&named, e))?;
    let config = StudyConfig::layered(None, Some((&text, "")), toml::Table::new())
        .map_err(|e| sweep.error(&named, study_message(&e)))?;
    config.irl_params().map_err(|e| sweep.error(&named, e))?;
    Ok(config)
}

/// What the study says about settings it was given as a nameless file:
/// the last line of a TOML error (its first lines quote that file, which
/// the user never wrote).
fn study_message(e: &crate::study::StudyError) -> String {
    let text = e.to_string();
    let quoted = |l: &str| {
        let l = l.trim();
        l.is_empty()
            || l.starts_with("TOML parse error")
            || l.starts_with('|')
            || l.split_once(" |").is_some_and(|(n, _)| n.chars().all(|c| c.is_ascii_digit()))
    };
    let kept: Vec<&str> = text.trim_start_matches(": ").lines().filter(|l| !quoted(l)).map(str::trim).collect();
    kept.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::file::{LoadedTask, SweepFile};

    fn sweep(text: &str) -> LoadedSweep {
        let demos = concat!(env!("CARGO_MANIFEST_DIR"), "/data/maze-demos.mcap");
        let text = format!("{text}\n[[task]]\nname = \"maze\"\ndemos = \"{demos}\"\n");
        let file: SweepFile = toml::from_str(&text).unwrap();
        let origin = Origin { path: "s.toml".into(), base: env!("CARGO_MANIFEST_DIR").into() };
        LoadedSweep { tasks: LoadedTask::own(&file, &origin), origin, file }
    }

    #[test]
    fn variants_times_grid_times_seeds_in_order() {
        let s = sweep(
            "seeds = [0, 1]\n[settings]\nirl.iterations = 3\n[grid]\nirl.learning_rate = [0.3, 0.6]\n\
             [[variant]]\nname = \"cold\"\nset = { irl.warm_start = false }\n[[variant]]\nname = \"warm\"\n",
        );
        let plan = Plan::expand(&s, Path::new("/sweep")).unwrap();
        let names: Vec<&str> = plan.tasks.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names.len(), 8);
        assert_eq!(names[0], "000-maze-cold,irl.learning_rate=0.3-s0");
        assert_eq!(names[7], "007-maze-warm,irl.learning_rate=0.6-s1");
        let first = &plan.tasks[0].config;
        assert_eq!(
            (first.irl.iterations, first.irl.learning_rate, first.irl.warm_start, first.seed),
            (3, 0.3, false, 0)
        );
        assert!(plan.tasks[7].config.irl.warm_start && plan.tasks[7].config.irl.seed == 1);
    }

    #[test]
    fn nothing_varied_is_the_default_setting() {
        let plan = Plan::expand(&sweep("seeds = [5]"), Path::new("/sweep")).unwrap();
        assert_eq!(plan.tasks.len(), 1);
        assert_eq!(plan.tasks[0].setting, DEFAULT_SETTING);
        assert_eq!(plan.tasks[0].config, {
            let mut c = StudyConfig::for_protocol(crate::study::Protocol::Fast);
            c.set_seed(5);
            c.demos = plan.tasks[0].config.demos.clone();
            c
        });
    }
}
