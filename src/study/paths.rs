//! Paths with the learned reward along them: the replayed demonstrations
//! and fresh episodes of a policy, each sample carrying `R_theta` of the
//! step that ended there (for the rerun view's reward plots).

use crate::demos::replay::ReplaySet;
use crate::irl::{Demonstrations, EpisodeWorld, LearnedReward};
use crate::learners::rollout::{run_policy_episode, EpisodeRecorder};
use crate::learners::{Policy, Reward};
use crate::qfunction::QFunction;
use crate::scenario::Scenario;
use crate::seeds::episode_seed;
use crate::trajectory::{Trajectory, TrajectorySample};
use crate::world::{Env, PaceModel};

/// The replayed demonstrations up to where they first enter the goal (a
/// simulated episode ends there, and IRL cuts demonstrations the same
/// way), with their observed speed and the learned reward of each step,
/// paid on the states of `demonstrations` (IRL's view of `replay`,
/// [`Demonstrations::from_replay`]) as each walker senses them against
/// `pace` (the learned policy's paces, as IRL fitted the reward on them).
pub fn demonstration_paths(
    replay: &ReplaySet,
    demonstrations: &Demonstrations,
    scenario: &Scenario,
    reward: &LearnedReward,
    pace: Option<&PaceModel>,
) -> Vec<Trajectory> {
    let r = reward.reward();
    let sensed = demonstrations.sensed_by(pace);
    replay
        .demos
        .iter()
        .map(|demo| {
            let steps = demo.agents.len().min(demo.times.len());
            let end =
                demo.agents[..steps].iter().position(|a| scenario.goal.contains(a.position)).map_or(steps, |k| k + 1);
            let walk = sensed.demos.iter().find(|d| d.trajectory_id == demo.trajectory_id);
            let samples = (0..end)
                .map(|k| {
                    let agent = demo.agents[k];
                    // Step k-1 -> k is paid R(s_{k-1}, a_{k-1}), plus the goal
                    // bonus when it enters the goal.
                    let step_reward = k
                        .checked_sub(1)
                        .and_then(|j| Some((walk?.states.get(j)?, walk?.actions.get(j)?)))
                        .map(|(s, &a)| {
                            let bonus = if scenario.goal.contains(agent.position) { reward.goal_bonus } else { 0.0 };
                            r.reward(s, a) + bonus
                        });
                    TrajectorySample {
                        heading: Some(agent.heading),
                        velocity: Some(agent.desired_velocity()),
                        reward: step_reward,
                        ..TrajectorySample::at(demo.times[k], agent.position)
                    }
                })
                .collect();
            Trajectory { id: demo.trajectory_id, samples, source: demo.source.clone() }
        })
        .collect()
}

/// Runs fresh episodes of learned policies with the learned reward along
/// their paths.
#[derive(Debug, Clone, Copy)]
pub struct RewardedEpisodes<'a> {
    /// Where the episodes run and start.
    pub world: &'a EpisodeWorld,
    /// The reward paid along the paths.
    pub reward: &'a LearnedReward,
    /// Episodes per policy.
    pub episodes: u64,
    /// Seed of the start draws and choices.
    pub seed: u64,
}

impl RewardedEpisodes<'_> {
    /// `episodes` episodes of `policy` on `q` (episode seeds as
    /// [`crate::learners::evaluate`] draws them, so two policies start from
    /// the same positions), each sample carrying the learned reward of the
    /// step that ended there; `origin` names the policy.
    pub fn paths(&self, q: &QFunction, policy: &dyn Policy, origin: &str) -> Vec<Trajectory> {
        let mut env = Env::new(&self.world.world);
        let routes = &self.world.routes;
        let mut recorder = EpisodeRecorder::full();
        let r = self.reward.reward();
        let mut paths = Vec::new();
        for episode in 0..self.episodes {
            let mut rewards = Vec::new();
            let seed = episode_seed(self.seed, episode);
            let stats = run_policy_episode(&mut env, q, policy, episode, seed, routes, &mut recorder, &mut |s, a| {
                rewards.push(r.reward(s, a));
            });
            let Some(mut trajectory) = recorder.take_trajectory(episode, origin) else {
                continue;
            };
            if stats.reached_goal() {
                if let Some(last) = rewards.last_mut() {
                    *last += self.reward.goal_bonus;
                }
            }
            // Sample k + 1 ends the step taken from s_k, which pays R(s_k, a_k);
            // the environment's own reward is replaced by the learned one.
            if let Some(start) = trajectory.samples.first_mut() {
                start.reward = None;
            }
            for (sample, value) in trajectory.samples.iter_mut().skip(1).zip(&rewards) {
                sample.reward = Some(*value);
            }
            paths.push(trajectory);
        }
        paths
    }
}
