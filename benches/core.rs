//! Criterion benches of the hot path on the default maze: one environment
//! step, Q(s, .) for all actions, one Sarsa(lambda) episode's update cost
//! per step, and whole episodes.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use pedirl::actions::Action;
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
    let mut env = Env::new(&scenario);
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
    let mut env = Env::new(&scenario);
    let q = QFunction::for_scenario(&scenario);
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

fn sarsa(c: &mut Criterion) {
    let scenario = maze();
    // A learner that has already learned for a while, so episodes have a
    // realistic length and the traces a realistic size.
    let mut learner = SarsaLambda::new(SarsaConfig::default(), QFunction::for_scenario(&scenario), scenario.routes());
    let mut env = Env::new(&scenario);
    for e in 0..300 {
        learner.run_episode(&mut env, e, 20_000, e);
    }
    let mut group = c.benchmark_group("sarsa");
    let mut e = 1_000u64;
    // Steps per episode vary, so report the per-step cost via throughput
    // of a fixed-length budget: episodes are capped by the scenario limit.
    let probe_steps: u64 = (0..20).map(|k| u64::from(learner.run_episode(&mut env, 500 + k, 20_000, 500 + k).steps)).sum();
    group.throughput(Throughput::Elements(probe_steps / 20));
    group.sample_size(20);
    group.bench_function("episode", |b| {
        b.iter(|| {
            e += 1;
            black_box(learner.run_episode(&mut env, e, 20_000, e))
        })
    });
    group.finish();

    c.bench_function("sarsa_update_single_step", |b| {
        let mut fresh = SarsaLambda::new(SarsaConfig::default(), QFunction::for_scenario(&maze()), vec![]);
        let mut env = Env::new(&scenario);
        b.iter_batched(
            || (),
            |_| {
                // One-step episodes isolate a single update's cost.
                let mut s = maze();
                s.simulation.max_steps = 1;
                black_box(&s);
                black_box(fresh.run_episode(&mut env, 0, 1, 0))
            },
            BatchSize::SmallInput,
        )
    });
    let _ = Action::KEEP;
}

criterion_group!(benches, env_step, q_row_sum, sarsa);
criterion_main!(benches);
