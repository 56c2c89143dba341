//! Stop rule for an inner learning run: end it once its learning curve has
//! flattened, instead of always spending the whole episode budget.
//!
//! The criterion: the curve is cut into windows of `window` episodes; a
//! window is *flat* when, against the window before it, its success rate
//! moved by at most `success_tolerance` (absolute) and its mean episode
//! length by at most `steps_tolerance` (relative). The run stops after
//! `patience` flat windows in a row, and never before `min_episodes`.
//! Both quantities describe behaviour, not values: the return's scale
//! depends on the reward being learned, and the behaviour is what the
//! next IRL step measures.

use serde::{Deserialize, Serialize};

use super::curve::{CurveWindow, LearningCurve};
use super::EpisodeStats;

/// When a learning curve counts as converged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergenceRule {
    /// Episodes per window of the learning curve.
    pub window: u64,
    /// Never stop before this many episodes.
    pub min_episodes: u64,
    /// Consecutive flat windows needed.
    pub patience: u32,
    /// Largest change of the window's success rate (absolute, 0..1) that
    /// still counts as flat.
    pub success_tolerance: f64,
    /// Largest relative change of the window's mean episode length that
    /// still counts as flat.
    pub steps_tolerance: f64,
}

impl Default for ConvergenceRule {
    /// Windows of 500 episodes; 3 flat windows in a row, at least 2,000
    /// episodes; flat = success within 3 points and mean length within 5%.
    /// On the maze a window's mean length has a standard error of 1-3%
    /// (behaviour with 20% uniform actions), so 5% is above the noise.
    fn default() -> Self {
        Self { window: 500, min_episodes: 2_000, patience: 3, success_tolerance: 0.03, steps_tolerance: 0.05 }
    }
}

impl ConvergenceRule {
    /// Checks the settings; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.window == 0 {
            return Err("early_stop.window must be at least 1 episode".into());
        }
        if self.patience == 0 {
            return Err("early_stop.patience must be at least 1 window".into());
        }
        for (name, value) in [("success_tolerance", self.success_tolerance), ("steps_tolerance", self.steps_tolerance)]
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("early_stop.{name} must be a non-negative number, got {value}"));
            }
        }
        Ok(())
    }

    /// True when `current` has barely moved from `previous`.
    fn flat(&self, previous: &CurveWindow, current: &CurveWindow) -> bool {
        let success_moved = (current.success_rate - previous.success_rate).abs();
        let steps_moved = (current.mean_steps - previous.mean_steps).abs() / previous.mean_steps.max(1.0);
        success_moved <= self.success_tolerance && steps_moved <= self.steps_tolerance
    }
}

/// Watches a learning run's episodes and says when the rule is met.
#[derive(Debug, Clone)]
pub struct ConvergenceMonitor {
    rule: ConvergenceRule,
    curve: LearningCurve,
    episodes: u64,
    flat_windows: u32,
}

impl ConvergenceMonitor {
    /// A monitor for a run that starts now.
    pub fn new(rule: ConvergenceRule) -> Self {
        let curve = LearningCurve::new(rule.window);
        Self { rule, curve, episodes: 0, flat_windows: 0 }
    }

    /// Adds one episode; true once the run has converged.
    pub fn observe(&mut self, stats: &EpisodeStats) -> bool {
        self.episodes += 1;
        let closed_before = self.curve.windows.len();
        self.curve.push(stats);
        if self.curve.windows.len() > closed_before {
            if let [.., previous, current] = self.curve.windows.as_slice() {
                self.flat_windows = if self.rule.flat(previous, current) { self.flat_windows + 1 } else { 0 };
            }
        }
        self.episodes >= self.rule.min_episodes && self.flat_windows >= self.rule.patience
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Termination;

    fn episode(i: u64, steps: u32, goal: bool) -> EpisodeStats {
        EpisodeStats {
            episode: i,
            steps,
            total_reward: 0.0,
            termination: if goal { Termination::Goal } else { Termination::StepLimit },
            wall_contacts: 0,
            path_length: 1.0,
            route: None,
            epsilon: 0.0,
        }
    }

    fn rule() -> ConvergenceRule {
        ConvergenceRule { window: 10, min_episodes: 30, patience: 2, success_tolerance: 0.05, steps_tolerance: 0.05 }
    }

    /// Index of the episode after which the monitor first says converged.
    fn stop_after(rule: ConvergenceRule, episodes: impl Iterator<Item = EpisodeStats>) -> Option<u64> {
        let mut monitor = ConvergenceMonitor::new(rule);
        episodes.enumerate().find(|(_, e)| monitor.observe(e)).map(|(i, _)| i as u64 + 1)
    }

    #[test]
    fn a_flat_curve_stops_after_patience_windows_and_min_episodes() {
        // Windows close at 10, 20, 30: flat at 20 and 30, min 30 reached.
        assert_eq!(stop_after(rule(), (0..100).map(|i| episode(i, 40, true))), Some(30));
        let late = ConvergenceRule { min_episodes: 55, ..rule() };
        assert_eq!(stop_after(late, (0..100).map(|i| episode(i, 40, true))), Some(55));
    }

    #[test]
    fn a_curve_that_still_improves_does_not_stop() {
        // Episode length falls by 10% per window: never flat.
        let improving = (0..100).map(|i| episode(i, (300.0 * 0.9f64.powi((i / 10) as i32)) as u32, true));
        assert_eq!(stop_after(rule(), improving), None);
        // Success rises by 20 points per window.
        let learning = (0..60).map(|i| episode(i, 40, (i % 10) < 2 * (i / 10)));
        assert_eq!(stop_after(rule(), learning), None);
    }

    #[test]
    fn one_jump_resets_the_patience() {
        // Flat, then a jump in window 3 (episodes 20..30), then flat again:
        // windows 4 and 5 are the two flat ones, so it stops at 50, not 30.
        let steps = |i: u64| if i < 20 { 40 } else { 80 };
        assert_eq!(stop_after(rule(), (0..100).map(|i| episode(i, steps(i), true))), Some(50));
    }

    #[test]
    fn bad_settings_name_the_field() {
        let e = ConvergenceRule { window: 0, ..rule() }.validate().unwrap_err();
        assert!(e.contains("window"), "{e}");
        let e = ConvergenceRule { steps_tolerance: f64::NAN, ..rule() }.validate().unwrap_err();
        assert!(e.contains("steps_tolerance"), "{e}");
    }
}
