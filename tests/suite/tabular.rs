//! The tabular toolkit against a peer implementation (irl-maxent) and
//! hand-solved MDPs.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use pedirl::tabular::maxent::MaxEnt;
use pedirl::tabular::mce::MaxCausalEnt;
use pedirl::tabular::policy::sample_discrete;
use pedirl::tabular::solve::{soft_value_iteration, value_iteration};
use pedirl::tabular::{
    demos, Cell, DemoConfig, FeatureMap, GradientConfig, GridWorld, IrlProblem, IrlSolver, MaxEntConfig, MceConfig,
    Mdp, SlipModel, SoftConfig, SolverConfig, StartCells, Transition,
};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tabular").join(name)
}

/// What tests/peer/irl_maxent_reference.py reads: the MDP as a dense
/// tensor, the demonstrations as (s, a, s') transitions, and the shared
/// optimizer settings.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct PeerInput {
    /// `p_transition[s][a][s']` (all zero at terminal states).
    p_transition: Vec<Vec<Vec<f64>>>,
    terminal: Vec<usize>,
    features: Vec<Vec<f64>>,
    trajectories: Vec<Vec<(usize, usize, usize)>>,
    learning_rate: f64,
    iterations: usize,
    initial_weight: f64,
    discount: f64,
}

/// What the script writes: the reward per state each peer method returns.
#[derive(Debug, Deserialize)]
struct PeerOutput {
    irl_maxent_version: String,
    maxent_reward: Vec<f64>,
    mce_reward: Vec<f64>,
}

/// The cross-check problem: a 5x5 grid, 80 % success with perpendicular
/// slips, a terminal goal (reward 1) in the top right and a pit (-1) in
/// the centre, 30 value-iteration expert demonstrations.
fn peer_problem() -> (GridWorld, Mdp, Vec<pedirl::tabular::Demo>) {
    let goal = Cell { x: 4, y: 4 };
    let grid = GridWorld {
        width: 5,
        height: 5,
        success: 0.8,
        slip: SlipModel::Perpendicular,
        terminal: vec![goal],
        absorbing: vec![],
        rewards: vec![(goal, 1.0), (Cell { x: 2, y: 2 }, -1.0)],
        gamma: 0.9,
        start: StartCells::UniformNonTerminal,
    };
    let mdp = grid.mdp().unwrap();
    let expert = value_iteration(&mdp, &grid.reward(), &SolverConfig::default()).unwrap().policy;
    let demos = demos::generate(&mdp, &expert, &DemoConfig { count: 30, max_steps: 50, seed: 7 }).unwrap();
    (grid, mdp, demos)
}

/// Both sides run exactly this many plain gradient steps from the same
/// start with the same learning rate.
const PEER_GRADIENT: GradientConfig = GradientConfig { learning_rate: 0.05, iterations: 200, initial_weight: 0.0 };

fn peer_input(mdp: &Mdp, demos: &[pedirl::tabular::Demo]) -> PeerInput {
    PeerInput {
        p_transition: mdp.dense_transitions(),
        terminal: (0..mdp.n_states()).filter(|&s| mdp.is_terminal(s)).collect(),
        features: (0..mdp.n_states()).map(|s| FeatureMap::one_hot(mdp.n_states()).row(s).to_vec()).collect(),
        trajectories: demos
            .iter()
            .map(|d| (0..d.actions.len()).map(|t| (d.states[t], d.actions[t], d.states[t + 1])).collect())
            .collect(),
        learning_rate: PEER_GRADIENT.learning_rate,
        iterations: PEER_GRADIENT.iterations,
        initial_weight: PEER_GRADIENT.initial_weight,
        discount: mdp.gamma(),
    }
}

/// The committed input is what this crate generates today (set
/// PEDIRL_BLESS=1 to rewrite it, then rerun the Python script).
#[test]
fn peer_input_fixture_is_what_the_toolkit_generates() {
    let (_, mdp, demos) = peer_problem();
    let input = peer_input(&mdp, &demos);
    let path = fixture("irl_maxent_input.json");
    if std::env::var_os("PEDIRL_BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&input).unwrap()).unwrap();
    }
    let committed: PeerInput = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(committed, input, "regenerate with PEDIRL_BLESS=1 and tests/peer/irl_maxent_reference.py");
}

