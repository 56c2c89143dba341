//! The demonstrations IRL learns from, as states replayed in the simulator.

use std::borrow::Cow;

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_pcg::Pcg64;

use super::HoldOut;
use crate::actions::Action;
use crate::analysis::compare::Stats;
use crate::analysis::metrics::polyline_length;
use crate::analysis::shape::NearestShape;
use crate::analysis::speeds::SpeedReference;
use crate::demos::replay::ReplaySet;
use crate::geometry::{bearing, Point};
use crate::scenario::Scenario;
use crate::seeds::mix64;
use crate::world::{AgentState, PaceModel, StateVector, WalkPreference};

/// Salt of the held-out split's seed stream.
const HOLDOUT_STREAM: u64 = 0x0401_d0a7;

/// One demonstration as IRL learns from it: the states it went through
/// (as replayed in the simulator), the action that explains each step,
/// the scenario route it took and where it started.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstration {
    /// Id of the recorded trajectory it replays.
    pub trajectory_id: u64,
    /// States, s_0 first.
    pub states: Vec<StateVector>,
    /// The nearest of the 81 actions explaining each step from a state to
    /// the next (`actions[k]` was taken in `states[k]`; one action fewer
    /// than states, or none when not known).
    pub actions: Vec<Action>,
    /// Route taken (`None`: no route).
    pub route: Option<String>,
    /// Whether it reaches the goal (its last action steps into it).
    pub reached_goal: bool,
    /// Path length up to where it enters the goal, metres (`None` when not
    /// known).
    pub path_length: Option<f64>,
    /// Where it starts in the simulator: position, speed and heading of its
    /// first state (`None` when not known). IRL's episodes start from these
    /// (see [`StartDistribution`](crate::world::spec::StartDistribution)).
    pub start: Option<AgentState>,
    /// Where it was at each of its states (position, speed and heading;
    /// empty when not known). Exploring starts are drawn around these
    /// (`irl.exploring_starts`).
    pub visited: Vec<AgentState>,
    /// The walked positions through the first one in the goal, as a
    /// simulated episode's path ends (empty when not known): the shape the
    /// best iteration's pick can measure rollouts against.
    pub path: Vec<Point>,
}

impl Demonstration {
    /// The walker's entry speed and pace (the median speed over the
    /// states visited); `None` without visited states.
    pub fn walk_pace(&self) -> Option<WalkPreference> {
        let entry = self.visited.first()?.speed;
        let preferred = Stats::of(self.visited.iter().map(|a| a.speed))?.median;
        Some(WalkPreference { entry, preferred })
    }

    /// Where the walk entered the goal (its first position there), if it
    /// did.
    pub fn goal_entry(&self) -> Option<Point> {
        self.path.last().copied().filter(|_| self.reached_goal)
    }

    /// The walker's destination: where the walk entered the goal, moved on
    /// `beyond` metres along its last step (the entry itself when the walk
    /// has no step to go by); `None` if it did not reach the goal.
    pub fn destination(&self, beyond: f64) -> Option<Point> {
        let entry = self.goal_entry()?;
        let last_step = self.path.iter().rev().nth(1).map(|&before| bearing(before, entry));
        Some(match last_step {
            Some((direction, length)) if length > 0.0 => {
                [entry[0] + beyond * direction.cos(), entry[1] + beyond * direction.sin()]
            }
            _ => entry,
        })
    }

    /// The walker's entry clearance and the clearance they keep (the
    /// median nearest-wall distance over the states, contact read as 0);
    /// `None` without walls sensed.
    pub fn walk_lane(&self) -> Option<WalkPreference> {
        let entry = f64::from(self.states.first()?.nearest_wall_distance()?);
        let preferred = Stats::of(self.states.iter().filter_map(|s| s.nearest_wall_distance().map(f64::from)))?.median;
        Some(WalkPreference { entry, preferred })
    }

    /// Every state with the action taken in it, where one explains it
    /// (`None` for a last state the walk ends in): the steps f_demo sums.
    pub fn states_with_actions(&self) -> impl Iterator<Item = (&StateVector, Option<Action>)> {
        self.states.iter().enumerate().map(|(k, state)| (state, self.actions.get(k).copied()))
    }

