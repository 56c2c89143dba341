//! Procrustes analysis of 2-D point sets, with the standardised disparity
//! of `scipy.spatial.procrustes`, and the reference study's use of it on
//! feature-expectation vectors drawn as curves.
//!
//! Both sets are centred and scaled to unit Frobenius norm; the second is
//! then rotated (and reflected, only when allowed) and uniformly scaled to
//! best fit the first, and the disparity is the sum of squared differences
//! of the standardised, transformed coordinates. It lies in [0, 1]: 0 for
//! the same shape, 1 when nothing of the second shape fits the first.

use nalgebra::{Matrix2, Vector2};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

use super::AnalysisError;

/// A Procrustes fit of point set `b` onto point set `a`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProcrustesFit {
    /// Sum of squared differences between `a_standardised` and `b_fitted`
    /// (scipy's `disparity`).
    pub disparity: f64,
    /// Rotation (or, with reflections allowed, orthogonal map) applied to
    /// the standardised `b`, row-major, acting on column vectors.
    pub rotation: [[f64; 2]; 2],
    /// True when the fit used a reflection (determinant -1).
    pub reflected: bool,
    /// Uniform scale applied to the rotated, standardised `b`.
    pub scale: f64,
    /// `a`, centred and scaled to unit Frobenius norm (scipy's `mtx1`).
    pub a_standardised: Vec<[f64; 2]>,
    /// `b`, standardised and fitted onto `a_standardised` (scipy's `mtx2`).
    pub b_fitted: Vec<[f64; 2]>,
    /// Centroid of `a`.
    pub a_centroid: [f64; 2],
    /// Frobenius norm of the centred `a`.
    pub a_norm: f64,
    /// Centroid of `b`.
    pub b_centroid: [f64; 2],
    /// Frobenius norm of the centred `b`.
    pub b_norm: f64,
}

impl ProcrustesFit {
    /// Maps a point of `b`'s original frame into `a`'s original frame with
    /// the fitted transformation (for drawing both shapes together).
    pub fn map_b(&self, p: [f64; 2]) -> [f64; 2] {
        let z = [(p[0] - self.b_centroid[0]) / self.b_norm, (p[1] - self.b_centroid[1]) / self.b_norm];
        let r = self.rotation;
        let fitted = [self.scale * (r[0][0] * z[0] + r[0][1] * z[1]), self.scale * (r[1][0] * z[0] + r[1][1] * z[1])];
        [self.a_centroid[0] + self.a_norm * fitted[0], self.a_centroid[1] + self.a_norm * fitted[1]]
    }
}

/// A point set centred and scaled to unit Frobenius norm.
struct Standardised {
    points: Vec<[f64; 2]>,
    centroid: [f64; 2],
    norm: f64,
}

/// Centres `points` and scales them to unit Frobenius norm.
fn standardise(points: &[[f64; 2]], which: &'static str) -> Result<Standardised, AnalysisError> {
    let n = points.len() as f64;
    let centroid = points.iter().fold([0.0, 0.0], |acc, p| [acc[0] + p[0] / n, acc[1] + p[1] / n]);
    let centred: Vec<[f64; 2]> = points.iter().map(|p| [p[0] - centroid[0], p[1] - centroid[1]]).collect();
    let norm = centred.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum::<f64>().sqrt();
    if norm == 0.0 {
        return Err(AnalysisError::ZeroSpread { which });
    }
    Ok(Standardised { points: centred.iter().map(|p| [p[0] / norm, p[1] / norm]).collect(), centroid, norm })
}

