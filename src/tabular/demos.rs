//! Expert demonstrations: seeded trajectories from a policy, and their
//! empirical visitation counts and feature expectations.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::error::TabularError;
use super::features::FeatureMap;
use super::mdp::Mdp;
use super::policy::{sample_discrete, Policy};

/// One demonstration: `states[t]`, `actions[t]` taken there;
/// `states` has one more entry than `actions` (the state reached last).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Demo {
    /// Visited states.
    pub states: Vec<usize>,
    /// Actions taken (one per state but the last).
    pub actions: Vec<usize>,
}

/// How many demonstrations to draw and how long they may be.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DemoConfig {
    /// Number of demonstrations.
    pub count: usize,
    /// Actions per demonstration at most (a terminal state ends it earlier).
    pub max_steps: usize,
    /// Seed of the start and transition draws.
    pub seed: u64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        Self { count: 150, max_steps: 50, seed: 0 }
    }
}

/// Rolls out `policy` from the MDP's start distribution. The same seed
/// gives the same demonstrations.
pub fn generate(mdp: &Mdp, policy: &Policy, config: &DemoConfig) -> Result<Vec<Demo>, TabularError> {
    policy.check(mdp)?;
    if config.count == 0 {
        return Err(TabularError::InvalidConfig("demonstration count must be at least 1".into()));
    }
    let mut rng = Pcg64::seed_from_u64(config.seed);
    let mut demos = Vec::with_capacity(config.count);
    for _ in 0..config.count {
        let mut s = sample_discrete(mdp.start().iter().copied().enumerate(), &mut rng);
        let mut demo = Demo { states: vec![s], actions: Vec::new() };
        for _ in 0..config.max_steps {
            if mdp.is_terminal(s) {
                break;
            }
            let a = policy.sample(s, &mut rng);
            s = sample_discrete(mdp.outcomes(s, a).iter().map(|t| (t.next, t.prob)), &mut rng);
            demo.actions.push(a);
            demo.states.push(s);
        }
        demos.push(demo);
    }
    Ok(demos)
}

/// Checks that demonstrations are non-empty and stay inside the MDP.
pub fn check(mdp: &Mdp, demos: &[Demo]) -> Result<(), TabularError> {
    if demos.is_empty() {
        return Err(TabularError::InvalidDemos("there are none".into()));
    }
    for (i, d) in demos.iter().enumerate() {
        if d.states.len() != d.actions.len() + 1 {
            return Err(TabularError::InvalidDemos(format!(
                "demo {i} has {} states and {} actions (needs one more state)",
                d.states.len(),
                d.actions.len()
            )));
        }
        if let Some(&s) = d.states.iter().find(|&&s| s >= mdp.n_states()) {
            return Err(TabularError::InvalidDemos(format!(
                "demo {i} visits state {s}, the MDP has {}",
                mdp.n_states()
            )));
        }
        if let Some(&a) = d.actions.iter().find(|&&a| a >= mdp.n_actions()) {
            return Err(TabularError::InvalidDemos(format!(
                "demo {i} takes action {a}, the MDP has {}",
                mdp.n_actions()
            )));
        }
    }
    Ok(())
}

/// Mean (discounted) visit count per state: `1/N sum_i sum_t
/// discount^t 1[s_t = s]`, every state of a demonstration counted,
/// the last one included.
pub fn visitation(demos: &[Demo], n_states: usize, discount: f64) -> Vec<f64> {
    let mut counts = vec![0.0; n_states];
    for d in demos {
        let mut w = 1.0;
        for &s in &d.states {
            counts[s] += w;
            w *= discount;
        }
    }
    let n = demos.len().max(1) as f64;
    counts.iter_mut().for_each(|c| *c /= n);
    counts
}

/// Empirical start distribution of the demonstrations.
pub fn start_distribution(demos: &[Demo], n_states: usize) -> Vec<f64> {
    let mut p = vec![0.0; n_states];
    for d in demos {
        p[d.states[0]] += 1.0;
    }
    let n = demos.len().max(1) as f64;
    p.iter_mut().for_each(|x| *x /= n);
    p
}

/// Empirical feature expectations `1/N sum_i sum_t discount^t phi(s_t)`.
pub fn feature_expectations(demos: &[Demo], features: &FeatureMap, discount: f64) -> Result<Vec<f64>, TabularError> {
    features.expectation(&visitation(demos, features.n_states(), discount))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tabular::grid::{Cell, GridWorld, StartCells};
    use crate::tabular::solve::{value_iteration, SolverConfig};

    #[test]
    fn expert_demos_are_seeded_and_reach_the_goal() {
        let grid = GridWorld { start: StartCells::Cell(Cell { x: 0, y: 0 }), ..GridWorld::default() };
        let mdp = grid.mdp().unwrap();
        let expert = value_iteration(&mdp, &grid.reward(), &SolverConfig::default()).unwrap().policy;
        let config = DemoConfig { count: 20, max_steps: 100, seed: 3 };
        let a = generate(&mdp, &expert, &config).unwrap();
        assert_eq!(a, generate(&mdp, &expert, &config).unwrap());
        assert_ne!(a, generate(&mdp, &expert, &DemoConfig { seed: 4, ..config }).unwrap());
        check(&mdp, &a).unwrap();
        let goal = grid.state(Cell { x: 4, y: 4 });
        assert!(a.iter().all(|d| d.states[0] == 0 && *d.states.last().unwrap() == goal));
        // Every demo visits the goal exactly once, at its end.
        let counts = visitation(&a, mdp.n_states(), 1.0);
        assert!((counts[goal] - 1.0).abs() < 1e-12);
        assert_eq!(start_distribution(&a, mdp.n_states())[0], 1.0);
    }

    #[test]
    fn check_names_the_bad_demo() {
        let mdp = GridWorld::default().mdp().unwrap();
        let bad = vec![Demo { states: vec![0, 99], actions: vec![0] }];
        assert!(
            matches!(check(&mdp, &bad), Err(TabularError::InvalidDemos(m)) if m.contains("demo 0 visits state 99"))
        );
    }
}
