//! [`StudyConfig`]: everything a study is run with, from three layers:
//! a protocol's defaults, an optional TOML file (`--config FILE`), and
//! overrides (the command-line flags, `--set KEY=VALUE`), each layer
//! replacing only the keys it names.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::StudyError;
use crate::irl::{IrlConfig, IrlParams};
use crate::learners::session::TrainingOptions;

/// Demonstrations shipped for the default maze: read from the working
/// directory when it has the file, else from the copy embedded in the
/// binary ([`read_demonstrations`](super::read_demonstrations)).
pub const DEFAULT_DEMOS: &str = "data/maze-demos.mcap";

/// Largest config file read: configs are a few hundred bytes.
const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The IRL protocol a study starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Protocol {
    /// The fast protocol ([`IrlConfig::fast`]).
    #[default]
    Fast,
    /// The reference study's budget with warm start and stop rule
    /// ([`IrlConfig::full`]).
    Full,
    /// The reference study's protocol as published ([`IrlConfig::study`]).
    Study,
}

impl Protocol {
    /// The protocol's IRL settings.
    pub fn irl(self) -> IrlConfig {
        match self {
            Self::Fast => IrlConfig::fast(),
            Self::Full => IrlConfig::full(),
            Self::Study => IrlConfig::study(),
        }
    }
}

/// The Sarsa(lambda) baseline of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselineConfig {
    /// Use the baseline trained in this directory (its `q.bin`) instead of
    /// training one into `OUT/baseline`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
    /// Training settings when it is trained here (its seed is the study's).
    pub training: TrainingOptions,
}

/// Everything a study is run with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// The protocol whose defaults the other keys override.
    pub protocol: Protocol,
    /// Master seed of the baseline, IRL and the comparison (it replaces
    /// `irl.seed` and `baseline.training.seed`).
    pub seed: u64,
    /// Scenario TOML file (absent: the embedded default maze).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<PathBuf>,
    /// Demonstrations (pedirl MCAP; absent: [`DEFAULT_DEMOS`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demos: Option<PathBuf>,
    /// IRL settings.
    pub irl: IrlConfig,
    /// The baseline.
    pub baseline: BaselineConfig,
    /// Rollouts of each policy in the final comparison.
    pub compare_rollouts: u64,
    /// Compare every IRL iteration's policy with the real traces as the
    /// best one is compared at the end (the same rollouts), into
    /// `iteration-fidelity.jsonl`: what another pick of the best iteration
    /// would have delivered. A diagnostic that leaves the run unchanged
    /// and costs the comparison's rollouts once per iteration; off by
    /// default (and not written when off).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub iteration_fidelity: bool,
}

impl StudyConfig {
    /// The defaults of `protocol`.
    pub fn for_protocol(protocol: Protocol) -> Self {
        Self {
            protocol,
            seed: 0,
            scenario: None,
            demos: None,
            irl: protocol.irl(),
            baseline: BaselineConfig { dir: None, training: TrainingOptions::default() },
            compare_rollouts: 200,
            iteration_fidelity: false,
        }
    }

    /// Builds the config from its layers: the defaults of `protocol` (or of
    /// the file's `protocol` key, or the fast protocol), then the file, then
    /// `overrides` (a TOML table of the same shape); `origin` names the
    /// file in errors.
    pub fn layered(
        protocol: Option<Protocol>,
        file: Option<(&str, &str)>,
        overrides: toml::Table,
    ) -> Result<Self, StudyError> {
        let origin = file.map_or("the command-line settings", |(_, origin)| origin).to_string();
        let invalid = |message: String| StudyError::Config { file: origin.clone(), message };
        let file_table = match file {
            Some((text, _)) => text.parse::<toml::Table>().map_err(|e| invalid(e.to_string()))?,
            None => toml::Table::new(),
        };
        let file_protocol = match file_table.get("protocol") {
            Some(value) => {
                Some(value.clone().try_into::<Protocol>().map_err(|e| invalid(format!("key `protocol`: {e}")))?)
            }
            None => None,
        };
        let protocol = protocol.or(file_protocol).unwrap_or_default();
        let mut merged = match toml::Value::try_from(Self::for_protocol(protocol)) {
            Ok(toml::Value::Table(table)) => table,
            _ => return Err(invalid("the protocol's defaults do not serialise as a TOML table".into())),
        };
        merge(&mut merged, file_table);
        merge(&mut merged, overrides);
        merged.insert("protocol".into(), toml::Value::try_from(protocol).map_err(|e| invalid(e.to_string()))?);
        let mut config: Self = toml::Value::Table(merged).try_into().map_err(|e| invalid(e.to_string()))?;
        config.set_seed(config.seed);
        Ok(config)
    }

    /// Sets the master seed (TOML integers stop at `i64::MAX`, so a flag
    /// sets it here rather than as an override).
    pub fn set_seed(&mut self, seed: u64) {
        self.seed = seed;
        self.irl.seed = seed;
        self.baseline.training.seed = seed;
    }

