//! Inverse RL on finite MDPs, where the exact answer is known: grid
//! worlds, exact planners (value and policy iteration, soft value
//! iteration), expert demonstrations, IRL algorithms behind one
//! [`IrlSolver`] trait, and the metrics that compare a recovered reward
//! with the truth. Independent of the continuous world.

pub mod apprenticeship;
pub mod birl;
pub mod demos;
pub mod error;
pub mod experiment;
pub mod features;
pub mod gradient;
pub mod grid;
pub mod irl;
pub mod learned_model;
pub mod lp_irl;
pub mod maxent;
pub mod mce;
pub mod mdp;
pub mod metrics;
pub mod optim;
pub mod policy;
pub mod report;
pub mod solve;
pub mod studies;

pub use apprenticeship::{Apprenticeship, ApprenticeshipConfig, ApprenticeshipMethod, ApprenticeshipResult};
pub use birl::{policy_walk, Birl, BirlConfig, BirlResult, RewardPrior};
pub use demos::{Demo, DemoConfig};
pub use error::TabularError;
pub use features::FeatureMap;
pub use gradient::GradientConfig;
pub use grid::{Cell, GridWorld, Move, SlipModel, StartCells};
pub use irl::{Curve, IrlProblem, IrlSolution, IrlSolver};
pub use learned_model::{learn_with_model, LearnedModelConfig, LearnedModelResult};
pub use lp_irl::{lp_irl, LpIrlConfig, LpIrlResult, SampledLpIrl, SampledLpIrlConfig};
pub use maxent::{MaxEnt, MaxEntConfig};
pub use mce::{MaxCausalEnt, MceConfig, MceHorizon};
pub use mdp::{Mdp, Transition};
pub use optim::{OptimConfig, OptimError, Program};
pub use policy::{Policy, QValues};
pub use solve::{SoftConfig, SolverConfig, TerminalSoftValue};
