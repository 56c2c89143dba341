//! How close a set of walked paths comes in shape to a set of reference
//! paths: the mean, over the paths, of the Procrustes disparity to the
//! nearest reference, each path resampled by arc length as
//! [`compare`](super::compare) does. The IRL loop uses it to rate an
//! iteration's rollouts against the held-out demonstrations.
//!
//! [`shape_energy_distance`] compares two sets of paths as distributions
//! of shapes: the nearest-reference disparity rates a set of identical
//! straight walks below the people's own spread, since each is near the
//! straightest person's, while the energy distance sees that the people
//! spread and the set does not.

use super::metrics::resample_by_arc_length;
use super::procrustes::procrustes;
use super::AnalysisError;
use crate::geometry::Point;

/// Reference paths, resampled once, to measure other paths against.
#[derive(Debug, Clone, PartialEq)]
pub struct NearestShape {
    references: Vec<Vec<Point>>,
    points: usize,
}

impl NearestShape {
    /// The references from `paths`, each resampled to `points` points by
    /// arc length. Paths that cannot be resampled (fewer than two points,
    /// no length) are left out; `None` when none is left.
    pub fn new<'a>(paths: impl IntoIterator<Item = &'a [Point]>, points: usize) -> Option<Self> {
        let references: Vec<Vec<Point>> =
            paths.into_iter().filter_map(|p| resample_by_arc_length(p, points).ok()).collect();
        (!references.is_empty()).then_some(Self { references, points })
    }

    /// Number of reference paths.
    pub fn len(&self) -> usize {
        self.references.len()
    }

    /// Whether there is no reference (never true for a built value).
    pub fn is_empty(&self) -> bool {
        self.references.is_empty()
    }

    /// The Procrustes disparity of `path` to its nearest reference (no
    /// reflections, as in [`compare`](super::compare)).
    pub fn nearest(&self, path: &[Point]) -> Result<f64, AnalysisError> {
        let resampled = resample_by_arc_length(path, self.points)?;
        let mut nearest = f64::INFINITY;
        for reference in &self.references {
            nearest = nearest.min(procrustes(reference, &resampled, false)?.disparity);
        }
        Ok(nearest)
    }

    /// The mean over `paths` of [`Self::nearest`]; paths that cannot be
    /// resampled are left out; `None` when none is left.
    pub fn mean_nearest<'a>(&self, paths: impl IntoIterator<Item = &'a [Point]>) -> Option<f64> {
        let distances: Vec<f64> = paths.into_iter().filter_map(|p| self.nearest(p).ok()).collect();
        (!distances.is_empty()).then(|| distances.iter().sum::<f64>() / distances.len() as f64)
    }
}

