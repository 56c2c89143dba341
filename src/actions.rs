//! The 81 actions: 9 speed changes crossed with 9 heading changes.
//!
//! Speed changes are fractions of the maximum speed; heading changes turn
//! left (positive) or right (negative) of the current heading. Index
//! `speed_index * 9 + heading_index` numbers them 0..81.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// Number of speed changes.
pub const SPEED_CHANGES: usize = 9;
/// Number of heading changes.
pub const HEADING_CHANGES: usize = 9;
/// Number of actions.
pub const NUM_ACTIONS: usize = SPEED_CHANGES * HEADING_CHANGES;

/// Speed changes as fractions of the maximum speed.
pub const SPEED_FRACTIONS: [f64; SPEED_CHANGES] =
    [-1.0 / 2.0, -1.0 / 4.0, -1.0 / 8.0, -1.0 / 16.0, 0.0, 1.0 / 16.0, 1.0 / 8.0, 1.0 / 4.0, 1.0 / 2.0];

/// Heading changes, radians (positive turns left, counter-clockwise).
pub const HEADING_DELTAS: [f64; HEADING_CHANGES] =
    [-PI / 4.0, -PI / 8.0, -PI / 16.0, -PI / 32.0, 0.0, PI / 32.0, PI / 16.0, PI / 8.0, PI / 4.0];

/// One of the 81 actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Action(u8);

/// An action index outside 0..81.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("action index {0} is out of range 0..{NUM_ACTIONS}")]
pub struct InvalidAction(pub usize);

impl Action {
    /// The action that keeps speed and heading.
    pub const KEEP: Action = Action((SPEED_CHANGES / 2 * HEADING_CHANGES + HEADING_CHANGES / 2) as u8);

    /// The action with index `index`.
    pub fn from_index(index: usize) -> Result<Self, InvalidAction> {
        if index < NUM_ACTIONS {
            Ok(Action(index as u8))
        } else {
            Err(InvalidAction(index))
        }
    }

    /// The action combining a speed change and a heading change by index.
    pub fn from_parts(speed_index: usize, heading_index: usize) -> Result<Self, InvalidAction> {
        if speed_index < SPEED_CHANGES && heading_index < HEADING_CHANGES {
            Ok(Action((speed_index * HEADING_CHANGES + heading_index) as u8))
        } else {
            Err(InvalidAction(speed_index * HEADING_CHANGES + heading_index))
        }
    }

    /// Every action, in index order.
    pub fn all() -> impl Iterator<Item = Action> {
        (0..NUM_ACTIONS as u8).map(Action)
    }

    /// Index in 0..81.
    pub fn index(self) -> usize {
        usize::from(self.0)
    }

    /// Index of the speed change in 0..9.
    pub fn speed_index(self) -> usize {
        self.index() / HEADING_CHANGES
    }

    /// Index of the heading change in 0..9.
    pub fn heading_index(self) -> usize {
        self.index() % HEADING_CHANGES
    }

    /// Speed change as a fraction of the maximum speed.
    pub fn speed_fraction(self) -> f64 {
        SPEED_FRACTIONS[self.speed_index()]
    }

    /// Heading change, radians.
    pub fn heading_delta(self) -> f64 {
        HEADING_DELTAS[self.heading_index()]
    }

    /// Applies the action to a (speed, heading) pair: the speed is clamped
    /// to [0, max_speed] and the heading wrapped to (-pi, pi].
    pub fn apply(self, speed: f64, heading: f64, max_speed: f64) -> (f64, f64) {
        let new_speed = (speed + self.speed_fraction() * max_speed).clamp(0.0, max_speed);
        (new_speed, wrap_angle(heading + self.heading_delta()))
    }

    /// The action whose speed and heading changes are nearest to the given
    /// ones (speed change in m/s, heading change in radians), with the
    /// residuals (speed change error in units of max_speed, heading error
    /// in radians). Used to explain observed motion by an action.
    pub fn nearest(speed_change: f64, heading_change: f64, max_speed: f64) -> (Action, [f64; 2]) {
        let fraction = speed_change / max_speed;
        let turn = wrap_angle(heading_change);
        let (si, sres) = nearest_in(&SPEED_FRACTIONS, fraction);
        let (hi, hres) = nearest_in(&HEADING_DELTAS, turn);
        (Action((si * HEADING_CHANGES + hi) as u8), [sres, hres])
    }
}

fn nearest_in(values: &[f64], x: f64) -> (usize, f64) {
    values.iter().enumerate().map(|(i, v)| (i, x - v)).min_by(|a, b| a.1.abs().total_cmp(&b.1.abs())).unwrap_or((0, x))
}

impl TryFrom<u8> for Action {
    type Error = InvalidAction;
    fn try_from(value: u8) -> Result<Self, Self::Error> {
        Action::from_index(usize::from(value))
    }
}

impl From<Action> for u8 {
    fn from(a: Action) -> u8 {
        a.0
    }
}

impl std::fmt::Display for Action {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "#{} (speed {:+.4} v_max, turn {:+.1} deg)",
            self.0,
            self.speed_fraction(),
            self.heading_delta().to_degrees()
        )
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(angle: f64) -> f64 {
    let mut a = angle.rem_euclid(2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_cover_the_grid_once() {
        let all: Vec<_> = Action::all().collect();
        assert_eq!(all.len(), 81);
        for a in &all {
            assert_eq!(Action::from_parts(a.speed_index(), a.heading_index()).unwrap(), *a);
        }
        assert!(Action::from_index(81).is_err());
        assert_eq!(Action::KEEP.speed_fraction(), 0.0);
        assert_eq!(Action::KEEP.heading_delta(), 0.0);
    }

    #[test]
    fn speed_is_clamped_to_the_limits() {
        let faster = Action::from_parts(8, 4).unwrap();
        let slower = Action::from_parts(0, 4).unwrap();
        assert_eq!(faster.apply(1.5, 0.0, 1.8).0, 1.8);
        assert_eq!(slower.apply(0.3, 0.0, 1.8).0, 0.0);
        assert!((faster.apply(0.0, 0.0, 1.8).0 - 0.9).abs() < 1e-12);
    }

    #[test]
    fn heading_wraps_into_half_open_interval() {
        let left = Action::from_parts(4, 8).unwrap();
        let (_, h) = left.apply(1.0, PI - 0.1, 1.8);
        assert!(h > -PI && h <= PI);
        assert!((h - (PI - 0.1 + PI / 4.0 - 2.0 * PI)).abs() < 1e-12);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn nearest_action_recovers_exact_changes() {
        for a in Action::all() {
            let (b, res) = Action::nearest(a.speed_fraction() * 1.8, a.heading_delta(), 1.8);
            assert_eq!(a, b);
            assert!(res[0].abs() < 1e-12 && res[1].abs() < 1e-12);
        }
    }
}
