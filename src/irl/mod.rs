//! Maximum-causal-entropy inverse reinforcement learning with Soft
//! Q-learning over K-means RBF prototypes (the reference study's
//! Algorithms 1 and 2).
//!
//! [`config`] holds the settings (checked into [`IrlParams`]),
//! [`demonstrations`] the replayed demonstration states, [`prototypes`]
//! fits the prototypes to them, [`features`] turns them into reward
//! features and the linear reward, [`expectations`] estimates discounted
//! feature expectations, [`model`] holds what is fitted and learned,
//! [`solver`] is the forward problem's seam, [`step`] one pure iteration,
//! [`records`] what iterations measure, [`returns`] the learned reward's
//! return of each demonstrated walk against the policy's own walks, and
//! [`run`] the checkpointed driver with its files.

pub mod config;
pub mod demonstrations;
pub mod expectations;
pub mod features;
pub mod likelihood;
mod load;
pub mod model;
pub mod prototypes;
pub mod records;
pub mod returns;
pub mod run;
pub mod solver;
pub mod step;

pub use config::{EpisodeStart, HoldOut, IrlConfig, IrlParams, TieBreak};
pub use demonstrations::{Demonstration, Demonstrations};
pub use expectations::{estimate_policy, EpisodeWorld, FeatureExpectations, PolicyEstimate};
pub use features::{
    LinearReward, RewardFeatures, RewardWeights, SpeedBands, ACTION_FEATURES, DEFAULT_SIGMA_PER_SPACING,
};
pub use likelihood::{best_log_likelihood, calibrated_log_likelihood, log_likelihood, uniform_per_step, LogLikelihood};
pub(crate) use load::read_json_lines;
pub use model::{IrlModel, LearnedPolicy, LearnedReward, PolicySettings, POLICY_FILE, POLICY_Q_FILE};
pub use prototypes::{PrototypeConfig, Prototypes, StateNormaliser};
pub use records::{speed_agreement, BestIteration, IrlSummary, IterationRecord, PickRule};
pub use returns::{compare_returns, ReturnComparison, ReturnsConfig, WalkReturns};
pub use run::{run_irl, run_irl_locked, IrlFiles, IrlProgressOnDisk, IrlRunError, IterationObserver};
pub use solver::{ForwardSolution, ForwardSolver, SoftQSolver};
pub use step::IrlProblem;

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
    /// More cross-validation folds than demonstrations.
    #[error(
        "asked for {folds} folds but there are only {demonstrations} demonstrations; every fold holds out at \
         least one: use --folds {demonstrations} or fewer"
    )]
    TooManyFolds {
        /// Folds asked for.
        folds: usize,
        /// Demonstrations selected and replayed.
        demonstrations: usize,
    },
    /// K-means failed.
    #[error("K-means failed: {0}")]
    KMeans(String),
    /// Bad settings.
    #[error("invalid IRL settings: {0}")]
    Config(String),
}
