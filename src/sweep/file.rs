//! The sweep file (TOML, docs/sweeps.md): the tasks (a scenario and its
//! demonstrations, or an import step from a raw recording), the seeds,
//! the settings every task shares, and the settings to vary, as a grid of
//! values and as named variants. The tasks may come from other sweep
//! files (`include_tasks`), so that sweeps of one set of recordings share
//! one task list. Paths are relative to the folder of the file they are
//! written in and may name environment variables (`${PEDIRL_HERMES_DIR}`,
//! `${PEDIRL_HERMES_DIR:-../data}`).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::SweepError;
use crate::demos::import::TraceFormat;

/// Largest sweep file read: sweep files are a few kilobytes.
const MAX_SWEEP_BYTES: u64 = 1 << 20;

/// A sweep file as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Master seeds; every task and setting runs once per seed.
    pub seeds: Vec<u64>,
    /// k-fold cross-validation: every task, setting and seed runs once per
    /// fold of its demonstrations (`irl.holdout = { fold, folds }`), and
    /// `collect` pools the folds' held-out likelihoods.
    #[serde(default)]
    pub folds: Option<usize>,
    /// Study settings of every task (keys of docs/config.md, e.g.
    /// `protocol`, `irl.iterations`, `baseline.training.episodes`).
    #[serde(default)]
    pub settings: toml::Table,
    /// Settings to vary: each key (dotted, as in `settings`) lists its
    /// values, and every combination is run.
    #[serde(default)]
    pub grid: Option<toml::Table>,
    /// Named variants: each adds its own settings (combined with the grid).
    #[serde(default, rename = "variant")]
    pub variants: Vec<Variant>,
    /// Sweep files whose tasks come first, in this order (only their
    /// tasks: their seeds and settings are not taken).
    #[serde(default)]
    pub include_tasks: Vec<String>,
    /// Keep only these tasks (included or own), in this order.
    #[serde(default)]
    pub only_tasks: Option<Vec<String>>,
    /// The file's own tasks, after the included ones.
    #[serde(default, rename = "task")]
    pub tasks: Vec<TaskSpec>,
}

/// A named set of settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name (in task names, tables and figures).
    pub name: String,
    /// Its settings.
    #[serde(default)]
    pub set: toml::Table,
}

/// One task of the sweep file: a scenario and its demonstrations.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Name (unique in the file; the recording's row in the tables).
    pub name: String,
    /// Scenario file, or a shipped scenario's name (absent: the embedded
    /// default maze).
    #[serde(default)]
    pub scenario: Option<String>,
    /// Demonstrations (pedirl MCAP); absent with `import`, else
    /// `data/maze-demos.mcap` of the working directory.
    #[serde(default)]
    pub demos: Option<String>,
    /// Import the demonstrations from a raw recording first.
    #[serde(default)]
    pub import: Option<ImportSpec>,
}

/// An import step, as `pedirl import --format F FILE --scenario S`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportSpec {
    /// Format of the recording.
    pub format: TraceFormat,
    /// The recording.
    pub file: String,
    /// Import options (TOML, docs/import.md).
    #[serde(default)]
    pub options: Option<String>,
}

/// Where a part of a sweep was written: errors name the file, and its
/// relative paths resolve against the file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// The file (as given, or as included).
    pub path: PathBuf,
    /// Its folder, absolute.
    pub base: PathBuf,
}

impl Origin {
    /// The origin of the file at `path`.
    fn of(path: &Path) -> Result<Self, SweepError> {
        let absolute =
            std::path::absolute(path).map_err(|source| SweepError::Read { path: path.to_path_buf(), source })?;
        let base = absolute.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Self { path: path.to_path_buf(), base })
    }

    /// An error about this file naming `key`.
    pub fn error(&self, key: &str, message: impl std::fmt::Display) -> SweepError {
        SweepError::File { file: self.path.display().to_string(), message: format!("`{key}`: {message}") }
    }

    /// `raw` with its environment variables expanded, resolved against the
    /// file's folder when relative; `key` names it in errors.
    pub fn resolve(&self, raw: &str, key: &str) -> Result<PathBuf, SweepError> {
        let expanded = expand_env(raw, &|name| std::env::var(name).ok()).map_err(|m| self.error(key, m))?;
        let path = PathBuf::from(expanded);
        Ok(if path.is_absolute() { path } else { self.base.join(path) })
    }

    /// [`Self::resolve`], and the file must exist.
    pub fn existing_file(&self, raw: &str, key: &str) -> Result<PathBuf, SweepError> {
        let path = self.resolve(raw, key)?;
        if path.is_file() {
            Ok(path)
        } else {
            Err(self.error(key, format!("{} does not exist (from \"{raw}\")", path.display())))
        }
    }
}

/// A task with the file it was written in.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedTask {
    /// The task as written.
    pub spec: TaskSpec,
    /// The file it was written in (the sweep file or an included one).
    pub origin: Origin,
    /// Its position among that file's own `[[task]]`s (named in errors).
    pub position: usize,
}