/// Fits `b` onto `a` by translation, uniform scaling and rotation (plus
/// reflection when `allow_reflection`), and returns the fit with scipy's
/// standardised disparity. With `allow_reflection = true` the result is
/// exactly `scipy.spatial.procrustes(a, b)` (scipy does not exclude
/// reflections); with `false` the best proper rotation is used, so a
/// mirrored shape keeps a positive disparity.
pub fn procrustes(a: &[[f64; 2]], b: &[[f64; 2]], allow_reflection: bool) -> Result<ProcrustesFit, AnalysisError> {
    if a.len() != b.len() {
        return Err(AnalysisError::LengthMismatch { left: a.len(), right: b.len() });
    }
    // Two points are the fewest with a defined shape (a segment).
    const MIN_POINTS: usize = 2;
    if a.len() < MIN_POINTS {
        return Err(AnalysisError::TooFewPoints { what: "Procrustes analysis", needed: MIN_POINTS, got: a.len() });
    }
    if a.iter().chain(b).flatten().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "the Procrustes point sets" });
    }
    let Standardised { points: sa, centroid: a_centroid, norm: a_norm } = standardise(a, "first")?;
    let Standardised { points: sb, centroid: b_centroid, norm: b_norm } = standardise(b, "second")?;

    // scipy's orthogonal_procrustes(A, B): SVD of (B^T A)^T = A^T B = U S V^T,
    // R = U V^T, scale = trace(S); b is then mapped row-wise by R^T, i.e.
    // as column vectors by R.
    let mut m = Matrix2::zeros();
    for (p, q) in sa.iter().zip(&sb) {
        m += Vector2::new(p[0], p[1]) * Vector2::new(q[0], q[1]).transpose();
    }
    let svd = m.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => return Err(AnalysisError::Svd),
    };
    let s = svd.singular_values;
    let mut signs = Vector2::new(1.0, 1.0);
    let mut reflected = (u * v_t).determinant() < 0.0;
    if reflected && !allow_reflection {
        // Flip the direction of the smaller singular value: the best proper
        // rotation (Kabsch / Umeyama).
        let smallest = if s[0] <= s[1] { 0 } else { 1 };
        signs[smallest] = -1.0;
        reflected = false;
    }
    let rotation = u * Matrix2::from_diagonal(&signs) * v_t;
    let scale = s.dot(&signs);

    let b_fitted: Vec<[f64; 2]> = sb
        .iter()
        .map(|q| {
            let r = rotation * Vector2::new(q[0], q[1]) * scale;
            [r[0], r[1]]
        })
        .collect();
    let disparity = sa.iter().zip(&b_fitted).map(|(p, q)| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sum();
    Ok(ProcrustesFit {
        disparity,
        rotation: [[rotation[(0, 0)], rotation[(0, 1)]], [rotation[(1, 0)], rotation[(1, 1)]]],
        reflected,
        scale,
        a_standardised: sa,
        b_fitted,
        a_centroid,
        a_norm,
        b_centroid,
        b_norm,
    })
}

/// A vector drawn as a curve, as in the reference study: point i is
/// (i, f_i).
pub fn curve_points(f: &[f64]) -> Vec<[f64; 2]> {
    f.iter().enumerate().map(|(i, &v)| [i as f64, v]).collect()
}

/// The study's comparison of feature expectations: `f_pi` drawn as a curve
/// fitted onto `f_demo` drawn as a curve; `disparity` is the study's P.
pub fn feature_curve_fit(f_demo: &[f64], f_pi: &[f64], allow_reflection: bool) -> Result<ProcrustesFit, AnalysisError> {
    procrustes(&curve_points(f_demo), &curve_points(f_pi), allow_reflection)
}