/// Tolerance against irl-maxent: both run the same algorithm with the
/// same optimizer; the peer's inner loops run to 1e-12, ours to 1e-10
/// ([`SolverConfig::default`]), and the 200 gradient steps carry those
/// differences into the reward, so agreement to 1e-6 per state leaves
/// ample room for rounding and none for a different algorithm (a wrong
/// terminal treatment or horizon moves rewards by 1e-2 or more).
const PEER_TOLERANCE: f64 = 1e-6;

fn peer_output() -> PeerOutput {
    serde_json::from_str(&std::fs::read_to_string(fixture("irl_maxent.json")).unwrap()).unwrap()
}

fn assert_close(ours: &[f64], peer: &[f64], what: &str) {
    assert_eq!(ours.len(), peer.len());
    let worst = ours.iter().zip(peer).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    eprintln!("{what}: largest difference from irl-maxent {worst:e}");
    assert!(
        worst < PEER_TOLERANCE,
        "{what}: largest difference {worst:e} from irl-maxent\nours {ours:?}\npeer {peer:?}"
    );
}

#[test]
fn maxent_agrees_with_irl_maxent() {
    let (_, mdp, demos) = peer_problem();
    let features = FeatureMap::one_hot(mdp.n_states());
    let problem = IrlProblem::new(&mdp, &features, &demos).unwrap();
    let solver = MaxEnt { config: MaxEntConfig { gradient: PEER_GRADIENT, ..MaxEntConfig::default() } };
    let ours = solver.fit(&problem).unwrap();
    let peer = peer_output();
    assert!(!peer.irl_maxent_version.is_empty());
    assert_close(&ours.reward, &peer.maxent_reward, "MaxEnt reward");
}

#[test]
fn max_causal_entropy_agrees_with_irl_maxent() {
    let (_, mdp, demos) = peer_problem();
    let features = FeatureMap::one_hot(mdp.n_states());
    let problem = IrlProblem::new(&mdp, &features, &demos).unwrap();
    let solver = MaxCausalEnt { config: MceConfig { gradient: PEER_GRADIENT, ..MceConfig::default() } };
    let ours = solver.fit(&problem).unwrap();
    assert_close(&ours.reward, &peer_output().mce_reward, "MaxCausalEnt reward");
}

/// Two states: 0 (reward 0) can stay or move to 1 (reward 1, terminal)
/// with probability 1/2 (else stays). By hand, value iteration:
/// V1 = 1, V0 = max(gamma V0, gamma (V0 + V1) / 2) = gamma / (2 - gamma).
/// Soft value iteration: V0 = log(e^{gamma V0} + e^{gamma (V0 + 1) / 2}),
/// i.e. x = e^{V0} solves x = x^gamma + (x e)^{gamma / 2}; at gamma = 0.5
/// with y = x^{1/4}: y^4 = y^2 + e^{1/4} y, so y^3 - y - e^{1/4} = 0.
fn coin_mdp(gamma: f64) -> Mdp {
    let stay = vec![Transition { next: 0, prob: 1.0 }];
    let try_move = vec![Transition { next: 0, prob: 0.5 }, Transition { next: 1, prob: 0.5 }];
    Mdp::new(vec![vec![stay, try_move], vec![vec![], vec![]]], vec![false, true], vec![1.0, 0.0], gamma).unwrap()
}

#[test]
fn value_iteration_matches_the_hand_solved_coin_mdp() {
    let gamma = 0.9;
    let sol = value_iteration(&coin_mdp(gamma), &[0.0, 1.0], &SolverConfig::default()).unwrap();
    assert!((sol.values[0] - gamma / (2.0 - gamma)).abs() < 1e-9);
    assert_eq!(sol.values[1], 1.0);
    assert_eq!(sol.policy.best_action(0), 1);
}

#[test]
fn soft_value_iteration_matches_the_hand_solved_coin_mdp() {
    let sol = soft_value_iteration(&coin_mdp(0.5), &[0.0, 1.0], &SoftConfig::default()).unwrap();
    // Newton on y^3 - y - e^{1/4} = 0, by hand: one real root.
    let c = 0.25f64.exp();
    let mut y = 1.5f64;
    for _ in 0..50 {
        y -= (y * y * y - y - c) / (3.0 * y * y - 1.0);
    }
    let v0 = 4.0 * y.ln();
    assert!((sol.values[0] - v0).abs() < 1e-9, "{} vs {v0}", sol.values[0]);
    // The soft policy prefers trying to move in proportion e^{Q}.
    let q = &sol.q;
    let p_move = sol.policy.prob(0, 1);
    assert!((p_move - (q.get(0, 1) - sol.values[0]).exp()).abs() < 1e-9);
}

