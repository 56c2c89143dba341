//! A finite Markov decision process without reward: states, actions,
//! sparse transitions, discount, terminal states and a start distribution.
//!
//! Rewards are kept apart (a `&[f64]` per state) because inverse RL works
//! on the MDP without its reward. A reward `R(s)` is paid for being in
//! `s`, on the step taken from it; a terminal state pays its reward once
//! and ends the episode, so it has no outgoing transitions.

use serde::{Deserialize, Serialize};

use super::error::{check_len, TabularError};

/// Tolerance on the sum of a probability distribution.
const PROBABILITY_SUM_TOLERANCE: f64 = 1e-9;

/// One possible outcome of taking an action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Next state.
    pub next: usize,
    /// Its probability.
    pub prob: f64,
}

/// A finite MDP. Build it with [`Mdp::new`] (which validates) or from a
/// [`super::GridWorld`]. In JSON it is `{transitions: [s][a][{next, prob}],
/// terminal, start, gamma}`, validated on reading like [`Mdp::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MdpSpec", into = "MdpSpec")]
pub struct Mdp {
    n_states: usize,
    n_actions: usize,
    /// Outcomes of `(s, a)` at index `s * n_actions + a`; empty for
    /// terminal states.
    transitions: Vec<Vec<Transition>>,
    gamma: f64,
    terminal: Vec<bool>,
    start: Vec<f64>,
}

impl Mdp {
    /// Validates and builds an MDP. `transitions[s][a]` lists the outcomes
    /// of action `a` in state `s` (must be empty for every action of a
    /// terminal state, otherwise sum to 1); `terminal[s]` marks states that
    /// end the episode; `start` is the start distribution; `gamma` lies in
    /// [0, 1] (1 only makes sense with terminal states).
    pub fn new(
        transitions: Vec<Vec<Vec<Transition>>>,
        terminal: Vec<bool>,
        start: Vec<f64>,
        gamma: f64,
    ) -> Result<Self, TabularError> {
        let n_states = transitions.len();
        if n_states == 0 {
            return Err(TabularError::InvalidMdp("no states".into()));
        }
        let n_actions = transitions[0].len();
        if n_actions == 0 {
            return Err(TabularError::InvalidMdp("no actions".into()));
        }
        check_len("terminal flags", n_states, terminal.len())?;
        check_len("start distribution", n_states, start.len())?;
        if !(0.0..=1.0).contains(&gamma) {
            return Err(TabularError::InvalidMdp(format!("gamma must lie in [0, 1], got {gamma}")));
        }
        let mut flat = Vec::with_capacity(n_states * n_actions);
        for (s, row) in transitions.into_iter().enumerate() {
            if row.len() != n_actions {
                return Err(TabularError::InvalidMdp(format!(
                    "state {s} has {} actions, state 0 has {n_actions}",
                    row.len()
                )));
            }
            for (a, outcomes) in row.into_iter().enumerate() {
                check_outcomes(s, a, &outcomes, n_states, terminal[s])?;
                flat.push(outcomes);
            }
        }
        check_distribution("start distribution", &start)?;
        Ok(Self { n_states, n_actions, transitions: flat, gamma, terminal, start })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions (the same in every state).
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Discount.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The same MDP with another discount.
    pub fn with_gamma(mut self, gamma: f64) -> Result<Self, TabularError> {
        if !(0.0..=1.0).contains(&gamma) {
            return Err(TabularError::InvalidMdp(format!("gamma must lie in [0, 1], got {gamma}")));
        }
        self.gamma = gamma;
        Ok(self)
    }

    /// The same MDP with another start distribution.
    pub fn with_start(mut self, start: Vec<f64>) -> Result<Self, TabularError> {
        check_len("start distribution", self.n_states, start.len())?;
        check_distribution("start distribution", &start)?;
        self.start = start;
        Ok(self)
    }

    /// Outcomes of action `a` in state `s` (empty at terminal states).
    pub fn outcomes(&self, s: usize, a: usize) -> &[Transition] {
        &self.transitions[s * self.n_actions + a]
    }

    /// True if the episode ends in `s`.
    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }

    /// Terminal flags per state.
    pub fn terminal(&self) -> &[bool] {
        &self.terminal
    }

    /// Start distribution.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// `sum_s' P(s'|s,a) v(s')`.
    pub fn expected(&self, s: usize, a: usize, v: &[f64]) -> f64 {
        self.outcomes(s, a).iter().map(|t| t.prob * v[t.next]).sum()
    }

    /// The dense transition tensor `P[s][a][s']`, for export to tools that
    /// want one (the peer cross-check's Python script).
    pub fn dense_transitions(&self) -> Vec<Vec<Vec<f64>>> {
        (0..self.n_states)
            .map(|s| {
                (0..self.n_actions)
                    .map(|a| {
                        let mut row = vec![0.0; self.n_states];
                        for t in self.outcomes(s, a) {
                            row[t.next] += t.prob;
                        }
                        row
                    })
                    .collect()
            })
            .collect()
    }

    /// Checks a per-state reward's length and finiteness.
    pub fn check_reward(&self, reward: &[f64]) -> Result<(), TabularError> {
        check_len("reward", self.n_states, reward.len())?;
        if reward.iter().any(|r| !r.is_finite()) {
            return Err(TabularError::NonFinite("reward"));
        }
        Ok(())
    }
}

