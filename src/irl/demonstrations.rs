//! The demonstrations IRL learns from, as states replayed in the simulator.

use crate::demos::replay::ReplaySet;
use crate::scenario::Scenario;
use crate::world::StateVector;

/// The demonstrations IRL learns from: the states each one went through
/// (as replayed in the simulator) and the scenario route it took.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstrations {
    /// States per demonstration, s_0 first.
    pub states: Vec<Vec<StateVector>>,
    /// Route taken by each demonstration (`None`: no route).
    pub routes: Vec<Option<String>>,
}

impl Demonstrations {
    /// The states of replayed demonstrations, each cut where it first
    /// enters the goal (a simulated episode ends there, so later states
    /// have no counterpart in the policy's feature expectations).
    pub fn from_replay(replay: &ReplaySet, scenario: &Scenario) -> Self {
        let mut demos = Self::default();
        for demo in &replay.demos {
            let states: Vec<StateVector> = (0..demo.len())
                .take_while(|&k| demo.agents.get(k).is_some_and(|a| !scenario.goal.contains(a.position)))
                .filter_map(|k| demo.state_vector(k))
                .collect();
            if !states.is_empty() {
                demos.states.push(states);
                demos.routes.push(demo.stats.route.clone());
            }
        }
        demos
    }

    /// The route most demonstrations take, if any takes one.
    pub fn main_route(&self) -> Option<String> {
        let mut counts: Vec<(String, usize)> = Vec::new();
        for r in self.routes.iter().flatten() {
            match counts.iter_mut().find(|(n, _)| n == r) {
                Some((_, c)) => *c += 1,
                None => counts.push((r.clone(), 1)),
            }
        }
        // Most frequent; the first seen wins ties, so the result is stable.
        let mut best: Option<(String, usize)> = None;
        for (name, count) in counts {
            if best.as_ref().is_none_or(|(_, c)| count > *c) {
                best = Some((name, count));
            }
        }
        best.map(|(n, _)| n)
    }
}
