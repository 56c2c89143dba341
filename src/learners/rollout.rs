//! Running a fixed policy: evaluation statistics and recorded trajectories.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{EpisodeStats, Policy};
use crate::geometry::routes::{classify, Route};
use crate::qfunction::QFunction;
use crate::seeds::episode_seed;
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySource};
use crate::world::{Env, StepOutcome, Termination};

/// Collects the path of an episode (always) and its full samples (when
/// recording), reusing its buffers between episodes.
#[derive(Debug, Default)]
pub struct EpisodeRecorder {
    path: Vec<[f64; 2]>,
    samples: Option<Vec<TrajectorySample>>,
    time: f64,
    wall_contacts: u32,
}

impl EpisodeRecorder {
    /// A recorder that keeps only the path (for route tests and lengths).
    pub fn path_only() -> Self {
        Self::default()
    }

    /// A recorder that also keeps every sample for output.
    pub fn full() -> Self {
        Self { samples: Some(Vec::new()), ..Self::default() }
    }

    /// Starts an episode at `position` with heading and speed.
    pub fn start(&mut self, position: [f64; 2], heading: f64) {
        self.path.clear();
        self.path.push(position);
        self.time = 0.0;
        self.wall_contacts = 0;
        if let Some(samples) = &mut self.samples {
            samples.clear();
            let mut first = TrajectorySample::at(0.0, position);
            first.heading = Some(heading);
            first.velocity = Some([0.0, 0.0]);
            samples.push(first);
        }
    }

    /// Records one step of length `dt` seconds.
    pub fn record(&mut self, outcome: &StepOutcome, action: crate::actions::Action, dt: f64) {
        self.time += dt;
        self.path.push(outcome.info.agent.position);
        self.wall_contacts += u32::from(outcome.info.wall_contact);
        if let Some(samples) = &mut self.samples {
            samples.push(TrajectorySample {
                time: self.time,
                position: outcome.info.agent.position,
                velocity: Some(outcome.info.velocity),
                heading: Some(outcome.info.agent.heading),
                action: Some(action.index() as u8),
                reward: Some(outcome.reward),
                wall_contacts: Some(u32::from(outcome.info.wall_contact)),
            });
        }
    }

    /// The positions walked so far.
    pub fn path(&self) -> &[[f64; 2]] {
        &self.path
    }

    /// Path length, metres.
    pub fn path_length(&self) -> f64 {
        self.path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
    }

    /// Name of the first route taken.
    pub fn route(&self, routes: &[Route]) -> Option<String> {
        classify(routes, &self.path).map(str::to_string)
    }

    /// The statistics of the recorded episode: steps, wall contacts, path
    /// length and route come from the recording; the return (whose reward
    /// the learner defines) and the exploration rate from the caller.
    pub fn stats(
        &self,
        episode: u64,
        termination: Termination,
        total_reward: f64,
        epsilon: f64,
        routes: &[Route],
    ) -> EpisodeStats {
        EpisodeStats {
            episode,
            steps: (self.path.len().saturating_sub(1)) as u32,
            total_reward,
            termination,
            wall_contacts: self.wall_contacts,
            path_length: self.path_length(),
            route: self.route(routes),
            epsilon,
        }
    }

    /// The recorded samples as a trajectory (None for path-only recorders).
    pub fn take_trajectory(&mut self, id: u64, origin: &str) -> Option<Trajectory> {
        self.samples.as_mut().map(|samples| Trajectory {
            id,
            samples: std::mem::take(samples),
            source: TrajectorySource { origin: origin.to_string(), kind: "simulation".into() },
        })
    }
}

/// Runs one episode of a fixed policy without learning; `observe` sees
/// every state an action is taken in (s_0 .. s_{T-1}).
#[allow(clippy::too_many_arguments)]
pub fn run_policy_episode(
    env: &mut Env,
    q: &QFunction,
    policy: &dyn Policy,
    episode: u64,
    seed: u64,
    routes: &[Route],
    recorder: &mut EpisodeRecorder,
    observe: &mut dyn FnMut(&crate::world::StateVector, crate::actions::Action),
) -> EpisodeStats {
    // Separate streams for the start draw and the policy's choices.
    let mut rng = Pcg64::seed_from_u64(episode_seed(seed, u64::MAX));
    let mut state = env.reset(seed);
    recorder.start(env.agent().position, env.agent().heading);
    let dt = env.spec().simulation.dt;
    let mut tiles = Vec::with_capacity(q.coder().tilings());
    let mut total_reward = 0.0;
    let termination = loop {
        q.tiles_into(&state, &mut tiles);
        let action = policy.choose(&q.table().action_values(&tiles), &mut rng);
        observe(&state, action);
        let outcome = env.step(action);
        recorder.record(&outcome, action, dt);
        total_reward += outcome.reward;
        state = outcome.state;
        if let Some(t) = outcome.done {
            break t;
        }
    };
    recorder.stats(episode, termination, total_reward, 0.0, routes)
}

