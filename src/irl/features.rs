//! Reward features and the linear reward on them: Gaussian RBFs
//! `phi_i(s) = exp(-||z(s) - p_i||^2 / sigma^2)` on the prototypes `p_i`
//! of the normalised state `z(s)`, and `R_theta(s) = theta . phi(s)`.

use serde::{Deserialize, Serialize};

use super::prototypes::Prototypes;
use crate::learners::StateReward;
use crate::world::state::{StateVector, MAX_STATE_LEN};

/// Default RBF width as a multiple of the mean nearest-prototype distance.
///
/// Measured on the default maze (fast protocol, seed 0; share of 200
/// rollouts that take the corridor to the goal in the best iteration):
///
/// | prototypes | spacing | sigma: share |
/// |---|---|---|
/// | 64 | 0.89 | 1.0: 19%, 1.34: 100%, 1.78: 100% |
/// | 128 | 0.68 | 0.68: 12%, 1.0: 100%, 1.5: 100% (longer paths), 2.0: 0% reach the goal (the agent stays in the corridor), 3.0: 6% |
/// | 256 | 0.46 | 0.70: 16%, 0.93: 100%, 1.0: 100% |
///
/// Too narrow, the reward is invisible from outside the demonstrated
/// states and the soft policy never finds them; too wide, it no longer
/// tells the route from its surroundings. Twice the spacing sits inside
/// the working window for all three sizes.
pub const DEFAULT_SIGMA_PER_SPACING: f64 = 2.0;

/// RBF features on fixed prototypes. Deserialising rebuilds the cached
/// prototype layout, so a read model computes the same rewards as the one
/// written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RbfFeaturesFile")]
pub struct RbfFeatures {
    /// Prototypes and the state normalisation.
    pub prototypes: Prototypes,
    /// RBF width sigma (normalised units).
    pub sigma: f64,
    /// Append a constant feature 1 after the RBFs. Its weight is a reward
    /// per step that IRL tunes like any other: f_demo and f_pi differ in it
    /// exactly by how much longer (discounted) the policy's episodes are
    /// than the demonstrations', which RBFs alone cannot express (they
    /// vanish far from every prototype, so states no demonstration visits
    /// would otherwise keep reward 0 whatever the gradient says).
    #[serde(default)]
    pub bias: bool,
    #[serde(skip)]
    flat: Vec<f64>,
}

/// The stored fields of [`RbfFeatures`], from which the cache is rebuilt.
#[derive(Deserialize)]
struct RbfFeaturesFile {
    prototypes: Prototypes,
    sigma: f64,
    #[serde(default)]
    bias: bool,
}

impl From<RbfFeaturesFile> for RbfFeatures {
    fn from(file: RbfFeaturesFile) -> Self {
        Self::new(file.prototypes, Some(file.sigma), file.bias)
    }
}

impl RbfFeatures {
    /// Features with width `sigma`, or the default derived from the
    /// prototype spacing when `None`.
    pub fn new(prototypes: Prototypes, sigma: Option<f64>, bias: bool) -> Self {
        let sigma = sigma.unwrap_or_else(|| DEFAULT_SIGMA_PER_SPACING * prototypes.mean_nearest_distance());
        let flat = prototypes.centres.iter().flatten().copied().collect();
        Self { prototypes, sigma, bias, flat }
    }

    /// Number of features (prototypes, plus one with the bias feature).
    pub fn len(&self) -> usize {
        self.prototypes.len() + usize::from(self.bias)
    }

    /// True without prototypes.
    pub fn is_empty(&self) -> bool {
        self.prototypes.is_empty()
    }

    /// Calls `f(i, phi_i(s))` for every feature, in order.
    #[inline]
    pub fn visit(&self, state: &StateVector, mut f: impl FnMut(usize, f64)) {
        let dims = self.prototypes.normaliser.dims();
        let mut z = [0.0f64; MAX_STATE_LEN];
        self.prototypes.normaliser.normalise_into(state, &mut z[..dims]);
        let inv = 1.0 / (self.sigma * self.sigma);
        for (i, centre) in self.flat.chunks_exact(dims.max(1)).enumerate() {
            let d2: f64 = centre.iter().zip(&z[..dims]).map(|(c, x)| (c - x) * (c - x)).sum();
            f(i, (-d2 * inv).exp());
        }
        if self.bias {
            f(self.prototypes.len(), 1.0);
        }
    }

    /// phi(s) into `out` (length = number of features).
    #[inline]
    pub fn phi_into(&self, state: &StateVector, out: &mut [f64]) {
        self.visit(state, |i, phi| out[i] = phi);
    }

    /// phi(s) as a new vector.
    pub fn phi(&self, state: &StateVector) -> Vec<f64> {
        let mut out = vec![0.0; self.len()];
        self.phi_into(state, &mut out);
        out
    }
}

/// The reward weights theta.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights(pub Vec<f64>);

impl RewardWeights {
    /// All-zero weights for `n` features.
    pub fn zeros(n: usize) -> Self {
        Self(vec![0.0; n])
    }

    /// True when every weight is finite.
    pub fn all_finite(&self) -> bool {
        self.0.iter().all(|w| w.is_finite())
    }
}

/// `R_theta(s) = theta . phi(s)`.
#[derive(Debug, Clone)]
pub struct LinearReward<'a> {
    /// Features.
    pub features: &'a RbfFeatures,
    /// Weights.
    pub weights: &'a RewardWeights,
}

impl StateReward for LinearReward<'_> {
    fn reward(&self, state: &StateVector) -> f64 {
        let mut total = 0.0;
        self.features.visit(state, |i, phi| total += self.weights.0[i] * phi);
        total
    }
}
