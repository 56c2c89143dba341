//! Comparing learned behaviour with real behaviour: the Procrustes shape
//! distance of the reference study and the trajectory metrics pedestrian
//! researchers read.
//!
//! [`procrustes`](mod@procrustes) fits one 2-D point set onto another (translation, uniform
//! scaling, rotation) and gives scipy's standardised disparity; it also
//! treats feature-expectation vectors as curves, as the study does.
//! [`metrics`] resamples walked paths and measures them: shape, length,
//! speed, time to goal, wall clearance, Fréchet and DTW distances.
//! [`compare`] applies them to a set of learned paths against real traces
//! and to an IRL run's feature expectations. [`shape`] rates a set of paths
//! by their nearest reference in shape, [`speeds`] by their pooled speeds.

pub mod compare;
pub mod metrics;
pub mod procrustes;
pub mod shape;
pub mod speeds;

pub use procrustes::{curve_points, feature_curve_fit, procrustes, random_baseline, ProcrustesFit};

/// Errors of the analysis functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// Two point sets (or curves) to compare have different lengths.
    #[error("cannot compare point sets of different lengths ({left} and {right} points)")]
    LengthMismatch {
        /// Points in the first set.
        left: usize,
        /// Points in the second set.
        right: usize,
    },
    /// Too few points for the operation.
    #[error("{what} needs at least {needed} points, got {got}")]
    TooFewPoints {
        /// What was being computed.
        what: &'static str,
        /// Minimum number of points.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// More points than [`metrics::MAX_PATH_POINTS`] asked for.
    #[error("{what} allows at most {limit} points (its cost grows with their square), got {got}")]
    TooManyPoints {
        /// What was being computed.
        what: &'static str,
        /// The limit.
        limit: usize,
        /// Points asked for.
        got: usize,
    },
    /// All points of a shape coincide, so it cannot be scaled to unit size.
    #[error("the {which} point set has zero spread (all points coincide)")]
    ZeroSpread {
        /// "first" or "second".
        which: &'static str,
    },
    /// A NaN or infinite coordinate or value.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where it was found.
        what: &'static str,
    },
    /// A sample of values to compare is empty.
    #[error("{what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A setting of a measure is out of its range.
    #[error("{what} must be positive and finite, got {value}")]
    InvalidParameter {
        /// Which setting.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A setting of a measure lies below its least value.
    #[error("{what} must be finite and at least {least}, got {value}")]
    BelowLeast {
        /// Which setting.
        what: &'static str,
        /// The least value it takes.
        least: f64,
        /// The value given.
        value: f64,
    },
    /// The SVD did not converge (only possible for pathological input).
    #[error("the singular value decomposition did not converge")]
    Svd,
}