    /// This walk as its walker senses it against `pace` (see
    /// [`Demonstrations::sensed_by`]).
    pub fn sensed_by(&self, pace: &PaceModel) -> Self {
        let walk_pace = self.walk_pace().map_or(pace.reference(), |w| w.preferred);
        // A walk's lane is measured only for a model that has lanes.
        let clearance = pace.lane.as_ref().and_then(|_| self.walk_lane()).map(|w| w.preferred);
        let senses = pace.senses(walk_pace, clearance);
        // With destinations, a walk that reached the goal heads for its
        // own, by the model's rule.
        let end = pace.destination.as_ref().and_then(|model| self.destination(model.beyond));
        let states = match end {
            Some(end) if self.visited.len() == self.states.len() => self
                .states
                .iter()
                .zip(&self.visited)
                .map(|(s, v)| {
                    let (direction, distance) = bearing(v.position, end);
                    senses.sense(&s.towards(v.heading, direction, distance))
                })
                .collect(),
            _ => self.states.iter().map(|s| senses.sense(s)).collect(),
        };
        Self { states, ..self.clone() }
    }
}

/// The demonstrations IRL learns from, in the order of the replay.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Demonstrations {
    /// The demonstrations.
    pub demos: Vec<Demonstration>,
}

impl Demonstrations {
    /// The states of replayed demonstrations, each cut where it first
    /// enters the goal (a simulated episode ends there, so later states
    /// have no counterpart in the policy's feature expectations).
    pub fn from_replay(replay: &ReplaySet, scenario: &Scenario) -> Self {
        let mut demos = Vec::new();
        for demo in &replay.demos {
            // The first step in the goal (or past the recorded agents).
            let end = (0..demo.len())
                .find(|&k| demo.agents.get(k).is_none_or(|a| scenario.goal.contains(a.position)))
                .unwrap_or(demo.len());
            let reached = demo.agents.get(end).is_some_and(|a| scenario.goal.contains(a.position));
            let states: Vec<StateVector> = (0..end).filter_map(|k| demo.state_vector(k)).collect();
            let visited: Vec<AgentState> = (0..end)
                .filter(|&k| demo.state_vector(k).is_some())
                .filter_map(|k| demo.agents.get(k))
                .copied()
                .collect();
            let start = visited.first().copied();
            // Through the first position in the goal, as a simulated path.
            let path: Vec<Point> = demo.agents[..(end + 1).min(demo.agents.len())].iter().map(|a| a.position).collect();
            if !states.is_empty() {
                let actions = demo.actions.iter().take(states.len()).copied().collect();
                demos.push(Demonstration {
                    trajectory_id: demo.trajectory_id,
                    states,
                    actions,
                    route: demo.stats.route.clone(),
                    reached_goal: reached,
                    path_length: Some(polyline_length(&path)),
                    start,
                    visited,
                    path,
                });
            }
        }
        Self { demos }
    }

    /// The walks' entry speeds and paces, for [`PaceModel::fit`].
    pub fn paces(&self) -> Vec<WalkPreference> {
        self.demos.iter().filter_map(Demonstration::walk_pace).collect()
    }

    /// The walks' entry and kept wall clearances, for
    /// [`LaneModel::fit`](crate::world::LaneModel::fit).
    pub fn lanes(&self) -> Vec<WalkPreference> {
        self.demos.iter().filter_map(Demonstration::walk_lane).collect()
    }

    /// The walks that reach the goal: their positions and their
    /// [`Demonstration::destination`]s `beyond` metres past where they
    /// entered it, for [`DestinationModel::fit`](crate::world::DestinationModel::fit).
    pub fn destinations(&self, beyond: f64) -> Vec<(Vec<Point>, Point)> {
        self.demos
            .iter()
            .filter(|d| !d.visited.is_empty())
            .filter_map(|d| Some((d.visited.iter().map(|a| a.position).collect(), d.destination(beyond)?)))
            .collect()
    }