/// The serialised form of an [`Mdp`]: the arguments of [`Mdp::new`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MdpSpec {
    transitions: Vec<Vec<Vec<Transition>>>,
    terminal: Vec<bool>,
    start: Vec<f64>,
    gamma: f64,
}

impl TryFrom<MdpSpec> for Mdp {
    type Error = TabularError;

    fn try_from(spec: MdpSpec) -> Result<Self, TabularError> {
        Mdp::new(spec.transitions, spec.terminal, spec.start, spec.gamma)
    }
}

impl From<Mdp> for MdpSpec {
    fn from(mdp: Mdp) -> Self {
        let transitions = mdp.transitions.chunks(mdp.n_actions).map(<[_]>::to_vec).collect();
        MdpSpec { transitions, terminal: mdp.terminal, start: mdp.start, gamma: mdp.gamma }
    }
}

fn check_outcomes(
    s: usize,
    a: usize,
    outcomes: &[Transition],
    n_states: usize,
    terminal: bool,
) -> Result<(), TabularError> {
    if terminal {
        if !outcomes.is_empty() {
            return Err(TabularError::InvalidMdp(format!(
                "terminal state {s} has outcomes for action {a}; terminal states end the episode"
            )));
        }
        return Ok(());
    }
    let mut sum = 0.0;
    for t in outcomes {
        if t.next >= n_states {
            return Err(TabularError::InvalidMdp(format!(
                "transition ({s}, {a}) leads to state {}, there are {n_states}",
                t.next
            )));
        }
        if !(t.prob.is_finite() && t.prob >= 0.0) {
            return Err(TabularError::InvalidMdp(format!("transition ({s}, {a}) has probability {}", t.prob)));
        }
        sum += t.prob;
    }
    if (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        return Err(TabularError::InvalidMdp(format!(
            "the outcomes of ({s}, {a}) sum to {sum}, not 1 (mark the state terminal to end episodes there)"
        )));
    }
    Ok(())
}

fn check_distribution(what: &str, p: &[f64]) -> Result<(), TabularError> {
    if p.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(TabularError::InvalidMdp(format!("{what} has a negative or non-finite entry")));
    }
    let sum: f64 = p.iter().sum();
    if (sum - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        return Err(TabularError::InvalidMdp(format!("{what} sums to {sum}, not 1")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(next: usize, prob: f64) -> Transition {
        Transition { next, prob }
    }

    #[test]
    fn rejects_rows_that_do_not_sum_to_one_and_outcomes_at_terminals() {
        let bad = Mdp::new(vec![vec![vec![t(0, 0.5)]]], vec![false], vec![1.0], 0.9);
        assert!(matches!(bad, Err(TabularError::InvalidMdp(m)) if m.contains("sum to 0.5")));
        let bad = Mdp::new(vec![vec![vec![t(0, 1.0)]]], vec![true], vec![1.0], 0.9);
        assert!(matches!(bad, Err(TabularError::InvalidMdp(m)) if m.contains("terminal state 0")));
        let bad = Mdp::new(vec![vec![vec![t(3, 1.0)]]], vec![false], vec![1.0], 0.9);
        assert!(matches!(bad, Err(TabularError::InvalidMdp(m)) if m.contains("leads to state 3")));
        let bad = Mdp::new(vec![vec![vec![t(0, 1.0)]]], vec![false], vec![0.5], 0.9);
        assert!(matches!(bad, Err(TabularError::InvalidMdp(m)) if m.contains("start distribution")));
        let bad = Mdp::new(vec![vec![vec![t(0, 1.0)]]], vec![false], vec![1.0], 1.5);
        assert!(matches!(bad, Err(TabularError::InvalidMdp(m)) if m.contains("gamma")));
    }

    #[test]
    fn json_round_trips_and_is_validated_on_reading() {
        let mdp = Mdp::new(vec![vec![vec![t(1, 1.0)]], vec![vec![]]], vec![false, true], vec![1.0, 0.0], 0.5).unwrap();
        let json = serde_json::to_string(&mdp).unwrap();
        assert_eq!(serde_json::from_str::<Mdp>(&json).unwrap(), mdp);
        let bad = json.replace("\"prob\":1.0", "\"prob\":0.5");
        let err = serde_json::from_str::<Mdp>(&bad).unwrap_err().to_string();
        assert!(err.contains("sum to 0.5"), "{err}");
    }

    #[test]
    fn dense_tensor_matches_sparse_outcomes() {
        let mdp = Mdp::new(
            vec![vec![vec![t(0, 0.25), t(1, 0.75)], vec![t(1, 1.0)]], vec![vec![], vec![]]],
            vec![false, true],
            vec![1.0, 0.0],
            0.9,
        )
        .unwrap();
        let dense = mdp.dense_transitions();
        assert_eq!(dense[0][0], vec![0.25, 0.75]);
        assert_eq!(dense[1][1], vec![0.0, 0.0]);
        assert!((mdp.expected(0, 0, &[4.0, 8.0]) - 7.0).abs() < 1e-12);
    }
}
