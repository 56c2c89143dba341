//! A preference walkers keep through a walk (a pace, a wall clearance),
//! drawn for a simulated walker from what the demonstrations showed: a
//! least-squares line of the preference on the value the walk enters with,
//! plus the residual of a demonstrated walk drawn at random.

use serde::{Deserialize, Serialize};

/// How many standard errors the line's slope must lie from 0 to be kept
/// (about the 95% two-sided level): a slope that noise could give, as from
/// walks that all start at rest, would spread preferences by noise in entry
/// values.
pub const SLOPE_T_MIN: f64 = 2.0;

/// The share of a walker's difference from the reference they sense when
/// they sense all of it (`irl.pace_share`, `irl.lane_share`).
pub const FULL_SHARE: f64 = 1.0;

/// Serde default of a share: [`FULL_SHARE`].
pub(super) fn full_share() -> f64 {
    FULL_SHARE
}

/// Whether a share is [`FULL_SHARE`] (left out of files).
pub(super) fn is_full_share(share: &f64) -> bool {
    *share == FULL_SHARE
}

/// Whether `share` is a share in `(0, 1]`.
pub fn is_share(share: f64) -> bool {
    share > 0.0 && share <= 1.0
}

/// One demonstrated walk: the value it enters with and the preference it
/// keeps (both positive for a preference that scales what is sensed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkPreference {
    /// The value at the walk's first state.
    pub entry: f64,
    /// The value the walker keeps: the median over the walk.
    pub preferred: f64,
}

/// A least-squares line of preference on entry value and the demonstrated
/// walks' residuals about it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreferenceLine {
    /// The mean demonstrated preference: a walker keeping their own
    /// preference senses this value.
    pub reference: f64,
    /// Preference at entry value 0.
    pub intercept: f64,
    /// Preference gained per unit of entry value.
    pub slope: f64,
    /// Each demonstrated walk's preference minus the line's.
    pub residuals: Vec<f64>,
    /// Lowest and highest demonstrated preference; drawn ones stay in it.
    pub range: [f64; 2],
    /// Lowest and highest demonstrated entry value: the line is not
    /// extended past them.
    pub entry_range: [f64; 2],
}

