//! `summary.json`: one type that writes it and reads it back.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::analysis::Headline;
use super::fidelity::Fidelity;
use super::StudyError;
use crate::irl::IrlSummary;
use crate::learners::Evaluation;
use crate::store::atomic::write_bytes_atomically;

/// `summary.json` of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    /// The IRL run.
    pub irl: IrlSummary,
    /// The Sarsa(lambda) baseline, greedy policy.
    pub baseline: Evaluation,
    /// The IRL best iteration, soft policy.
    pub irl_best: Evaluation,
    /// Demonstrations replayed.
    pub demonstrations: usize,
    /// How many of them penetrated a wall.
    pub flagged_demonstrations: usize,
    /// Where the baseline's Q-function is (`OUT/baseline`, or the
    /// `--baseline` directory).
    pub baseline_dir: String,
    /// The baseline directory relative to the run directory (absent when
    /// no relative path joins them), so a run moved together with a
    /// baseline outside it (a cross-validation's first fold) still finds it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline_from_run: Option<String>,
    /// Scenario file (absent: the embedded default maze).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_file: Option<String>,
    /// Demonstrations file.
    pub demos_file: String,
    /// Held-out log-likelihoods of the policies (absent without a hold-out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fidelity: Option<Fidelity>,
    /// Headline numbers (`pedirl run`, after the report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub headline: Option<Headline>,
}

impl StudySummary {
    /// Writes the summary to `path` atomically; returns the bytes written.
    pub fn write(&self, path: &Path) -> Result<Vec<u8>, StudyError> {
        let json = serde_json::to_vec_pretty(self).map_err(|e| StudyError::parse(path, e.to_string()))?;
        write_bytes_atomically(path, &json)
            .map_err(|source| StudyError::Write { file: path.display().to_string(), source })?;
        Ok(json)
    }

    /// Reads a summary written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| StudyError::NotAStudy { file: path.display().to_string(), source })?;
        serde_json::from_str(&text).map_err(|e| StudyError::parse(path, format!("not the summary of an IRL run: {e}")))
    }
}