impl LoadedTask {
    /// The own `[[task]]`s of `file`, written in `origin`.
    pub fn own(file: &SweepFile, origin: &Origin) -> Vec<Self> {
        let own = file.tasks.iter().enumerate();
        own.map(|(position, spec)| Self { spec: spec.clone(), origin: origin.clone(), position }).collect()
    }

    /// The key of `field` of this task, for errors.
    pub fn key(&self, field: &str) -> String {
        format!("task[{}] ({}).{field}", self.position, self.spec.name)
    }
}

/// A sweep file read from disk, with where it was read from and its
/// tasks, included ones first.
#[derive(Debug, Clone)]
pub struct LoadedSweep {
    /// The file and its folder.
    pub origin: Origin,
    /// The contents.
    pub file: SweepFile,
    /// The tasks to plan: the included files' (in `include_tasks` order),
    /// then the file's own, kept to `only_tasks` when given.
    pub tasks: Vec<LoadedTask>,
}

impl LoadedSweep {
    /// Reads and parses `path` and the files it includes tasks from.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        Self::load_included(path, canonical(path)?, &mut Vec::new())
    }

    /// [`Self::load`] of the file at `path`, whose canonical path is
    /// `canonical`, with the canonical paths of the files including it, to
    /// refuse files that include each other in a loop.
    fn load_included(path: &Path, canonical: PathBuf, including: &mut Vec<PathBuf>) -> Result<Self, SweepError> {
        let origin = Origin::of(path)?;
        let file = read_file(path)?;
        including.push(canonical);
        let mut tasks = Vec::new();
        for (position, raw) in file.include_tasks.iter().enumerate() {
            let key = format!("include_tasks[{position}]");
            let included = origin.existing_file(raw, &key)?;
            let included_canonical = self::canonical(&included)?;
            if including.contains(&included_canonical) {
                return Err(origin.error(
                    &key,
                    format!("{raw} is already including this file: the files include each other in a loop"),
                ));
            }
            tasks.extend(Self::load_included(&included, included_canonical, including)?.tasks);
        }
        including.pop();
        tasks.extend(LoadedTask::own(&file, &origin));
        if let Some(only) = &file.only_tasks {
            tasks = keep_only(tasks, only).map_err(|m| origin.error("only_tasks", m))?;
        }
        Ok(Self { origin, file, tasks })
    }

    /// The file (as given).
    pub fn path(&self) -> &Path {
        &self.origin.path
    }

    /// An error about this file naming `key`.
    pub fn error(&self, key: &str, message: impl std::fmt::Display) -> SweepError {
        self.origin.error(key, message)
    }
}

/// `path` made canonical, so that `../sweeps/a.toml` is seen to be
/// `a.toml`.
fn canonical(path: &Path) -> Result<PathBuf, SweepError> {
    std::fs::canonicalize(path).map_err(|source| SweepError::Read { path: path.to_path_buf(), source })
}

/// Reads and parses the sweep file at `path`.
fn read_file(path: &Path) -> Result<SweepFile, SweepError> {
    let read = |source| SweepError::Read { path: path.to_path_buf(), source };
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| std::io::Read::read_to_end(&mut std::io::Read::take(f, MAX_SWEEP_BYTES + 1), &mut bytes))
        .map_err(read)?;
    let invalid = |message: String| SweepError::File { file: path.display().to_string(), message };
    if bytes.len() as u64 > MAX_SWEEP_BYTES {
        return Err(invalid(format!("larger than {MAX_SWEEP_BYTES} bytes, too large for a sweep file")));
    }
    let text = String::from_utf8(bytes).map_err(|e| invalid(format!("not UTF-8 text ({e})")))?;
    toml::from_str(&text).map_err(|e| invalid(e.to_string()))
}

/// The tasks named in `only`, in its order; a name listed twice or naming
/// no task is an error.
fn keep_only(tasks: Vec<LoadedTask>, only: &[String]) -> Result<Vec<LoadedTask>, String> {
    if only.is_empty() {
        return Err("empty list: name at least one task, or leave only_tasks out".to_string());
    }
    let mut kept = Vec::with_capacity(only.len());
    for (position, name) in only.iter().enumerate() {
        if only[..position].contains(name) {
            return Err(format!("task `{name}` is listed twice"));
        }
        let task = tasks.iter().find(|t| &t.spec.name == name).ok_or_else(|| {
            let known: Vec<&str> = tasks.iter().map(|t| t.spec.name.as_str()).collect();
            format!("no task `{name}` (the tasks are: {})", known.join(", "))
        })?;
        kept.push(task.clone());
    }
    Ok(kept)
}

