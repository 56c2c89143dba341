//! The demonstrations IRL learns from, as states replayed in the simulator.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::actions::Action;
use crate::demos::replay::ReplaySet;
use crate::scenario::Scenario;
use crate::seeds::mix64;
use crate::world::{AgentState, StateVector};

/// Salt of the held-out split's seed stream.
const HOLDOUT_STREAM: u64 = 0x0401_d0a7;

/// The demonstrations IRL learns from: the states each one went through
/// (as replayed in the simulator), the action that explains each step, and
/// the scenario route it took.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstrations {
    /// States per demonstration, s_0 first.
    pub states: Vec<Vec<StateVector>>,
    /// The nearest of the 81 actions explaining each step from a state to
    /// the next (`actions[d][k]` was taken in `states[d][k]`; a demonstration
    /// may have one action fewer than states, or none when not known).
    pub actions: Vec<Vec<Action>>,
    /// Route taken by each demonstration (`None`: no route).
    pub routes: Vec<Option<String>>,
    /// Whether each demonstration reaches the goal (its last action steps
    /// into it).
    pub reached_goal: Vec<bool>,
    /// Path length of each demonstration up to where it enters the goal,
    /// metres (empty when not known).
    pub path_lengths: Vec<f64>,
    /// Where each demonstration starts in the simulator: position, speed
    /// and heading of its first state (empty when not known). IRL's
    /// episodes start from these (see
    /// [`StartDistribution`](crate::world::spec::StartDistribution)).
    pub starts: Vec<AgentState>,
}

impl Demonstrations {
    /// The states of replayed demonstrations, each cut where it first
    /// enters the goal (a simulated episode ends there, so later states
    /// have no counterpart in the policy's feature expectations).
    pub fn from_replay(replay: &ReplaySet, scenario: &Scenario) -> Self {
        let mut demos = Self::default();
        for demo in &replay.demos {
            // The first step in the goal (or past the recorded agents).
            let end = (0..demo.len())
                .find(|&k| demo.agents.get(k).is_none_or(|a| scenario.goal.contains(a.position)))
                .unwrap_or(demo.len());
            let reached = demo.agents.get(end).is_some_and(|a| scenario.goal.contains(a.position));
            let states: Vec<StateVector> = (0..end).filter_map(|k| demo.state_vector(k)).collect();
            let start = (0..end).find(|&k| demo.state_vector(k).is_some()).and_then(|k| demo.agents.get(k));
            // Through the first position in the goal, as a simulated path.
            let walked = &demo.agents[..(end + 1).min(demo.agents.len())];
            let path_length: f64 = walked
                .windows(2)
                .map(|w| (w[1].position[0] - w[0].position[0]).hypot(w[1].position[1] - w[0].position[1]))
                .sum();
            if !states.is_empty() {
                let actions = demo.actions.iter().take(states.len()).copied().collect();
                demos.states.push(states);
                demos.actions.push(actions);
                demos.routes.push(demo.stats.route.clone());
                demos.reached_goal.push(reached);
                demos.path_lengths.push(path_length);
                demos.starts.extend(start);
            }
        }
        demos
    }

    /// The demonstrations at `indices`, in that order.
    pub fn subset(&self, indices: &[usize]) -> Self {
        let mut out = Self::default();
        for &i in indices {
            if let Some(states) = self.states.get(i) {
                out.states.push(states.clone());
                out.actions.push(self.actions.get(i).cloned().unwrap_or_default());
                out.routes.push(self.routes.get(i).cloned().flatten());
                out.reached_goal.push(self.reached_goal.get(i).copied().unwrap_or(false));
                if let Some(&length) = self.path_lengths.get(i) {
                    out.path_lengths.push(length);
                }
                if let Some(&start) = self.starts.get(i) {
                    out.starts.push(start);
                }
            }
        }
        out
    }

    /// Splits off a held-out share of the demonstrations, drawn with `seed`:
    /// (fitted, held out). The held-out part has `round(share * n)`
    /// demonstrations, at least one when `share > 0` and at least one is
    /// left to fit; order within each part follows the original.
    pub fn split(&self, share: f64, seed: u64) -> (Self, Self) {
        let n = self.states.len();
        let wanted = (share * n as f64).round() as usize;
        let held = if share > 0.0 && n >= 2 { wanted.clamp(1, n - 1) } else { 0 };
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut Pcg64::seed_from_u64(mix64(seed ^ HOLDOUT_STREAM)));
        let mut held_out: Vec<usize> = order[..held].to_vec();
        let mut fitted: Vec<usize> = order[held..].to_vec();
        held_out.sort_unstable();
        fitted.sort_unstable();
        (self.subset(&fitted), self.subset(&held_out))
    }

    /// (state, demonstrated action) pairs of every step.
    pub fn steps(&self) -> impl Iterator<Item = (&StateVector, Action)> {
        self.states.iter().zip(&self.actions).flat_map(|(s, a)| s.iter().zip(a.iter().copied()))
    }

    /// Mean path length of the demonstrations that reach the goal, metres
    /// (`None` when none does or lengths are not known).
    pub fn mean_path_length(&self) -> Option<f64> {
        let lengths: Vec<f64> = self
            .path_lengths
            .iter()
            .zip(&self.reached_goal)
            .filter(|(_, &reached)| reached)
            .map(|(&length, _)| length)
            .collect();
        (!lengths.is_empty()).then(|| lengths.iter().sum::<f64>() / lengths.len() as f64)
    }

    /// A fingerprint of everything IRL learns from here (states, actions,
    /// arrivals, path lengths, starts), so that a resumed run can tell that it is
    /// given the demonstrations it started from.
    pub fn fingerprint(&self) -> u64 {
        let mut bytes = Vec::new();
        for (d, states) in self.states.iter().enumerate() {
            bytes.extend_from_slice(&(states.len() as u64).to_le_bytes());
            for state in states {
                state.as_slice().iter().for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
            }
            let actions = self.actions.get(d).map_or(&[][..], Vec::as_slice);
            bytes.extend(actions.iter().map(|a| a.index() as u8));
            bytes.push(u8::from(self.reached_goal.get(d).copied().unwrap_or(false)));
            bytes.extend_from_slice(&self.path_lengths.get(d).copied().unwrap_or(0.0).to_le_bytes());
        }
        for start in &self.starts {
            for v in [start.position[0], start.position[1], start.speed, start.heading] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        crate::seeds::fingerprint_bytes(&bytes)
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
