//! `pedirl bench`: environment steps per second of the four hot loops on
//! a scenario, on one thread and on all cores, with peak memory.

use std::time::{Duration, Instant};

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use pedirl::irl::{RewardFeatures, RewardWeights};
use pedirl::learners::policy::random_action;
use pedirl::learners::rollout::{run_policy_episode, EpisodeRecorder};
use pedirl::learners::{Learner, SarsaConfig, SarsaLambda, SoftQConfig, SoftQLearning, Softmax};
use pedirl::qfunction::QFunction;
use pedirl::scenario::Scenario;
use pedirl::seeds::episode_seed;
use pedirl::world::Env;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<std::path::PathBuf>,
    /// Seconds of measurement per mode and thread count.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// Floor of one training step on the development machine, microseconds:
/// a bare rapier step (about 3 us) plus a 64 x 81 row sum with
/// log-sum-exp (about 1.5 us).
const TRAINING_STEP_FLOOR_US: f64 = 4.5;
/// Share of the floor's speed that counts as on target.
const TARGET_SHARE_OF_FLOOR: f64 = 0.6;

#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum Mode {
    EnvRandom,
    Sarsa,
    SoftQ,
    Rollout,
}

#[derive(Debug, Serialize)]
struct Measurement {
    mode: Mode,
    threads: usize,
    steps: u64,
    seconds: f64,
    steps_per_second: f64,
    microseconds_per_step: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    scenario: String,
    cores: usize,
    measurements: Vec<Measurement>,
    peak_rss_mb: Option<f64>,
    training_step_floor_us: f64,
    target_steps_per_second_per_core: f64,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let scenario = super::load_scenario(args.scenario.as_deref())?;
    let most = super::limits::MAX_BENCH_SECONDS;
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= most) {
        anyhow::bail!("--seconds must lie in (0, {most}], got {}", args.seconds);
    }
    let budget = Duration::from_secs_f64(args.seconds);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut measurements = Vec::new();
    let modes = [Mode::EnvRandom, Mode::Sarsa, Mode::SoftQ, Mode::Rollout];
    let bar = super::progress_bar((modes.len() * 2) as u64, "measurements");
    for mode in modes {
        for threads in [1, cores] {
            measurements.push(measure(&scenario, mode, threads, budget));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let report = Report {
        scenario: scenario.name.clone(),
        cores,
        measurements,
        peak_rss_mb: peak_rss_mb(),
        training_step_floor_us: TRAINING_STEP_FLOOR_US,
        target_steps_per_second_per_core: TARGET_SHARE_OF_FLOOR * 1e6 / TRAINING_STEP_FLOOR_US,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report)?;
    }
    Ok(())
}

/// Runs `threads` independent workers of `mode` for `budget` and sums
/// their steps.
fn measure(scenario: &Scenario, mode: Mode, threads: usize, budget: Duration) -> Measurement {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
    let work = || -> u64 { (0..threads as u64).into_par_iter().map(|w| worker(scenario, mode, w, budget)).sum() };
    let started = Instant::now();
    let steps = match pool {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    };
    let seconds = started.elapsed().as_secs_f64();
    Measurement {
        mode,
        threads,
        steps,
        seconds,
        steps_per_second: steps as f64 / seconds,
        microseconds_per_step: 1e6 * seconds * threads as f64 / steps.max(1) as f64,
    }
}

/// One worker: steps of `mode` until `budget` is spent (checked between
/// episodes, so the last episode finishes).
fn worker(scenario: &Scenario, mode: Mode, worker: u64, budget: Duration) -> u64 {
    let mut env = Env::new(&scenario.world());
    let started = Instant::now();
    let mut steps = 0u64;
    let mut episode = 0u64;
    // A reward shaped like IRL's: RBFs on a handful of start states.
    let features = bench_features(scenario);
    let theta = RewardWeights(vec![0.1; features.len()]);
    let reward = pedirl::irl::LinearReward { features: &features, weights: &theta };
    let mut sarsa = SarsaLambda::new(SarsaConfig::default(), QFunction::new(&scenario.q_spec()), scenario.routes());
    let mut soft =
        SoftQLearning::new(SoftQConfig::default(), QFunction::new(&scenario.q_spec()), &reward, scenario.routes());
    let q = QFunction::new(&scenario.q_spec());
    let mut recorder = EpisodeRecorder::path_only();
    let routes = scenario.routes();
    let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(worker);
    while started.elapsed() < budget {
        let seed = episode_seed(worker, episode);
        steps += match mode {
            Mode::EnvRandom => {
                env.reset(seed);
                let mut n = 0;
                while env.step(random_action(&mut rng)).done.is_none() {
                    n += 1;
                }
                n + 1
            }
            Mode::Sarsa => u64::from(sarsa.run_episode(&mut env, episode, 20_000, seed).steps),
            Mode::SoftQ => u64::from(soft.run_episode(&mut env, episode, 20_000, seed).steps),
            Mode::Rollout => {
                let policy = Softmax { temperature: 1.0 };
                u64::from(
                    run_policy_episode(&mut env, &q, &policy, episode, seed, &routes, &mut recorder, &mut |_, _| {})
                        .steps,
                )
            }
        };
        episode += 1;
    }
    steps
}

fn bench_features(scenario: &Scenario) -> RewardFeatures {
    let mut env = Env::new(&scenario.world());
    let states: Vec<_> = (0..256).map(|i| env.reset(i)).collect();
    let count = 128.min(states.len());
    let prototypes =
        pedirl::irl::Prototypes::fit(&states, &pedirl::irl::PrototypeConfig { count, ..Default::default() })
            .unwrap_or_else(|_| pedirl::irl::Prototypes {
                normaliser: pedirl::irl::StateNormaliser::fit(&states),
                centres: vec![vec![0.0; scenario.state_len()]],
            });
    RewardFeatures::new(prototypes, None, true)
}

/// Peak resident set size from /proc (Linux), MB.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn print_report(r: &Report) -> Result<(), super::StdoutError> {
    outln!("pedirl bench on `{}` ({} cores)", r.scenario, r.cores);
    outln!("{:<12} {:>7} {:>14} {:>10} {:>10}", "mode", "threads", "steps/s", "us/step", "of floor");
    for m in &r.measurements {
        let floor_share = TRAINING_STEP_FLOOR_US / m.microseconds_per_step;
        outln!(
            "{:<12} {:>7} {:>14.0} {:>10.2} {:>9.0}%",
            format!("{:?}", m.mode),
            m.threads,
            m.steps_per_second,
            m.microseconds_per_step,
            100.0 * floor_share
        );
    }
    if let Some(rss) = r.peak_rss_mb {
        outln!("peak memory (RSS): {rss:.0} MB");
    }
    outln!(
        "floor: {:.1} us per training step; target {:.0} steps/s per core ({:.0}% of the floor's speed)",
        r.training_step_floor_us,
        r.target_steps_per_second_per_core,
        100.0 * TARGET_SHARE_OF_FLOOR
    );
    Ok(())
}