    /// These demonstrations as their walkers sense them against their own
    /// pace (see [`PaceModel`]): each state's speed scaled by the model's
    /// reference over the walk's pace (a walk without visited states keeps
    /// its speeds, at the reference pace; no scaling when walkers sense
    /// their plain speed), the walk's pace appended when it is a state
    /// dimension, and with a lane model its walls sensed against the
    /// walk's own kept clearance (scaled, or the offset appended, as the
    /// model's [`LaneSensing`](crate::world::LaneSensing) says); these very
    /// demonstrations without a model.
    pub fn sensed_by(&self, pace: Option<&PaceModel>) -> Cow<'_, Self> {
        let Some(pace) = pace else {
            return Cow::Borrowed(self);
        };
        Cow::Owned(Self { demos: self.demos.iter().map(|demo| demo.sensed_by(pace)).collect() })
    }

    /// Number of demonstrations.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// True without demonstrations.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// Every state of every demonstration, in order.
    pub fn all_states(&self) -> impl Iterator<Item = &StateVector> {
        self.demos.iter().flat_map(|d| d.states.iter())
    }

    /// The first states of the demonstrations that have one.
    pub fn starts(&self) -> Vec<AgentState> {
        self.demos.iter().filter_map(|d| d.start).collect()
    }

    /// Every state every demonstration visits (position, speed, heading),
    /// in order.
    pub fn visited(&self) -> Vec<AgentState> {
        self.demos.iter().flat_map(|d| d.visited.iter().copied()).collect()
    }

    /// The demonstrations at `indices`, in that order.
    pub fn subset(&self, indices: &[usize]) -> Self {
        Self { demos: indices.iter().filter_map(|&i| self.demos.get(i).cloned()).collect() }
    }

    /// Splits the demonstrations into (fitted, held out) as `holdout`
    /// says, drawing with `seed`; order within each part follows the
    /// original. A share holds out `round(share * n)` demonstrations, at
    /// least one when `share > 0` and at least one is left to fit; fold `j`
    /// of `k` holds out positions `j n / k .. (j + 1) n / k` of the
    /// shuffled order, so the k folds partition the demonstrations (a fold
    /// is empty only when `k > n`).
    pub fn split(&self, holdout: HoldOut, seed: u64) -> (Self, Self) {
        let (fitted, held_out) = self.split_indices(holdout, seed);
        (self.subset(&fitted), self.subset(&held_out))
    }

    /// The positions [`Self::split`] puts into (fitted, held out), each
    /// ascending.
    pub fn split_indices(&self, holdout: HoldOut, seed: u64) -> (Vec<usize>, Vec<usize>) {
        let n = self.demos.len();
        let held = match holdout {
            HoldOut::Share(share) => {
                let wanted = (share * n as f64).round() as usize;
                0..if share > 0.0 && n >= 2 { wanted.clamp(1, n - 1) } else { 0 }
            }
            HoldOut::Fold { fold, folds } => {
                let folds = folds.max(1);
                (fold * n / folds).min(n)..((fold + 1) * n / folds).min(n)
            }
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut Pcg64::seed_from_u64(mix64(seed ^ HOLDOUT_STREAM)));
        let mut held_out: Vec<usize> = order[held.clone()].to_vec();
        let mut fitted: Vec<usize> = order[..held.start].iter().chain(&order[held.end..]).copied().collect();
        held_out.sort_unstable();
        fitted.sort_unstable();
        (fitted, held_out)
    }

    /// (state, demonstrated action) pairs of every step.
    pub fn steps(&self) -> impl Iterator<Item = (&StateVector, Action)> {
        self.demos.iter().flat_map(|d| d.states.iter().zip(d.actions.iter().copied()))
    }

    /// Mean path length of the demonstrations that reach the goal, metres
    /// (`None` when none does or lengths are not known).
    pub fn mean_path_length(&self) -> Option<f64> {
        let lengths = self.arrived_path_lengths();
        (!lengths.is_empty()).then(|| lengths.iter().sum::<f64>() / lengths.len() as f64)
    }

    /// The path lengths of the demonstrations that reach the goal, metres.
    fn arrived_path_lengths(&self) -> Vec<f64> {
        self.demos.iter().filter(|d| d.reached_goal).filter_map(|d| d.path_length).collect()
    }

    /// The standard error of [`Self::mean_path_length`] relative to it: the
    /// sample standard deviation of the lengths over their mean and the
    /// square root of their number (`None` with fewer than two lengths).
    /// How far a rollouts' mean length may lie from the demonstrations'
    /// by the choice of demonstrations alone.
    pub fn mean_path_length_relative_error(&self) -> Option<f64> {
        let lengths = self.arrived_path_lengths();
        let n = lengths.len() as f64;
        let mean = lengths.iter().sum::<f64>() / n;
        let variance = lengths.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (lengths.len() >= 2 && mean > 0.0).then(|| variance.sqrt() / mean / n.sqrt())
    }

    /// The paths of the demonstrations that reach the goal, resampled to
    /// `points` points, as references for [`NearestShape::mean_nearest`];
    /// `None` when no such path is known.
    pub fn shape_reference(&self, points: usize) -> Option<NearestShape> {
        NearestShape::new(self.arrived_paths(), points)
    }

    /// The pooled individual speeds of the demonstrations that reach the
    /// goal, their paths sampled every `interval` seconds and measured over
    /// `window` seconds, as references for [`SpeedReference::ks`]; `None`
    /// when no such path is long enough.
    pub fn speed_reference(&self, interval: f64, window: f64) -> Option<SpeedReference> {
        SpeedReference::new(self.arrived_paths(), interval, window)
    }

    /// The paths of the demonstrations that reach the goal.
    fn arrived_paths(&self) -> impl Iterator<Item = &[Point]> {
        self.demos.iter().filter(|d| d.reached_goal).map(|d| d.path.as_slice())
    }

    /// A fingerprint of everything IRL learns from here (states, actions,
    /// arrivals, path lengths, starts), so that a resumed run can tell that
    /// it is given the demonstrations it started from.
    pub fn fingerprint(&self) -> u64 {
        let mut bytes = Vec::new();
        for demo in &self.demos {
            bytes.extend_from_slice(&(demo.states.len() as u64).to_le_bytes());
            for state in &demo.states {
                state.as_slice().iter().for_each(|v| bytes.extend_from_slice(&v.to_le_bytes()));
            }
            bytes.extend(demo.actions.iter().map(|a| a.index() as u8));
            bytes.push(u8::from(demo.reached_goal));
            bytes.extend_from_slice(&demo.path_length.unwrap_or(0.0).to_le_bytes());
        }
        for start in self.demos.iter().filter_map(|d| d.start) {
            for v in [start.position[0], start.position[1], start.speed, start.heading] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        crate::seeds::fingerprint_bytes(&bytes)
    }

    /// The route most demonstrations take, if any takes one.
    pub fn main_route(&self) -> Option<String> {
        let mut counts: Vec<(String, usize)> = Vec::new();
        for r in self.demos.iter().filter_map(|d| d.route.as_ref()) {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_destination_lies_past_the_goal_entry_along_the_last_step() {
        let walk = |path: Vec<Point>, reached_goal| Demonstration { path, reached_goal, ..Demonstration::default() };
        let entered = walk(vec![[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]], true);
        assert_eq!(entered.destination(0.0), Some([3.0, 4.0]));
        let past = entered.destination(1.0).unwrap();
        assert!((past[0] - 3.0).abs() < 1e-12 && (past[1] - 5.0).abs() < 1e-12, "{past:?}");
        // No step to go by: the entry itself; no goal reached: none.
        assert_eq!(walk(vec![[2.0, 1.0]], true).destination(1.0), Some([2.0, 1.0]));
        assert_eq!(walk(vec![[0.0, 0.0], [3.0, 0.0]], false).destination(1.0), None);
    }

    #[test]
    fn the_relative_error_of_the_mean_length_is_the_spread_over_the_mean_and_root_n() {
        let walks = |lengths: &[(f64, bool)]| Demonstrations {
            demos: lengths
                .iter()
                .map(|&(l, reached_goal)| Demonstration {
                    path_length: Some(l),
                    reached_goal,
                    ..Demonstration::default()
                })
                .collect(),
        };
        // Lengths 9, 10 and 11 (sd 1, mean 10), and one that missed the goal.
        let error =
            walks(&[(9.0, true), (10.0, true), (11.0, true), (30.0, false)]).mean_path_length_relative_error().unwrap();
        assert!((error - 0.1 / 3f64.sqrt()).abs() < 1e-12, "{error}");
        assert_eq!(walks(&[(10.0, true), (10.0, true)]).mean_path_length_relative_error(), Some(0.0));
        assert_eq!(walks(&[(10.0, true), (12.0, false)]).mean_path_length_relative_error(), None, "one length");
        assert_eq!(walks(&[]).mean_path_length_relative_error(), None);
    }
}
