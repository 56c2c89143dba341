//! A walker's destination: the point where they will enter the goal.
//!
//! Real walkers head for a place of their own in the goal, not for its
//! centre: in a corridor each keeps the lane that leads there. With a
//! [`DestinationModel`] a walker senses the goal line towards their own
//! destination, drawn at the start of a walk from where the demonstrated
//! walkers who passed nearest to the start went.

use serde::{Deserialize, Serialize};

use crate::geometry::Point;

/// Where demonstrated walkers were and where each of their walks entered
/// the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DestinationModel {
    /// Positions of the demonstrated states (metres).
    pub places: Vec<Point>,
    /// For each place, where its walk entered the goal.
    pub ends: Vec<Point>,
    /// How many of the nearest places a destination is drawn among
    /// (`irl.destination_neighbours`).
    pub neighbours: usize,
    /// How far past where its walk entered the goal each end lies, metres
    /// (`irl.destination_beyond`; absent in models saved before it).
    #[serde(default)]
    pub beyond: f64,
}

impl DestinationModel {
    /// Fits the model to `walks` (each walk's positions and its
    /// destination, `beyond` metres past where it entered the goal); `None`
    /// without a walk or with `neighbours` 0.
    pub fn fit(walks: &[(Vec<Point>, Point)], neighbours: usize, beyond: f64) -> Option<Self> {
        let (mut places, mut ends) = (Vec::new(), Vec::new());
        for (positions, end) in walks {
            for p in positions {
                places.push(*p);
                ends.push(*end);
            }
        }
        (!places.is_empty() && neighbours > 0).then_some(Self { places, ends, neighbours, beyond })
    }

    /// The destination of a walker starting at `position`: the end of the
    /// walk of one of the [`Self::neighbours`] nearest demonstrated places
    /// (ties by order), picked by `draw` (uniform in `[0, 1)`).
    pub fn draw(&self, position: Point, draw: f64) -> Point {
        let mut order: Vec<(f64, usize)> =
            self.places.iter().enumerate().map(|(i, p)| ((p[0] - position[0]).hypot(p[1] - position[1]), i)).collect();
        let k = self.neighbours.min(order.len());
        let by_distance = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if k < order.len() {
            order.select_nth_unstable_by(k, by_distance);
        }
        order[..k].sort_unstable_by(by_distance);
        let pick = ((draw * k as f64) as usize).min(k - 1);
        self.ends[order[pick].1]
    }

    /// Whether the model has places, one end each, and finite numbers (a
    /// model read from a file).
    pub fn is_valid(&self) -> bool {
        !self.places.is_empty()
            && self.places.len() == self.ends.len()
            && self.neighbours > 0
            && self.beyond.is_finite()
            && self.beyond >= 0.0
            && self.places.iter().chain(&self.ends).all(|p| p[0].is_finite() && p[1].is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_walker_goes_where_the_walkers_nearest_to_their_start_went() {
        let walks = vec![
            (vec![[0.0, 0.0], [1.0, 0.0]], [5.0, 0.0]),
            (vec![[0.0, 1.0], [1.0, 1.0]], [5.0, 1.0]),
            (vec![[0.0, 2.0], [1.0, 2.0]], [5.0, 2.0]),
        ];
        let one = DestinationModel::fit(&walks, 1, 0.0).unwrap();
        assert_eq!(one.draw([0.2, 1.9], 0.99), [5.0, 2.0]);
        assert_eq!(one.draw([0.9, 0.1], 0.0), [5.0, 0.0]);
        let three = DestinationModel::fit(&walks, 3, 0.0).unwrap();
        // The three nearest places of [0.5, 0.1]: two of the first walk, one of the second.
        let drawn: Vec<Point> = [0.0, 0.5, 0.9].iter().map(|&u| three.draw([0.5, 0.1], u)).collect();
        assert_eq!(drawn, vec![[5.0, 0.0], [5.0, 0.0], [5.0, 1.0]]);
        assert!(DestinationModel::fit(&walks, 0, 0.0).is_none());
        assert!(DestinationModel::fit(&[], 3, 0.0).is_none());
    }
}
