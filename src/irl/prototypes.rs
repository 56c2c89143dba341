//! Prototypes: K-means (linfa-clustering) centres of the normalised
//! demonstration states. They anchor the RBF reward features.

use linfa::prelude::*;
use linfa_clustering::KMeans;
use ndarray::Array2;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256Plus;
use serde::{Deserialize, Serialize};

use super::IrlError;
use crate::world::StateVector;

/// Per-feature affine normalisation `z = (x - mean) / scale`, fitted on the
/// demonstration states and stored with the model so that features are
/// computed the same way later.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateNormaliser {
    /// Mean of each feature.
    pub mean: Vec<f64>,
    /// Standard deviation of each feature (1 where it is zero).
    pub scale: Vec<f64>,
}

impl StateNormaliser {
    /// Fits mean and standard deviation per feature.
    pub fn fit(states: &[StateVector]) -> Self {
        let dims = states.first().map_or(0, StateVector::len);
        let n = states.len().max(1) as f64;
        let mut mean = vec![0.0; dims];
        for s in states {
            for (m, &x) in mean.iter_mut().zip(s.as_slice()) {
                *m += f64::from(x) / n;
            }
        }
        let mut var = vec![0.0; dims];
        for s in states {
            for ((v, &x), m) in var.iter_mut().zip(s.as_slice()).zip(&mean) {
                *v += (f64::from(x) - m).powi(2) / n;
            }
        }
        // A constant feature carries no information; scale 1 keeps it at 0.
        let scale = var.iter().map(|v| if *v > 0.0 { v.sqrt() } else { 1.0 }).collect();
        Self { mean, scale }
    }

    /// Writes the normalised state into `out` (length = dims).
    #[inline]
    pub fn normalise_into(&self, state: &StateVector, out: &mut [f64]) {
        for (((o, &x), m), s) in out.iter_mut().zip(state.as_slice()).zip(&self.mean).zip(&self.scale) {
            *o = (f64::from(x) - m) / s;
        }
    }

    /// Number of features.
    pub fn dims(&self) -> usize {
        self.mean.len()
    }

    /// This normalisation with the features `other` has past this one's
    /// appended (the states' own dimension, normalised by its own spread).
    pub fn extended_by(mut self, other: &Self) -> Self {
        let dims = self.dims();
        self.mean.extend(other.mean.iter().skip(dims));
        self.scale.extend(other.scale.iter().skip(dims));
        self
    }
}

/// K-means settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrototypeConfig {
    /// Number of prototypes (clusters).
    pub count: usize,
    /// K-means restarts; the best (lowest inertia) is kept.
    pub restarts: usize,
    /// Lloyd iterations per restart.
    pub max_iterations: u64,
    /// Convergence tolerance of the centroid movement.
    pub tolerance: f64,
    /// Seed of the K-means++ initialisation.
    pub seed: u64,
}

impl Default for PrototypeConfig {
    fn default() -> Self {
        Self { count: 128, restarts: 3, max_iterations: 300, tolerance: 1e-4, seed: 0 }
    }
}

/// Prototypes in normalised state space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prototypes {
    /// The normalisation applied before distances are taken.
    pub normaliser: StateNormaliser,
    /// Centres, one row of `dims` values each.
    pub centres: Vec<Vec<f64>>,
}

impl Prototypes {
    /// Fits `config.count` prototypes to the states. Fails when there are
    /// fewer distinct states than prototypes (K-means would leave clusters
    /// empty), and says how many there are.
    pub fn fit(states: &[StateVector], config: &PrototypeConfig) -> Result<Self, IrlError> {
        Self::fit_normalised(states, StateNormaliser::fit(states), config)
    }

    /// As [`Self::fit`], with the features normalised by `normaliser`
    /// rather than by the spread of `states` themselves.
    pub fn fit_normalised(
        states: &[StateVector],
        normaliser: StateNormaliser,
        config: &PrototypeConfig,
    ) -> Result<Self, IrlError> {
        Self::check_count(states, config.count)?;
        let dims = normaliser.dims();
        let mut data = Array2::<f64>::zeros((states.len(), dims));
        let mut row = vec![0.0; dims];
        for (i, s) in states.iter().enumerate() {
            normaliser.normalise_into(s, &mut row);
            for (d, v) in row.iter().enumerate() {
                data[[i, d]] = *v;
            }
        }
        let dataset = DatasetBase::from(data);
        let model = KMeans::params_with_rng(config.count, Xoshiro256Plus::seed_from_u64(config.seed))
            .n_runs(config.restarts.max(1))
            .max_n_iterations(config.max_iterations)
            .tolerance(config.tolerance)
            .fit(&dataset)
            .map_err(|e| IrlError::KMeans(e.to_string()))?;
        let centres = model.centroids().outer_iter().map(|c| c.to_vec()).collect();
        Ok(Self { normaliser, centres })
    }

    /// Checks that `count` prototypes can be fitted to `states` (at least
    /// one, and no more than there are distinct states), before any work.
    pub fn check_count(states: &[StateVector], count: usize) -> Result<(), IrlError> {
        if count == 0 {
            return Err(IrlError::Config("prototypes: count must be at least 1".into()));
        }
        let distinct = count_distinct(states);
        if count > distinct {
            return Err(IrlError::TooManyPrototypes { requested: count, distinct });
        }
        Ok(())
    }

    /// Number of prototypes.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Mean distance from each prototype to its nearest other prototype
    /// (normalised units); the default RBF width is derived from it.
    pub fn mean_nearest_distance(&self) -> f64 {
        if self.centres.len() < 2 {
            return 1.0;
        }
        let total: f64 = self
            .centres
            .iter()
            .enumerate()
            .map(|(i, a)| {
                self.centres
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, b)| squared_distance(a, b))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .sum();
        total / self.centres.len() as f64
    }
}

/// Squared Euclidean distance.
#[inline]
pub fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Number of distinct state vectors (bit-exact).
pub fn count_distinct(states: &[StateVector]) -> usize {
    let mut keys: Vec<Vec<u32>> = states.iter().map(|s| s.as_slice().iter().map(|v| v.to_bits()).collect()).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}
