//! Learning curves: per-window aggregates of episode statistics.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::EpisodeStats;

/// Aggregates of one window of consecutive episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveWindow {
    /// First episode of the window.
    pub first_episode: u64,
    /// Episodes in the window.
    pub episodes: u64,
    /// Share of episodes that reached the goal.
    pub success_rate: f64,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// Mean wall-contact steps per episode.
    pub mean_wall_contacts: f64,
    /// Mean path length of the successful episodes, metres (0 if none).
    pub mean_success_path_length: f64,
    /// Exploration rate at the window's last episode.
    pub epsilon: f64,
}

/// A learning curve under construction and its finished windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearningCurve {
    /// Episodes per window.
    pub window: u64,
    /// Finished windows.
    pub windows: Vec<CurveWindow>,
    #[serde(skip)]
    pending: Vec<EpisodeStats>,
}

impl LearningCurve {
    /// An empty curve with `window` episodes per point (at least 1).
    pub fn new(window: u64) -> Self {
        Self { window: window.max(1), windows: Vec::new(), pending: Vec::new() }
    }

    /// Adds one episode; closes a window when it is full.
    pub fn push(&mut self, stats: &EpisodeStats) {
        self.pending.push(stats.clone());
        if self.pending.len() as u64 >= self.window {
            self.close_window();
        }
    }

    /// Closes a partly filled last window (call once at the end).
    pub fn finish(&mut self) {
        if !self.pending.is_empty() {
            self.close_window();
        }
    }

    fn close_window(&mut self) {
        let n = self.pending.len() as f64;
        let successes: Vec<_> = self.pending.iter().filter(|s| s.reached_goal()).collect();
        let mean = |f: &dyn Fn(&EpisodeStats) -> f64| self.pending.iter().map(f).sum::<f64>() / n;
        let window = CurveWindow {
            first_episode: self.pending[0].episode,
            episodes: self.pending.len() as u64,
            success_rate: successes.len() as f64 / n,
            mean_steps: mean(&|s| f64::from(s.steps)),
            mean_return: mean(&|s| s.total_reward),
            mean_wall_contacts: mean(&|s| f64::from(s.wall_contacts)),
            mean_success_path_length: if successes.is_empty() {
                0.0
            } else {
                successes.iter().map(|s| s.path_length).sum::<f64>() / successes.len() as f64
            },
            epsilon: self.pending.last().map_or(0.0, |s| s.epsilon),
        };
        self.windows.push(window);
        self.pending.clear();
    }

    /// Writes the finished windows as CSV, atomically.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut writer = csv::Writer::from_writer(Vec::new());
        for w in &self.windows {
            writer.serialize(w).map_err(std::io::Error::other)?;
        }
        let bytes = writer.into_inner().map_err(|e| std::io::Error::other(e.to_string()))?;
        crate::store::atomic::write_bytes_atomically(path, &bytes)
    }
}