/// The study's reference value P_random: the mean P (no reflection) from
/// `f_demo` to `draws` random vectors of the same length whose values are
/// uniform in `f_demo`'s range [min, max], drawn from a generator seeded
/// with `seed`.
pub fn random_baseline(f_demo: &[f64], draws: usize, seed: u64) -> Result<f64, AnalysisError> {
    if draws == 0 {
        return Err(AnalysisError::Empty { what: "the set of random draws" });
    }
    if f_demo.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite { what: "f_demo" });
    }
    let lo = f_demo.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = f_demo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let target = curve_points(f_demo);
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut total = 0.0;
    let mut random = vec![0.0; f_demo.len()];
    for _ in 0..draws {
        for v in &mut random {
            // A constant f_demo has no range to draw from: the random
            // vector is that constant too.
            *v = if hi > lo { rng.random_range(lo..=hi) } else { lo };
        }
        total += procrustes(&target, &curve_points(&random), false)?.disparity;
    }
    Ok(total / draws as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE_ISH: [[f64; 2]; 4] = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 3.0]];

    fn transform(points: &[[f64; 2]], angle: f64, scale: f64, shift: [f64; 2]) -> Vec<[f64; 2]> {
        let (s, c) = angle.sin_cos();
        points
            .iter()
            .map(|p| [scale * (c * p[0] - s * p[1]) + shift[0], scale * (s * p[0] + c * p[1]) + shift[1]])
            .collect()
    }

    #[test]
    fn identical_shapes_have_zero_disparity() {
        let fit = procrustes(&SQUARE_ISH, &SQUARE_ISH, false).unwrap();
        assert!(fit.disparity.abs() < 1e-12, "{}", fit.disparity);
        assert!((fit.scale - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_rotated_scaled_translated_copy_has_zero_disparity() {
        let b = transform(&SQUARE_ISH, 1.1, 3.5, [-4.0, 7.0]);
        let fit = procrustes(&SQUARE_ISH, &b, false).unwrap();
        assert!(fit.disparity.abs() < 1e-12, "{}", fit.disparity);
        assert!(!fit.reflected);
        // The fitted map takes b back onto a in a's own frame.
        for (p, q) in SQUARE_ISH.iter().zip(&b) {
            let m = fit.map_b(*q);
            assert!((m[0] - p[0]).abs() < 1e-9 && (m[1] - p[1]).abs() < 1e-9, "{m:?} vs {p:?}");
        }
    }

    #[test]
    fn a_reflected_copy_fits_only_with_reflection_allowed() {
        let mirrored: Vec<[f64; 2]> = SQUARE_ISH.iter().map(|p| [-p[0], p[1]]).collect();
        let with = procrustes(&SQUARE_ISH, &mirrored, true).unwrap();
        assert!(with.disparity.abs() < 1e-12, "{}", with.disparity);
        assert!(with.reflected);
        let without = procrustes(&SQUARE_ISH, &mirrored, false).unwrap();
        assert!(without.disparity > 0.05, "{}", without.disparity);
        assert!(!without.reflected);
    }

    #[test]
    fn disparity_of_a_hand_computed_case() {
        // Three collinear points against a right angle.
        // a = (0,0),(1,0),(2,0) standardised: x = (-1,0,1)/sqrt2, y = 0.
        // b = (0,0),(1,0),(1,1): centred (-2/3,-1/3),(1/3,-1/3),(1/3,2/3),
        // norm^2 = 4/3. M = A^T B has one non-zero row (a's y is 0):
        // [(-1)(-2/3)+(1)(1/3), (-1)(-1/3)+(1)(2/3)] / (sqrt2 * sqrt(4/3))
        // = [1, 1] / sqrt(8/3); its singular value is sqrt2 / sqrt(8/3)
        // = sqrt(3)/2, so disparity = 1 - 3/4 = 1/4.
        let a = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        let b = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        for reflect in [false, true] {
            let fit = procrustes(&a, &b, reflect).unwrap();
            assert!((fit.disparity - 0.25).abs() < 1e-12, "{}", fit.disparity);
        }
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let two = [[0.0, 0.0], [1.0, 0.0]];
        assert_eq!(procrustes(&two, &SQUARE_ISH, true), Err(AnalysisError::LengthMismatch { left: 2, right: 4 }));
        assert!(matches!(procrustes(&two[..1], &two[..1], true), Err(AnalysisError::TooFewPoints { got: 1, .. })));
        assert_eq!(
            procrustes(&two, &[[1.0, 1.0], [1.0, 1.0]], true),
            Err(AnalysisError::ZeroSpread { which: "second" })
        );
        assert!(matches!(procrustes(&two, &[[f64::NAN, 0.0], [1.0, 1.0]], true), Err(AnalysisError::NonFinite { .. })));
    }

    #[test]
    fn feature_curves_of_a_scaled_vector_match_and_random_vectors_do_not() {
        let f_demo: Vec<f64> = (0..64).map(|i| (i as f64 * 0.3).sin().abs() + 0.1).collect();
        let f_pi: Vec<f64> = f_demo.iter().map(|v| v * 1.0001).collect();
        let p = feature_curve_fit(&f_demo, &f_pi, false).unwrap().disparity;
        let p_random = random_baseline(&f_demo, 200, 7).unwrap();
        assert!(p < 1e-6, "{p}");
        assert!(p_random > 100.0 * p && p_random < 1.0, "{p_random}");
        // Seeded: the same draws every time.
        assert_eq!(p_random, random_baseline(&f_demo, 200, 7).unwrap());
    }
}