/// Expands `${NAME}` and `${NAME:-default}` in `text` with `lookup`; an
/// unset variable without a default is an error naming it.
pub fn expand_env(text: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find("${") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        let end = after.find('}').ok_or_else(|| format!("unclosed `${{` in \"{text}\""))?;
        let inner = &after[..end];
        let (name, default) = match inner.split_once(":-") {
            Some((name, default)) => (name, Some(default)),
            None => (inner, None),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("`${{{inner}}}` in \"{text}\" is not a variable name"));
        }
        match (lookup(name).filter(|v| !v.is_empty()), default) {
            (Some(value), _) => out.push_str(&value),
            (None, Some(default)) => out.push_str(default),
            (None, None) => {
                return Err(format!(
                    "environment variable {name} is not set (write ${{{name}:-DEFAULT}} for a default)"
                ))
            }
        }
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(name: &str) -> Option<String> {
        (name == "DATA").then(|| "/data".to_string())
    }

    #[test]
    fn variables_expand_with_defaults() {
        assert_eq!(expand_env("${DATA}/a.txt", &env).unwrap(), "/data/a.txt");
        assert_eq!(expand_env("${NONE:-../x}/a.txt", &env).unwrap(), "../x/a.txt");
        assert_eq!(expand_env("${DATA:-../x}/b", &env).unwrap(), "/data/b");
        assert_eq!(expand_env("plain/path", &env).unwrap(), "plain/path");
        assert!(expand_env("${NONE}/a", &env).unwrap_err().contains("NONE"));
        assert!(expand_env("${DATA", &env).is_err());
    }

    /// Writes `text` as `dir/name` (making its folder).
    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        path
    }

    fn names(sweep: &LoadedSweep) -> Vec<&str> {
        sweep.tasks.iter().map(|t| t.spec.name.as_str()).collect()
    }

    #[test]
    fn included_tasks_come_first_and_resolve_against_their_own_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        write(root, "shared/c.toml", "seeds = [9]\n[[task]]\nname = \"c\"\ndemos = \"c.mcap\"\n");
        write(
            root,
            "shared/b.toml",
            "seeds = [8]\ninclude_tasks = [\"c.toml\"]\n[[task]]\nname = \"b\"\ndemos = \"b.mcap\"\n",
        );
        let a = write(
            root,
            "a.toml",
            "seeds = [0]\ninclude_tasks = [\"shared/b.toml\"]\n[[task]]\nname = \"a\"\ndemos = \"a.mcap\"\n",
        );
        let sweep = LoadedSweep::load(&a).unwrap();
        assert_eq!(names(&sweep), ["c", "b", "a"], "the included files' tasks first, depth first");
        assert_eq!(sweep.file.seeds, [0], "only the tasks are included");
        let shared = std::fs::canonicalize(root.join("shared")).unwrap();
        let c = &sweep.tasks[0];
        assert_eq!(std::fs::canonicalize(&c.origin.base).unwrap(), shared);
        assert_eq!(c.origin.resolve("c.mcap", "demos").unwrap(), c.origin.base.join("c.mcap"));
        let err = c.origin.existing_file("c.mcap", &c.key("demos")).unwrap_err().to_string();
        assert!(err.contains("c.toml") && err.contains("task[0] (c).demos"), "the included file is named: {err}");
        assert_eq!(sweep.tasks[2].origin.base, std::path::absolute(root).unwrap());
    }

    #[test]
    fn only_tasks_keeps_the_named_tasks_in_its_order() {
        let dir = tempfile::tempdir().unwrap();
        let tasks = "[[task]]\nname = \"x\"\n[[task]]\nname = \"y\"\n[[task]]\nname = \"z\"\n";
        write(dir.path(), "all.toml", &format!("seeds = [0]\n{tasks}"));
        let some = |only: &str| {
            let text = format!("seeds = [0]\ninclude_tasks = [\"all.toml\"]\nonly_tasks = {only}\n");
            LoadedSweep::load(&write(dir.path(), "some.toml", &text))
        };
        assert_eq!(names(&some("[\"z\", \"x\"]").unwrap()), ["z", "x"]);
        for (only, expected) in [
            ("[\"w\"]", "no task `w` (the tasks are: x, y, z)"),
            ("[\"x\", \"x\"]", "listed twice"),
            ("[]", "empty list"),
        ] {
            let err = some(only).unwrap_err().to_string();
            assert!(err.contains("some.toml") && err.contains("only_tasks") && err.contains(expected), "{err}");
        }
    }

    #[test]
    fn files_including_each_other_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let a = write(dir.path(), "a.toml", "seeds = [0]\ninclude_tasks = [\"sub/b.toml\"]\n");
        write(dir.path(), "sub/b.toml", "seeds = [0]\ninclude_tasks = [\"../a.toml\"]\n");
        let err = LoadedSweep::load(&a).unwrap_err().to_string();
        assert!(err.contains("b.toml") && err.contains("include_tasks[0]") && err.contains("loop"), "{err}");
        let own = write(dir.path(), "own.toml", "seeds = [0]\ninclude_tasks = [\"./own.toml\"]\n");
        assert!(LoadedSweep::load(&own).unwrap_err().to_string().contains("loop"));
        let missing = write(dir.path(), "missing.toml", "seeds = [0]\ninclude_tasks = [\"gone.toml\"]\n");
        let err = LoadedSweep::load(&missing).unwrap_err().to_string();
        assert!(err.contains("missing.toml") && err.contains("include_tasks[0]") && err.contains("gone.toml"), "{err}");
    }

    #[test]
    fn unknown_keys_are_refused() {
        let err = toml::from_str::<SweepFile>("seeds = [0]\nsede = 1\n").unwrap_err().to_string();
        assert!(err.contains("sede"), "{err}");
    }
}