impl PreferenceLine {
    /// Fits the line to the walks with a finite positive preference and a
    /// finite entry value; `None` with fewer than two (no spread to learn).
    pub fn fit(walks: &[WalkPreference]) -> Option<Self> {
        let walks: Vec<WalkPreference> = walks
            .iter()
            .copied()
            .filter(|w| w.preferred.is_finite() && w.preferred > 0.0 && w.entry.is_finite())
            .collect();
        if walks.len() < 2 {
            return None;
        }
        let n = walks.len() as f64;
        let mean_entry = walks.iter().map(|w| w.entry).sum::<f64>() / n;
        let reference = walks.iter().map(|w| w.preferred).sum::<f64>() / n;
        let covariance: f64 = walks.iter().map(|w| (w.entry - mean_entry) * (w.preferred - reference)).sum();
        let entry_variance: f64 = walks.iter().map(|w| (w.entry - mean_entry).powi(2)).sum();
        let preferred_variance: f64 = walks.iter().map(|w| (w.preferred - reference).powi(2)).sum();
        // The slope's t statistic from the correlation r:
        // t = r sqrt((n - 2) / (1 - r^2)); flat unless it is significant.
        let r2 = if entry_variance > 0.0 && preferred_variance > 0.0 {
            covariance * covariance / (entry_variance * preferred_variance)
        } else {
            0.0
        };
        // Two walks always lie on a line: no degree of freedom to test it.
        let t2 = match n {
            n if n <= 2.0 => 0.0,
            n if r2 < 1.0 => r2 * (n - 2.0) / (1.0 - r2),
            _ => f64::INFINITY,
        };
        let slope = if r2 > 0.0 && t2 >= SLOPE_T_MIN * SLOPE_T_MIN { covariance / entry_variance } else { 0.0 };
        let intercept = reference - slope * mean_entry;
        let residuals = walks.iter().map(|w| w.preferred - (intercept + slope * w.entry)).collect();
        let span = |value: fn(&WalkPreference) -> f64| {
            walks.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], w| [lo.min(value(w)), hi.max(value(w))])
        };
        Some(Self {
            reference,
            intercept,
            slope,
            residuals,
            range: span(|w| w.preferred),
            entry_range: span(|w| w.entry),
        })
    }

    /// The preference of a walker entering with `entry`: the line (at the
    /// nearest demonstrated entry value) plus the residual picked by `draw`
    /// (uniform in `[0, 1)`), kept within the demonstrated preferences.
    pub fn draw(&self, entry: f64, draw: f64) -> f64 {
        let residual = match self.residuals.len() {
            0 => 0.0,
            n => self.residuals[((draw * n as f64) as usize).min(n - 1)],
        };
        let entry = entry.clamp(self.entry_range[0], self.entry_range[1]);
        (self.intercept + self.slope * entry + residual).clamp(self.range[0], self.range[1])
    }

    /// The preference a walker keeping `preferred` senses: moved towards
    /// the reference by `share` (see [`FULL_SHARE`]).
    pub fn sensed(&self, preferred: f64, share: f64) -> f64 {
        // The full share returns `preferred` itself: `reference + 1 *
        // (preferred - reference)` can differ in the last bit, and runs with
        // it stay as they were before the share existed.
        if share == FULL_SHARE {
            preferred
        } else {
            self.reference + share * (preferred - self.reference)
        }
    }

    /// Whether every number is finite and the preferences positive (a line
    /// read from a file).
    pub fn is_valid(&self) -> bool {
        let finite = [
            self.reference,
            self.intercept,
            self.slope,
            self.range[0],
            self.range[1],
            self.entry_range[0],
            self.entry_range[1],
        ]
        .iter()
        .chain(&self.residuals)
        .all(|v| v.is_finite());
        finite
            && self.reference > 0.0
            && self.range[0] > 0.0
            && self.range[0] <= self.range[1]
            && self.entry_range[0] <= self.entry_range[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(entry: f64, preferred: f64) -> WalkPreference {
        WalkPreference { entry, preferred }
    }

    #[test]
    fn a_preference_follows_the_entry_value_and_spreads_by_the_residuals() {
        let walks = [walk(1.0, 1.1), walk(1.2, 1.3), walk(1.4, 1.5), walk(1.6, 1.7)];
        let line = PreferenceLine::fit(&walks).unwrap();
        assert!((line.reference - 1.4).abs() < 1e-12);
        assert!((line.slope - 1.0).abs() < 1e-12 && (line.intercept - 0.1).abs() < 1e-12);
        assert!(line.residuals.iter().all(|r| r.abs() < 1e-12));
        assert!((line.draw(1.2, 0.5) - 1.3).abs() < 1e-12);
        // The line stops at the demonstrated entry values.
        assert!((line.draw(3.0, 0.5) - 1.7).abs() < 1e-12);
        assert!((line.draw(0.0, 0.5) - 1.1).abs() < 1e-12);
    }

    #[test]
    fn walks_entering_alike_draw_the_demonstrated_preferences() {
        let walks = [walk(0.0, 1.0), walk(0.0, 1.2), walk(0.0, 1.6)];
        let line = PreferenceLine::fit(&walks).unwrap();
        assert_eq!(line.slope, 0.0);
        let drawn: Vec<f64> = [0.1, 0.5, 0.9].iter().map(|&u| line.draw(0.0, u)).collect();
        for (d, want) in drawn.iter().zip([1.0, 1.2, 1.6]) {
            assert!((d - want).abs() < 1e-12, "{drawn:?}");
        }
    }

    #[test]
    fn a_slope_noise_could_give_is_left_flat() {
        // Preferences unrelated to entry values that hardly differ: r =
        // 0.26 on 4 walks, t = 0.38.
        let walks = [walk(0.10, 1.0), walk(0.11, 1.6), walk(0.12, 1.0), walk(0.13, 1.4)];
        let line = PreferenceLine::fit(&walks).unwrap();
        assert_eq!(line.slope, 0.0);
        assert!((line.intercept - line.reference).abs() < 1e-12);
        // A strong relation on as few walks is kept.
        let walks = [walk(1.0, 1.11), walk(1.2, 1.29), walk(1.4, 1.52), walk(1.6, 1.69)];
        assert!(PreferenceLine::fit(&walks).unwrap().slope > 0.9);
    }

    #[test]
    fn too_few_walks_fit_no_line() {
        assert!(PreferenceLine::fit(&[]).is_none());
        assert!(PreferenceLine::fit(&[walk(1.0, 1.2), walk(1.0, 0.0)]).is_none());
        let two = PreferenceLine::fit(&[walk(1.0, 1.2), walk(1.1, 1.3)]).unwrap();
        assert!(two.is_valid());
        assert_eq!(two.slope, 0.0, "two walks test no line");
        let mut bad = two.clone();
        bad.range = [0.0, 1.0];
        assert!(!bad.is_valid());
    }
}
