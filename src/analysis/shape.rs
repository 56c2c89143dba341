//! How close a set of walked paths comes in shape to a set of reference
//! paths: the mean, over the paths, of the Procrustes disparity to the
//! nearest reference, each path resampled by arc length as
//! [`compare`](super::compare) does. The IRL loop uses it to rate an
//! iteration's rollouts against the held-out demonstrations.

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
    fn no_usable_reference_is_none() {
        let dot = vec![[0.0, 0.0]];
        assert_eq!(NearestShape::new([dot.as_slice()], 50), None);
        assert_eq!(NearestShape::new(std::iter::empty::<&[Point]>(), 50), None);
    }
}
