//! The sweep file (TOML, docs/sweeps.md): the tasks (a scenario and its
//! demonstrations, or an import step from a raw recording), the seeds,
//! the settings every task shares, and the settings to vary, as a grid of
//! values and as named variants. Paths are relative to the file's folder
//! and may name environment variables (`${PEDIRL_HERMES_DIR}`,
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
    /// The tasks.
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

/// A sweep file read from disk, with where it was read from.
#[derive(Debug, Clone)]
pub struct LoadedSweep {
    /// The file (as given).
    pub path: PathBuf,
    /// Its folder, absolute: relative paths in the file resolve against it.
    pub base: PathBuf,
    /// The contents.
    pub file: SweepFile,
}

impl LoadedSweep {
    /// Reads and parses `path`.
    pub fn load(path: &Path) -> Result<Self, SweepError> {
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
        let file: SweepFile = toml::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        let absolute = std::path::absolute(path).map_err(read)?;
        let base = absolute.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Self { path: path.to_path_buf(), base, file })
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

    #[test]
    fn unknown_keys_are_refused() {
        let err = toml::from_str::<SweepFile>("seeds = [0]\nsede = 1\n").unwrap_err().to_string();
        assert!(err.contains("sede"), "{err}");
    }
}