/// Aggregate results of evaluating a policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Episodes run.
    pub episodes: u64,
    /// Share that reached the goal.
    pub success_rate: f64,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Mean path length of successful episodes, metres.
    pub mean_success_path_length: f64,
    /// Mean wall-contact steps per episode.
    pub mean_wall_contacts: f64,
    /// Share of episodes per route name ("none" for no route).
    pub route_shares: Vec<(String, f64)>,
    /// Share of episodes per route that took the route and reached the
    /// goal.
    pub route_goal_shares: Vec<(String, f64)>,
}

impl Evaluation {
    /// Summarises episode statistics.
    pub fn from_stats(stats: &[EpisodeStats], routes: &[Route]) -> Self {
        let n = stats.len().max(1) as f64;
        let successes: Vec<_> = stats.iter().filter(|s| s.reached_goal()).collect();
        let mut route_shares: Vec<(String, f64)> = routes
            .iter()
            .map(|r| {
                let count = stats.iter().filter(|s| s.route.as_deref() == Some(r.name.as_str())).count();
                (r.name.clone(), count as f64 / n)
            })
            .collect();
        let none = stats.iter().filter(|s| s.route.is_none()).count();
        route_shares.push(("none".into(), none as f64 / n));
        let route_goal_shares = routes
            .iter()
            .map(|r| {
                let count =
                    stats.iter().filter(|s| s.reached_goal() && s.route.as_deref() == Some(r.name.as_str())).count();
                (r.name.clone(), count as f64 / n)
            })
            .collect();
        Self {
            episodes: stats.len() as u64,
            success_rate: successes.len() as f64 / n,
            mean_steps: stats.iter().map(|s| f64::from(s.steps)).sum::<f64>() / n,
            mean_success_path_length: if successes.is_empty() {
                0.0
            } else {
                successes.iter().map(|s| s.path_length).sum::<f64>() / successes.len() as f64
            },
            mean_wall_contacts: stats.iter().map(|s| f64::from(s.wall_contacts)).sum::<f64>() / n,
            route_shares,
            route_goal_shares,
        }
    }

    /// Share of the named route (0 when absent).
    pub fn route_share(&self, name: &str) -> f64 {
        self.route_shares.iter().find(|(n, _)| n == name).map_or(0.0, |(_, s)| *s)
    }

    /// Share of episodes that took the named route and reached the goal.
    pub fn route_goal_share(&self, name: &str) -> f64 {
        self.route_goal_shares.iter().find(|(n, _)| n == name).map_or(0.0, |(_, s)| *s)
    }
}

/// Runs `episodes` episodes of `policy` (seeds derived from `seed`) and
/// summarises them; `on_episode` sees each episode's recorder (e.g. to
/// write its trajectory out).
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    env: &mut Env,
    routes: &[Route],
    q: &QFunction,
    policy: &dyn Policy,
    episodes: u64,
    seed: u64,
    recorder: &mut EpisodeRecorder,
    mut on_episode: impl FnMut(&EpisodeStats, &mut EpisodeRecorder),
) -> Evaluation {
    let mut all = Vec::with_capacity(episodes as usize);
    for episode in 0..episodes {
        let stats =
            run_policy_episode(env, q, policy, episode, episode_seed(seed, episode), routes, recorder, &mut |_, _| {});
        on_episode(&stats, recorder);
        all.push(stats);
    }
    Evaluation::from_stats(&all, routes)
}

/// [`evaluate`] recording every episode in full and handing its trajectory
/// (id = episode index, source `origin`) to `sink`, e.g. an MCAP writer or
/// a vector. After the first error of `sink` the episodes still run (the
/// evaluation stays the same) but nothing more is handed over, and that
/// error is returned.
#[allow(clippy::too_many_arguments)]
pub fn record_episodes<E>(
    env: &mut Env,
    routes: &[Route],
    q: &QFunction,
    policy: &dyn Policy,
    episodes: u64,
    seed: u64,
    origin: &str,
    mut sink: impl FnMut(Trajectory) -> Result<(), E>,
    mut progress: impl FnMut(u64),
) -> Result<Evaluation, E> {
    let mut failure = None;
    let evaluation = evaluate(env, routes, q, policy, episodes, seed, &mut EpisodeRecorder::full(), |stats, rec| {
        progress(stats.episode);
        if failure.is_none() {
            if let Some(t) = rec.take_trajectory(stats.episode, origin) {
                failure = sink(t).err();
            }
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(evaluation),
    }
}
