//! Criterion benches of the hot path on the default maze: one environment
//! step, Q(s, .) for all actions (with and without log-sum-exp), and one
//! Sarsa(lambda) training step (environment step + policy + update) early
//! and late in training; and what the best iteration's pick measures once
//! per IRL iteration: the path shape and the speeds of 200 rollouts against
//! held-out walks.
//!
//! Run: `cargo bench --bench core`.

use std::time::{Duration, Instant};

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use pedirl::analysis::shape::NearestShape;
use pedirl::analysis::speeds::SpeedReference;
use pedirl::geometry::Point;
use pedirl::learners::policy::random_action;
use pedirl::learners::{Learner, SarsaConfig, SarsaLambda};
use pedirl::qfunction::QFunction;
use pedirl::scenario::Scenario;
use pedirl::world::Env;

fn maze() -> Scenario {
    Scenario::default_maze().expect("embedded maze is valid")
}

fn env_step(c: &mut Criterion) {
    let scenario = maze();
    let mut env = Env::new(&scenario.world());
    let mut rng = Pcg64::seed_from_u64(1);
    env.reset(0);
    let mut episode = 0;
    c.bench_function("env_step_random_action", |b| {
        b.iter(|| {
            let out = env.step(random_action(&mut rng));
            if out.done.is_some() {
                episode += 1;
                env.reset(episode);
            }
            black_box(out.state)
        })
    });
}

fn q_row_sum(c: &mut Criterion) {
    let scenario = maze();
    let mut env = Env::new(&scenario.world());
    let q = QFunction::new(&scenario.q_spec());
    // A spread of realistic states from a random walk.
    let mut rng = Pcg64::seed_from_u64(2);
    let mut states = vec![env.reset(0)];
    for _ in 0..255 {
        states.push(env.step(random_action(&mut rng)).state);
    }
    let mut tiles = Vec::with_capacity(64);
    let mut i = 0;
    c.bench_function("q_all_actions_64_tilings", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            q.tiles_into(&states[i], &mut tiles);
            black_box(q.table().action_values(&tiles))
        })
    });
    c.bench_function("q_all_actions_plus_logsumexp", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            q.tiles_into(&states[i], &mut tiles);
            let v = q.table().action_values(&tiles);
            let max = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let lse = max + v.iter().map(|x| (x - max).exp()).sum::<f32>().ln();
            black_box(lse)
        })
    });
}

/// Runs Sarsa(lambda) episodes until `steps` training steps are done and
/// returns the time scaled to exactly `steps`, so criterion reports the
/// cost of one training step whatever the episode lengths.
fn time_training_steps(learner: &mut SarsaLambda, env: &mut Env, next_episode: &mut u64, steps: u64) -> Duration {
    if steps == 0 {
        return Duration::ZERO;
    }
    let started = Instant::now();
    let mut done = 0u64;
    while done < steps {
        *next_episode += 1;
        done += u64::from(learner.run_episode(env, *next_episode, 20_000, *next_episode).steps);
    }
    started.elapsed().mul_f64(steps as f64 / done as f64)
}

fn sarsa(c: &mut Criterion) {
    let scenario = maze();
    let mut env = Env::new(&scenario.world());
    let mut group = c.benchmark_group("sarsa_step");
    group.throughput(Throughput::Elements(1));

    // The start of training: long random-walk episodes, full traces.
    let mut early = SarsaLambda::new(SarsaConfig::default(), QFunction::new(&scenario.q_spec()), vec![]);
    let mut episode = 0;
    group.bench_function("untrained", |b| {
        b.iter_custom(|steps| time_training_steps(&mut early, &mut env, &mut episode, steps))
    });

    // After 3,000 episodes: short goal-directed episodes, as in most of a run.
    let mut late = SarsaLambda::new(SarsaConfig::default(), QFunction::new(&scenario.q_spec()), scenario.routes());
    let mut episode = 0;
    while episode < 3_000 {
        episode += 1;
        late.run_episode(&mut env, episode, 20_000, episode);
    }
    group.bench_function("trained_3000_episodes", |b| {
        b.iter_custom(|steps| time_training_steps(&mut late, &mut env, &mut episode, steps))
    });
    group.finish();
}

/// `n` walks of `steps` steps of 0.35 m (1.4 m/s at 0.25 s, HERMES' control
/// step) along a 10 m corridor, each with its own lateral offset and sway.
fn corridor_walks(n: usize, steps: usize, seed: u64) -> Vec<Vec<Point>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let (offset, sway, phase): (f64, f64, f64) =
                (rng.random_range(-0.6..0.6), rng.random_range(0.0..0.1), rng.random_range(0.0..6.3));
            (0..=steps).map(|k| [0.35 * k as f64, offset + sway * (phase + 0.8 * k as f64).sin()]).collect()
        })
        .collect()
}

/// Per IRL iteration the pick rates the arriving rollouts (here 200, 30
/// steps each) against the held-out walks (here 60, a fifth of the largest
/// shared recording's selected walks).
fn pick(c: &mut Criterion) {
    let held_out = corridor_walks(60, 30, 3);
    let rollouts = corridor_walks(200, 30, 4);
    let mut group = c.benchmark_group("pick_per_iteration");
    let shape = NearestShape::new(held_out.iter().map(Vec::as_slice), 50).expect("walks resample");
    group.bench_function("path_shape_200_rollouts_60_held_out", |b| {
        b.iter(|| black_box(shape.mean_nearest(rollouts.iter().map(Vec::as_slice))))
    });
    let speeds = SpeedReference::new(held_out.iter().map(Vec::as_slice), 0.25, 1.0).expect("walks are long enough");
    group.bench_function("speed_ks_200_rollouts_60_held_out", |b| {
        b.iter(|| black_box(speeds.ks(rollouts.iter().map(Vec::as_slice))))
    });
    group.finish();
}

criterion_group!(benches, env_step, q_row_sum, sarsa, pick);
criterion_main!(benches);
