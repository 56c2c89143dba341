//! Learning: Sarsa(lambda) beats a random policy, runs are reproducible bit
//! for bit, and an interrupted run resumes exactly.

use crate::common;

use pedirl::learners::rollout::{evaluate, EpisodeRecorder};
use pedirl::learners::session::{train_sarsa, TrainingOptions};
use pedirl::learners::{train, EpsilonGreedy, Greedy, Learner, LearningCurve, SarsaConfig, SarsaLambda};
use pedirl::qfunction::QFunction;
use pedirl::world::Env;

fn train_open_room(episodes: u64, seed: u64) -> (SarsaLambda, LearningCurve) {
    let scenario = common::open_room();
    let mut learner = SarsaLambda::new(SarsaConfig::default(), QFunction::new(&scenario.q_spec()), vec![]);
    let mut env = Env::new(&scenario.world());
    let mut curve = LearningCurve::new(50);
    train(&mut learner, &mut env, 0, episodes, seed, |_, stats| curve.push(stats));
    curve.finish();
    (learner, curve)
}

#[test]
fn sarsa_reaches_the_goal_far_more_often_than_a_random_policy() {
    let scenario = common::open_room();
    let (learner, curve) = train_open_room(400, 7);
    let mut env = Env::new(&scenario.world());
    let mut recorder = EpisodeRecorder::path_only();
    let learned =
        evaluate(&mut env, &scenario.routes(), learner.q_function(), &Greedy, 100, 99, &mut recorder, |_, _| {});
    let random = evaluate(
        &mut env,
        &scenario.routes(),
        &QFunction::new(&scenario.q_spec()),
        &EpsilonGreedy { epsilon: 1.0 },
        100,
        99,
        &mut recorder,
        |_, _| {},
    );
    assert!(learned.success_rate >= 0.9, "learned success {}", learned.success_rate);
    assert!(
        learned.success_rate >= random.success_rate + 0.4,
        "learned {} vs random {}",
        learned.success_rate,
        random.success_rate
    );
    // Learned episodes are short: the straight line is about 4.1 m.
    assert!(learned.mean_success_path_length < 8.0, "path {}", learned.mean_success_path_length);
    // The curve shows learning: the last window beats the first.
    let first = curve.windows.first().unwrap().success_rate;
    let last = curve.windows.last().unwrap().success_rate;
    assert!(last > first, "first window {first}, last {last}");
}

#[test]
fn same_seed_gives_a_bit_identical_learning_curve_and_q_function() {
    let (a, curve_a) = train_open_room(120, 3);
    let (b, curve_b) = train_open_room(120, 3);
    assert_eq!(curve_a, curve_b);
    let bits = |q: &QFunction| q.table().weights().iter().map(|w| w.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.q_function()), bits(b.q_function()));
    let (c, _) = train_open_room(120, 4);
    assert_ne!(bits(a.q_function()), bits(c.q_function()));
}

#[test]
fn interrupted_training_resumes_to_the_same_result() {
    let scenario = common::open_room();
    let options = TrainingOptions {
        episodes: 300,
        seed: 11,
        window: 50,
        checkpoint_every: 100,
        eval_episodes: 20,
        last_episodes: 100,
        sarsa: SarsaConfig::default(),
    };
    let straight = tempfile::tempdir().unwrap();
    let full = train_sarsa(&scenario, &options, straight.path(), false, &mut |_, _, _| {}).unwrap();

    // Interrupt after episode 250 (checkpoints at 100 and 200).
    let broken = tempfile::tempdir().unwrap();
    let dir = broken.path().to_path_buf();
    let interrupted = std::panic::catch_unwind(|| {
        let _ = train_sarsa(&scenario, &options, &dir, false, &mut |done, _, _| {
            if done == 250 {
                panic!("simulated kill");
            }
        });
    });
    assert!(interrupted.is_err());
    common::wait_until_unlocked(broken.path());
    assert!(broken.path().join("checkpoint.json").exists());
    assert!(broken.path().join("checkpoint-q-200.bin").exists());
    assert!(!broken.path().join("checkpoint-q-100.bin").exists(), "old checkpoint Q is removed");
    assert!(!broken.path().join("q.bin").exists());

    let resumed = train_sarsa(&scenario, &options, broken.path(), true, &mut |_, _, _| {}).unwrap();
    assert_eq!(resumed.resumed_from, 200);
    for file in ["q.bin", "curve.csv"] {
        let a = std::fs::read(straight.path().join(file)).unwrap();
        let b = std::fs::read(broken.path().join(file)).unwrap();
        assert!(a == b, "{file} differs after resume");
    }
    assert_eq!(
        serde_json::to_value(&full.greedy_evaluation).unwrap(),
        serde_json::to_value(&resumed.greedy_evaluation).unwrap()
    );
    assert!(!broken.path().join("checkpoint.json").exists(), "finished runs drop their checkpoint");
}

#[test]
fn resume_refuses_a_checkpoint_with_other_options() {
    let scenario = common::open_room();
    let options =
        TrainingOptions { episodes: 100, checkpoint_every: 50, window: 50, eval_episodes: 1, ..Default::default() };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let _ = std::panic::catch_unwind(|| {
        let _ = train_sarsa(&scenario, &options, &path, false, &mut |done, _, _| {
            if done == 60 {
                panic!("simulated kill");
            }
        });
    });
    common::wait_until_unlocked(dir.path());
    let other = TrainingOptions { seed: 5, ..options };
    let err = train_sarsa(&scenario, &other, dir.path(), true, &mut |_, _, _| {}).unwrap_err();
    assert!(err.to_string().contains("checkpoint.json"), "{err}");
    assert!(err.to_string().contains("options differ"), "{err}");
}