    /// Reads `path` as the file layer of [`Self::layered`].
    pub fn load(path: &Path, protocol: Option<Protocol>, overrides: toml::Table) -> Result<Self, StudyError> {
        let origin = path.display().to_string();
        let read = |source| StudyError::Read { file: origin.clone(), source };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| std::io::Read::read_to_end(&mut std::io::Read::take(f, MAX_CONFIG_BYTES + 1), &mut bytes))
            .map_err(read)?;
        let invalid = |message: String| StudyError::Config { file: origin.clone(), message };
        if bytes.len() as u64 > MAX_CONFIG_BYTES {
            return Err(invalid(format!("larger than {MAX_CONFIG_BYTES} bytes, too large for a study config")));
        }
        let text = String::from_utf8(bytes).map_err(|e| invalid(format!("not UTF-8 text ({e})")))?;
        Self::layered(protocol, Some((&text, &origin)), overrides)
    }

    /// The IRL settings, checked.
    pub fn irl_params(&self) -> Result<IrlParams, StudyError> {
        Ok(self.irl.clone().check()?)
    }

    /// The demonstrations file.
    pub fn demos_path(&self) -> PathBuf {
        self.demos.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_DEMOS))
    }

    /// The settings as TOML text, loadable with `--config`.
    pub fn to_toml(&self) -> Result<String, StudyError> {
        toml::to_string(self)
            .map_err(|e| StudyError::Config { file: "the study settings".into(), message: e.to_string() })
    }
}

/// Sets `key` (dotted, e.g. `irl.soft_q.gamma`) to `value` in `table`,
/// creating the tables on the way.
pub fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut current = table;
    for part in parts {
        let entry = current.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        let toml::Value::Table(next) = entry else { unreachable!("made a table above") };
        current = next;
    }
    current.insert(last.to_string(), value);
}

/// Parses `KEY=VALUE` (VALUE as a TOML value; a bare word is a string) into
/// `table`.
pub fn set_assignment(table: &mut toml::Table, assignment: &str) -> Result<(), StudyError> {
    let invalid = |message: String| StudyError::Config { file: "--set".into(), message };
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| invalid(format!("`{assignment}` is not KEY=VALUE (e.g. irl.soft_q.gamma=0.95)")))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(invalid(format!("`{assignment}`: the key is empty")));
    }
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    set_key(table, key, value);
    Ok(())
}

/// Merges `layer` into `base`: tables merge key by key, anything else
/// replaces. A table with a tag (`kind`, as the learners' behaviour has)
/// replaces the base table whole, since its fields depend on the tag.
fn merge(base: &mut toml::Table, layer: toml::Table) {
    for (key, value) in layer {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(v)) if !v.contains_key("kind") => merge(b, v),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_override_in_order() {
        let file = "protocol = \"full\"\nseed = 3\n[irl]\niterations = 7\n[irl.soft_q]\ngamma = 0.95\n";
        let mut flags = toml::Table::new();
        set_assignment(&mut flags, "irl.iterations=9").unwrap();
        let config = StudyConfig::layered(None, Some((file, "study.toml")), flags).unwrap();
        assert_eq!(config.protocol, Protocol::Full);
        assert_eq!(config.irl.iterations, 9);
        assert_eq!(config.irl.soft_q.gamma, 0.95);
        assert_eq!(config.irl.first_episodes, IrlConfig::full().first_episodes);
        assert_eq!((config.irl.seed, config.baseline.training.seed), (3, 3));
    }

    #[test]
    fn the_protocol_flag_wins_over_the_file() {
        let config =
            StudyConfig::layered(Some(Protocol::Fast), Some(("protocol = \"study\"", "f.toml")), toml::Table::new());
        assert_eq!(config.unwrap().irl, IrlConfig::fast());
    }

    #[test]
    fn unknown_keys_are_refused_naming_the_file_and_key() {
        let err = StudyConfig::layered(None, Some(("[irl]\nlearning_rat = 1.0\n", "bad.toml")), toml::Table::new())
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.toml") && err.contains("learning_rat"), "{err}");
    }

    #[test]
    fn a_config_written_reads_back_the_same() {
        let mut config = StudyConfig::for_protocol(Protocol::Full);
        config.set_seed(5);
        config.scenario = Some("assets/hermes-bo.toml".into());
        let text = config.to_toml().unwrap();
        let back = StudyConfig::layered(None, Some((&text, "x.toml")), toml::Table::new()).unwrap();
        assert_eq!(back, config);
    }

    #[test]
    fn a_bad_assignment_names_the_flag() {
        let err = set_assignment(&mut toml::Table::new(), "gamma").unwrap_err().to_string();
        assert!(err.contains("--set") && err.contains("KEY=VALUE"), "{err}");
    }
}