// --- Link to the main pipeline: Soft Q-learning reaches soft value iteration.

use pedirl::actions::NUM_ACTIONS;
use pedirl::learners::soft_q::SoftBackup;
use pedirl::qfunction::QTable;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// An MDP with the pipeline's 81 actions: action `k` behaves as action
/// `k mod n` of `base` (so every base action has many copies, as the
/// continuous world's speed x heading grid has near-duplicates).
fn with_pipeline_actions(base: &Mdp) -> Mdp {
    let transitions = (0..base.n_states())
        .map(|s| (0..NUM_ACTIONS).map(|a| base.outcomes(s, a % base.n_actions()).to_vec()).collect())
        .collect();
    Mdp::new(transitions, base.terminal().to_vec(), base.start().to_vec(), base.gamma()).unwrap()
}

/// A ring of 5 states; of the 81 actions, `k mod 3` = 0, 1, 2 moves left,
/// stays, moves right, with probability 0.2 of staying put instead.
fn ring() -> Mdp {
    let n = 5;
    let transitions = (0..n)
        .map(|s| {
            (0..3)
                .map(|m| {
                    let moved = (s + n + m - 1) % n;
                    if moved == s {
                        vec![Transition { next: s, prob: 1.0 }]
                    } else {
                        vec![Transition { next: s, prob: 0.2 }, Transition { next: moved, prob: 0.8 }]
                    }
                })
                .collect()
        })
        .collect();
    with_pipeline_actions(&Mdp::new(transitions, vec![false; n], vec![0.2; n], 0.7).unwrap())
}

fn sample<R: Rng>(outcomes: &[Transition], rng: &mut R) -> usize {
    sample_discrete(outcomes.iter().map(|t| (t.next, t.prob)), rng)
}

/// Runs the pipeline's soft backup on a Q-table with one tile per state
/// (the tile-coded table degenerates to a lookup table, and the update is
/// exactly the learner's), uniform behaviour, a Robbins-Monro step size
/// decaying per step; restarts from the start distribution after a
/// terminal state. Returns the largest error against soft value
/// iteration's Q, and the largest |Q|.
/// Steps over which the step size halves.
const STEP_DECAY: f64 = 20_000.0;

fn soft_q_against_soft_value_iteration(mdp: &Mdp, reward: &[f64], steps: u64, seed: u64) -> (f64, f64) {
    let exact = soft_value_iteration(mdp, reward, &SoftConfig::default()).unwrap();
    let backup = SoftBackup { gamma: mdp.gamma(), temperature: 1.0 };
    let n = mdp.n_states();
    let mut table = QTable::new(n, 0.0);
    let mut rng = Pcg64::seed_from_u64(seed);
    let start: Vec<Transition> =
        mdp.start().iter().enumerate().map(|(next, &prob)| Transition { next, prob }).collect();
    let mut s = sample(&start, &mut rng);
    for t in 0..steps {
        let a = rng.random_range(0..NUM_ACTIONS);
        let s2 = sample(mdp.outcomes(s, a), &mut rng);
        // Entering a terminal state ends the episode: its value is its
        // reward, paid once (TerminalSoftValue::Reward).
        let target = if mdp.is_terminal(s2) {
            backup.target(reward[s] + mdp.gamma() * reward[s2], None)
        } else {
            backup.target(reward[s], Some(backup.soft_value(&table.action_values(&[s2 as u32]))))
        };
        let delta = target - f64::from(table.value(&[s as u32], a));
        let alpha = 0.5 / (1.0 + t as f64 / STEP_DECAY);
        table.add(&[s as u32], a, (alpha * delta) as f32);
        s = if mdp.is_terminal(s2) { sample(&start, &mut rng) } else { s2 };
    }
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for s in (0..n).filter(|&s| !mdp.is_terminal(s)) {
        let learned = table.action_values(&[s as u32]);
        for (a, l) in learned.iter().enumerate() {
            let e = exact.q.get(s, a);
            worst = worst.max((f64::from(*l) - e).abs());
            scale = scale.max(e.abs());
        }
    }
    eprintln!("soft Q-learning vs soft value iteration: max error {worst:.4} against values up to {scale:.3}");
    (worst, scale)
}

#[test]
fn soft_q_learning_reaches_the_soft_value_iteration_fixed_point_on_a_ring() {
    let mdp = ring();
    let (worst, scale) = soft_q_against_soft_value_iteration(&mdp, &[0.0, 0.5, -0.3, 1.0, 0.2], 3_000_000, 5);
    assert!(worst < 0.02 * scale, "max error {worst} against values up to {scale}");
}