/// The energy distance between two sets of resampled paths as
/// distributions of shapes (Székely's E-statistic): `2 E d(a, b) - E d(a,
/// a') - E d(b, b')`, with `d` the Procrustes distance `sqrt(disparity)`
/// (no reflections) and each within-set mean over distinct pairs, so that
/// two sets drawn from one distribution of shapes are at 0 in
/// expectation (either sign by chance). A set narrower than the other, or
/// elsewhere in shape, is further. `None` when a set has fewer than two
/// paths; the paths must all have the same number of points.
pub fn shape_energy_distance(a: &[Vec<Point>], b: &[Vec<Point>]) -> Result<Option<f64>, AnalysisError> {
    if a.len() < 2 || b.len() < 2 {
        return Ok(None);
    }
    let distance = |p: &[Point], q: &[Point]| procrustes(p, q, false).map(|f| f.disparity.max(0.0).sqrt());
    let mut across = 0.0;
    for p in a {
        for q in b {
            across += distance(p, q)?;
        }
    }
    let within = |set: &[Vec<Point>]| -> Result<f64, AnalysisError> {
        let mut sum = 0.0;
        for (i, p) in set.iter().enumerate() {
            for q in &set[i + 1..] {
                sum += distance(p, q)?;
            }
        }
        let pairs = set.len() * (set.len() - 1) / 2;
        Ok(sum / pairs as f64)
    };
    Ok(Some(2.0 * across / (a.len() * b.len()) as f64 - within(a)? - within(b)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(from: Point, to: Point, n: usize) -> Vec<Point> {
        (0..n)
            .map(|k| {
                let t = k as f64 / (n - 1) as f64;
                [from[0] + t * (to[0] - from[0]), from[1] + t * (to[1] - from[1])]
            })
            .collect()
    }

    fn bent(n: usize) -> Vec<Point> {
        // Straight for 8 m, then 2 m down: a walk round a corner.
        let mut path = line([0.0, 0.0], [8.0, 0.0], n);
        path.extend(line([8.0, 0.0], [10.0, -2.0], n).into_iter().skip(1));
        path
    }

    #[test]
    fn a_path_is_measured_against_its_nearest_reference() {
        let straight = line([0.0, 0.0], [10.0, 0.0], 11);
        let corner = bent(9);
        let shapes = NearestShape::new([straight.as_slice(), corner.as_slice()], 50).unwrap();
        assert_eq!(shapes.len(), 2);
        // The same shapes elsewhere, turned and scaled, are at distance 0.
        let moved: Vec<Point> = straight.iter().map(|p| [3.0, 1.0 + 2.0 * p[0]]).collect();
        assert!(shapes.nearest(&moved).unwrap() < 1e-12);
        let corner_moved: Vec<Point> = corner.iter().map(|p| [p[0] + 5.0, p[1] + 1.0]).collect();
        assert!(shapes.nearest(&corner_moved).unwrap() < 1e-12);
        // A path that bends early is nearer the corner than the line, and
        // not at 0.
        let early: Vec<Point> = [line([0.0, 0.0], [5.0, 0.0], 6), line([5.0, 0.0], [10.0, -2.0], 6)].concat();
        let to_line = NearestShape::new([straight.as_slice()], 50).unwrap().nearest(&early).unwrap();
        let to_corner = NearestShape::new([corner.as_slice()], 50).unwrap().nearest(&early).unwrap();
        let nearest = shapes.nearest(&early).unwrap();
        assert!(nearest > 1e-4 && nearest == to_line.min(to_corner), "{nearest} {to_line} {to_corner}");
        // The mean over paths leaves out what cannot be resampled.
        let still = vec![[1.0, 1.0], [1.0, 1.0]];
        let mean = shapes.mean_nearest([moved.as_slice(), early.as_slice(), still.as_slice()]).unwrap();
        assert!((mean - nearest / 2.0).abs() < 1e-12, "{mean}");
        assert_eq!(shapes.mean_nearest([still.as_slice()]), None);
    }

    #[test]
    fn walkers_that_spread_like_the_people_are_nearer_in_shape_energy_than_one_straight_walk_repeated() {
        // People in a corridor: each drifts sideways by their own amount,
        // 41 amounts evenly over 1.2 m; walkers alike drift by the amounts
        // between theirs; one lane is 41 walks that do not drift.
        let drift = |dy: f64| [line([0.0, 0.0], [2.0, dy], 5), line([2.0, dy], [10.0, dy], 9)].concat();
        let resampled = |dy: f64| resample_by_arc_length(&drift(dy), 50).unwrap();
        let amount = |k: f64| -0.6 + 1.2 * k / 40.0;
        let people: Vec<Vec<Point>> = (0..41).map(|k| resampled(amount(f64::from(k)))).collect();
        let alike: Vec<Vec<Point>> = (0..40).map(|k| resampled(amount(f64::from(k) + 0.5))).collect();
        let one_lane: Vec<Vec<Point>> = (0..41).map(|_| resampled(0.0)).collect();
        let near = shape_energy_distance(&alike, &people).unwrap().unwrap();
        let far = shape_energy_distance(&one_lane, &people).unwrap().unwrap();
        assert!(near.abs() < 0.15 * far, "{near} against {far}");
        // ... though each walk of the one lane is as near to a person's as
        // can be.
        let nearest = NearestShape::new(people.iter().map(Vec::as_slice), 50).unwrap();
        assert!(nearest.nearest(&one_lane[0]).unwrap() < 1e-12);
        // A set against itself is below 0: its zeros on the diagonal count
        // across the sets, not within either.
        let same = shape_energy_distance(&people, &people).unwrap().unwrap();
        assert!(same < 0.0 && same > -0.15 * far, "{same}");
        assert_eq!(shape_energy_distance(&people[..1], &people).unwrap(), None);
    }

    #[test]
    fn no_usable_reference_is_none() {
        let dot = vec![[0.0, 0.0]];
        assert_eq!(NearestShape::new([dot.as_slice()], 50), None);
        assert_eq!(NearestShape::new(std::iter::empty::<&[Point]>(), 50), None);
    }
}
