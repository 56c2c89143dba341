//! The one error type of the tabular toolkit.

/// Why a finite MDP, a feature map, demonstrations or a solver run were
/// rejected.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TabularError {
    /// The MDP description is inconsistent; the message names the field.
    #[error("invalid MDP: {0}")]
    InvalidMdp(String),
    /// A per-state vector (reward, start distribution, policy) has the wrong length.
    #[error("{what} has {got} entries, the MDP has {expected}")]
    Length {
        /// What was checked.
        what: &'static str,
        /// Entries the MDP needs.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A configuration value is out of range; the message names the field.
    #[error("invalid setting: {0}")]
    InvalidConfig(String),
    /// The feature map does not fit the MDP.
    #[error("invalid feature map: {0}")]
    InvalidFeatures(String),
    /// Demonstrations are empty or leave the MDP.
    #[error("invalid demonstrations: {0}")]
    InvalidDemos(String),
    /// An iterative solver stopped before reaching its tolerance.
    #[error("{what} did not converge within {iterations} iterations (last change {change:e})")]
    NotConverged {
        /// Which computation.
        what: &'static str,
        /// Iterations run.
        iterations: usize,
        /// Largest change in the last iteration.
        change: f64,
    },
    /// A linear system had no unique solution (e.g. a policy that never
    /// terminates under gamma = 1).
    #[error("{0}: the linear system is singular")]
    Singular(&'static str),
    /// A linear, quadratic or conic program failed (infeasible, unbounded
    /// or not solved).
    #[error("optimisation failed: {0}")]
    Optimisation(String),
    /// A value became NaN or infinite.
    #[error("{0} became non-finite")]
    NonFinite(&'static str),
}

/// Checks that `got` entries match the MDP's `expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), TabularError> {
    if expected == got {
        Ok(())
    } else {
        Err(TabularError::Length { what, expected, got })
    }
}