/// A 3x3 grid with a terminal goal (+1) in the top right and a pit of
/// reward `pit` in the centre (default slips and discount otherwise).
fn goal_and_pit(pit: f64) -> GridWorld {
    let goal = Cell { x: 2, y: 2 };
    GridWorld {
        width: 3,
        height: 3,
        terminal: vec![goal],
        rewards: vec![(goal, 1.0), (Cell { x: 1, y: 1 }, pit)],
        ..GridWorld::default()
    }
}

#[test]
fn soft_q_learning_reaches_the_soft_value_iteration_fixed_point_on_a_grid_with_a_goal() {
    // Deterministic moves: the ring already covers noisy transitions, and
    // here the terminal goal is what is being checked.
    let grid = GridWorld { success: 1.0, gamma: 0.7, ..goal_and_pit(-0.5) };
    let mdp = with_pipeline_actions(&grid.mdp().unwrap());
    let (worst, scale) = soft_q_against_soft_value_iteration(&mdp, &grid.reward(), 3_000_000, 11);
    assert!(worst < 0.02 * scale, "max error {worst} against values up to {scale}");
}

// --- Finite-horizon maximum causal entropy: the gradient is exact.

use pedirl::tabular::mce::MceHorizon;
use pedirl::tabular::solve::soft_value_iteration_finite;
use pedirl::tabular::TerminalSoftValue;

/// The dual of finite-horizon maximum causal entropy (Ziebart 2010):
/// `theta . f_demo - sum_s p0(s) V_0(s)`, with `p0` the demonstrations'
/// start distribution and `V_0` the soft value of `reward = Phi theta`
/// (one-hot here, so `theta = reward`). Its gradient is `f_demo - f_model`;
/// it equals the causal log-likelihood of the demonstrations in
/// expectation over the dynamics.
fn mce_dual(mdp: &Mdp, theta: &[f64], horizon: usize, demos: &[pedirl::tabular::Demo]) -> f64 {
    let soft = SoftConfig { terminal: TerminalSoftValue::Reward, ..SoftConfig::default() };
    let sol = soft_value_iteration_finite(mdp, theta, horizon, &soft).unwrap();
    let f_demo = demos::visitation(demos, mdp.n_states(), 1.0);
    let p0 = demos::start_distribution(demos, mdp.n_states());
    let fit: f64 = theta.iter().zip(&f_demo).map(|(t, f)| t * f).sum();
    fit - p0.iter().zip(&sol.values[0]).map(|(p, v)| p * v).sum::<f64>()
}

/// One gradient step of finite-horizon MaxCausalEnt moves the weights by
/// `learning_rate` times the gradient; that gradient must equal the finite
/// difference of the dual.
#[test]
fn finite_horizon_mce_ascends_the_exact_gradient_of_its_dual() {
    let grid = goal_and_pit(-1.0);
    let mdp = grid.mdp().unwrap();
    let expert = value_iteration(&mdp, &grid.reward(), &SolverConfig::default()).unwrap().policy;
    let demos = demos::generate(&mdp, &expert, &DemoConfig { count: 40, max_steps: 6, seed: 2 }).unwrap();
    let horizon = demos.iter().map(|d| d.actions.len()).max().unwrap();
    let features = FeatureMap::one_hot(mdp.n_states());
    let problem = IrlProblem::new(&mdp, &features, &demos).unwrap();
    let lr = 1.0;
    let step = MaxCausalEnt {
        config: MceConfig {
            gradient: GradientConfig { learning_rate: lr, iterations: 1, initial_weight: 0.0 },
            horizon: MceHorizon::Finite(None),
            ..MceConfig::default()
        },
    };
    let theta = step.fit(&problem).unwrap().weights.unwrap();
    let undiscounted = mdp.clone().with_gamma(1.0).unwrap();
    let h = 1e-6;
    for f in 0..features.n_features() {
        let mut plus = vec![0.0; features.n_features()];
        plus[f] = h;
        let mut minus = vec![0.0; features.n_features()];
        minus[f] = -h;
        let numeric = (mce_dual(&undiscounted, &plus, horizon, &demos)
            - mce_dual(&undiscounted, &minus, horizon, &demos))
            / (2.0 * h);
        let analytic = theta[f] / lr;
        assert!((numeric - analytic).abs() < 1e-6, "feature {f}: finite difference {numeric}, gradient {analytic}");
    }
}
