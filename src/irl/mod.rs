//! Maximum-causal-entropy inverse reinforcement learning with Soft
//! Q-learning over K-means RBF prototypes (the reference study's
//! Algorithms 1 and 2).
//!
//! [`prototypes`] fits the prototypes to the demonstration states,
//! [`features`] turns them into reward features and the linear reward,
//! [`expectations`] estimates discounted feature expectations, and
//! [`run`] is the IRL loop with its checkpoints and outputs.

pub mod expectations;
pub mod features;
mod load;
pub mod prototypes;
pub mod run;

pub use expectations::{estimate_policy, FeatureExpectations, PolicyEstimate};
pub use features::{LinearReward, RbfFeatures, RewardWeights};
pub use prototypes::{PrototypeConfig, Prototypes, StateNormaliser};
pub use run::{run_irl, run_irl_locked, Demonstrations, IrlConfig, IrlModel, IrlRunError, IrlSummary, IterationRecord};

/// Errors of the IRL pipeline.
#[derive(Debug, thiserror::Error)]
pub enum IrlError {
    /// More prototypes requested than there are distinct states.
    #[error(
        "asked for {requested} prototypes but the demonstrations visit only {distinct} distinct states; \
         use --prototypes {distinct} or fewer, or add demonstrations"
    )]
    TooManyPrototypes {
        /// Prototypes asked for.
        requested: usize,
        /// Distinct demonstration states.
        distinct: usize,
    },
    /// No demonstration is left to learn from.
    #[error("no demonstrations (zero trajectories after selection and replay); check the scenario's [demo_selection] and the demonstrations file")]
    NoDemonstrations,
    /// K-means failed.
    #[error("K-means failed: {0}")]
    KMeans(String),
    /// Bad settings.
    #[error("invalid IRL settings: {0}")]
    Config(String),
}
