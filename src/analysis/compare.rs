//! Learned paths against real ones: every metric of [`super::metrics`] per
//! learned path, the natural spread among the real traces, and the study's
//! feature-curve P against P_random. `pedirl compare` prints and writes
//! what these functions return.
//!
//! Every group (real traces, learned paths, imported peers) goes through
//! the same preparation: cut at the goal ([`cut_at_goal`]), individual
//! speeds with the same window ([`windowed_speeds`]), resampling by arc
//! length. Each path measure has a real-vs-real counterpart under the same
//! name with `_other` for `_real`, in [`RealSpread`].

use serde::Serialize;

use super::metrics::{
    count_clear, cut_at_goal, discrete_frechet, dtw, ks_statistic, mean, mean_path, path_length_ratio, polyline_length,
    positions, resample_by_arc_length, time_to_goal, wall_clearances, windowed_speeds, MAX_PATH_POINTS,
    MIN_PATH_POINTS,
};
use super::procrustes::{feature_curve_fit, procrustes, random_baseline};
use super::shape::shape_energy_distance;
use super::AnalysisError;
use crate::geometry::{routes::classify, Disc, Point, Wall};
use crate::scenario::Scenario;
use crate::trajectory::{Trajectory, TrajectorySet};

/// Points per path after arc-length resampling, by default.
pub const DEFAULT_POINTS: usize = 50;

/// Window of the individual speed by default, seconds: PedPy's
/// Delta t = 2 n / fps. One second is a whole number of sample intervals on
/// both sides for every shipped sampling (16 fps PeTrack: n = 8; control
/// steps of 0.25 s: n = 2; of 0.5 s: n = 1), so real and simulated speeds
/// are taken over the same time, and it spans about one stride (two steps),
/// so the sway between steps cancels.
pub const DEFAULT_SPEED_WINDOW: f64 = 1.0;

/// A learned path counts as unlike any real walk when its Procrustes
/// disparity to the nearest real trace exceeds this many times the largest
/// disparity of a real trace to its nearest other, by default: ten times
/// the farthest any real walker is from the nearest other one lies far
/// outside the people's own variety, and a few such paths move the mean
/// disparity by more than the typical path does (docs/irl.md, "The
/// comparison's own draw").
pub const DEFAULT_UNLIKE_FACTOR: f64 = 10.0;

/// Random vectors averaged for P_random, by default.
pub const DEFAULT_RANDOM_DRAWS: usize = 1000;

/// Settings of a path comparison, applied identically to every group.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComparisonConfig {
    /// Points per path after arc-length resampling.
    pub points: usize,
    /// Window of the individual speed, seconds (see [`windowed_speeds`]):
    /// each trajectory uses the frame step closest to it.
    pub speed_window: f64,
    /// Paths further from every real trace than this many times the real
    /// traces' largest disparity to their nearest other are unlike any
    /// real walk ([`LearnedSummary::unlike_any_real_share`]).
    pub unlike_factor: f64,
}

impl Default for ComparisonConfig {
    fn default() -> Self {
        Self { points: DEFAULT_POINTS, speed_window: DEFAULT_SPEED_WINDOW, unlike_factor: DEFAULT_UNLIKE_FACTOR }
    }
}

impl ComparisonConfig {
    /// The default settings with `points` points per path.
    pub fn with_points(points: usize) -> Self {
        Self { points, ..Self::default() }
    }

    /// Checks the settings (the caller's error, not one trajectory's).
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if self.points < MIN_PATH_POINTS {
            return Err(AnalysisError::TooFewPoints {
                what: "arc-length resampling (output)",
                needed: MIN_PATH_POINTS,
                got: self.points,
            });
        }
        if self.points > MAX_PATH_POINTS {
            return Err(AnalysisError::TooManyPoints {
                what: "arc-length resampling (--points)",
                limit: MAX_PATH_POINTS,
                got: self.points,
            });
        }
        if !(self.speed_window.is_finite() && self.speed_window > 0.0) {
            return Err(AnalysisError::InvalidParameter {
                what: "the speed window (seconds)",
                value: self.speed_window,
            });
        }
        if !(self.unlike_factor.is_finite() && self.unlike_factor >= 1.0) {
            return Err(AnalysisError::BelowLeast {
                what: "the factor of paths unlike any real walk (--unlike-factor)",
                least: 1.0,
                value: self.unlike_factor,
            });
        }
        Ok(())
    }
}

/// A trajectory left out of the comparison, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// Trajectory id.
    pub id: u64,
    /// Why it could not be measured (too few points, zero length, ...).
    pub reason: String,
}

/// The metrics of one learned path (cut at the goal).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathMetrics {
    /// Trajectory id (episode index for rollouts).
    pub id: u64,
    /// First position, metres: where a stray started.
    pub start: Point,
    /// Route taken, by the scenario's route gates.
    pub route: Option<String>,
    /// Smallest Procrustes disparity to a real trace.
    pub procrustes_nearest_real: f64,
    /// Id of that real trace.
    pub nearest_real_id: u64,
    /// Whether [`Self::procrustes_nearest_real`] lies beyond
    /// [`RealSpread::unlike_threshold`] (`None` without a threshold):
    /// the paths [`LearnedSummary::unlike_any_real_share`] counts.
    pub unlike_any_real: Option<bool>,
    /// Procrustes disparity to the point-wise mean of the real traces.
    pub procrustes_mean_real: f64,
    /// Path length, metres.
    pub path_length: f64,
    /// Path length over the mean real path length.
    pub path_length_ratio: f64,
    /// Mean of the path's individual speeds, metres per second (None when
    /// the path is too short for the speed window).
    pub mean_speed: Option<f64>,
    /// Time to the goal disc, seconds (None when it never got there).
    pub time_to_goal: Option<f64>,
    /// Smallest body-edge-to-wall distance, metres.
    pub min_wall_clearance: Option<f64>,
    /// Samples clear of every wall (clearance >= 0) and samples measured.
    pub clear_samples: (usize, usize),
    /// Smallest discrete Fréchet distance to a real trace, metres.
    pub frechet_nearest_real: f64,
    /// Smallest DTW distance to a real trace (resampled paths), metres.
    pub dtw_nearest_real: f64,
}

/// Summary statistics of one metric over the paths where it is defined.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Paths with a value.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of the finite `values`, or `None` when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 };
        Some(Self { n, mean: v.iter().sum::<f64>() / n as f64, median, min: v[0], max: v[n - 1] })
    }
}

/// The real traces' own spread: what "close to real" can mean at best.
/// Each field is measured on the real traces exactly as the field of the
/// same meaning in [`LearnedSummary`] is on the learned paths, with "the
/// nearest other real trace" for "the nearest real trace".
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealSpread {
    /// Per real trace, the Procrustes disparity to its nearest other trace.
    pub procrustes_nearest_other: Option<Stats>,
    /// Over all pairs of real traces.
    pub procrustes_pairwise: Option<Stats>,
    /// Per real trace, the disparity to the mean real trace.
    pub procrustes_to_mean: Option<Stats>,
    /// Real path lengths, metres.
    pub path_length: Option<Stats>,
    /// Per real trace, its length over the mean real length.
    pub path_length_ratio: Option<Stats>,
    /// Mean individual speed per real trace, metres per second.
    pub mean_speed: Option<Stats>,
    /// KS statistic of the pooled individual speeds of the real traces at
    /// even positions against those at odd positions (file order): how far
    /// two groups of real walkers differ by chance.
    pub speed_ks_halves: Option<f64>,
    /// Mean pooled individual speed of the odd half over the even half.
    pub mean_speed_ratio_halves: Option<f64>,
    /// Effective speed window per real trace, seconds.
    pub speed_window: Option<Stats>,
    /// Time to goal per real trace that reaches it, seconds.
    pub time_to_goal: Option<Stats>,
    /// Share of real traces that reach the goal.
    pub goal_share: f64,
    /// Minimum wall clearance per real trace, metres.
    pub min_wall_clearance: Option<Stats>,
    /// Share of all samples of the real traces clear of every wall
    /// (clearance >= 0; `None` without walls).
    pub clear_sample_share: Option<f64>,
    /// KS statistic of the pooled wall clearances of the real traces at
    /// even positions against those at odd positions (file order), as
    /// [`Self::speed_ks_halves`] for speeds; `None` without walls.
    pub clearance_ks_halves: Option<f64>,
    /// The shape energy distance between the real traces at odd and at
    /// even positions (file order), as [`LearnedSummary::shape_energy`]
    /// measures the learned paths: how far two groups of real walkers
    /// differ in shape by chance; `None` with fewer than four traces.
    pub shape_energy_halves: Option<f64>,
    /// Per real trace, the Fréchet distance to its nearest other trace.
    pub frechet_nearest_other: Option<Stats>,
    /// Per real trace, the DTW distance to its nearest other trace.
    pub dtw_nearest_other: Option<Stats>,
    /// The Procrustes disparity beyond which a path is unlike any real
    /// walk: [`ComparisonConfig::unlike_factor`] times the largest of
    /// [`Self::procrustes_nearest_other`] (`None` with one trace).
    pub unlike_threshold: Option<f64>,
    /// Share of the real traces at odd positions (file order) further than
    /// [`Self::unlike_threshold`] from every trace at even positions, as
    /// [`LearnedSummary::unlike_any_real_share`] measures the learned
    /// paths against all real traces (`None` with fewer than two traces).
    pub unlike_any_share_halves: Option<f64>,
}

/// Summary over the learned paths.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearnedSummary {
    /// Procrustes disparity to the nearest real trace.
    pub procrustes_nearest_real: Option<Stats>,
    /// Procrustes disparity to the mean real trace.
    pub procrustes_mean_real: Option<Stats>,
    /// Path length ratio.
    pub path_length_ratio: Option<Stats>,
    /// Mean individual speed per path.
    pub mean_speed: Option<Stats>,
    /// KS statistic of the pooled individual speeds of all learned paths
    /// against those of all real traces.
    pub speed_ks_pooled: Option<f64>,
    /// Mean pooled individual speed of the learned paths over that of the
    /// real traces.
    pub mean_speed_ratio: Option<f64>,
    /// Effective speed window per path, seconds.
    pub speed_window: Option<Stats>,
    /// Time to goal.
    pub time_to_goal: Option<Stats>,
    /// Share of learned paths that reach the goal.
    pub goal_share: f64,
    /// Minimum wall clearance.
    pub min_wall_clearance: Option<Stats>,
    /// Share of all samples of the learned paths clear of every wall
    /// (clearance >= 0; `None` without walls): the "no wall overlap in 99%
    /// of steps" measure, where the smallest clearance of 200 paths only
    /// tells whether any one step of any path touched.
    pub clear_sample_share: Option<f64>,
    /// KS statistic of the pooled wall clearances of all learned paths
    /// (every sample's, as in [`Self::clear_sample_share`]) against those
    /// of all real traces; `None` without walls. How far from the walls
    /// the walkers keep, as a distribution: a set of paths that all keep
    /// one lane of a corridor the people spread over differs here even
    /// when each path's shape is like a person's.
    pub clearance_ks_pooled: Option<f64>,
    /// Energy distance in shape between the learned paths and the real
    /// traces, as distributions (see
    /// [`shape_energy_distance`]): 0
    /// when they spread alike; a set of walks all alike is far from
    /// people who spread, however near each walk is to one person's path.
    pub shape_energy: Option<f64>,
    /// Fréchet distance to the nearest real trace.
    pub frechet_nearest_real: Option<Stats>,
    /// DTW distance to the nearest real trace.
    pub dtw_nearest_real: Option<Stats>,
    /// Share of the learned paths unlike any real walk: further than
    /// [`RealSpread::unlike_threshold`] from every real trace (`None`
    /// without a threshold or paths). The mean Procrustes disparity moves
    /// with a few such paths; this says how many there are.
    pub unlike_any_real_share: Option<f64>,
}

/// Share of paths per route (route name, or "none"), for both sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteShare {
    /// Route name, or "none" when no route's gates were crossed.
    pub route: String,
    /// Share of real traces taking it.
    pub real: f64,
    /// Share of learned paths taking it.
    pub learned: f64,
}

/// Everything `pedirl compare` reports about two sets of paths.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathComparison {
    /// Points per resampled path.
    pub points: usize,
    /// Speed window asked for, seconds.
    pub speed_window: f64,
    /// Real traces compared.
    pub real_traces: usize,
    /// Real traces left out.
    pub real_skipped: Vec<Skipped>,
    /// Learned paths compared.
    pub learned_paths: usize,
    /// Learned paths left out.
    pub learned_skipped: Vec<Skipped>,
    /// Spread among the real traces.
    pub real_spread: RealSpread,
    /// Summary over learned paths.
    pub learned: LearnedSummary,
    /// Route shares.
    pub routes: Vec<RouteShare>,
    /// Per learned path.
    pub paths: Vec<PathMetrics>,
}

/// A trajectory ready to compare: cut at the goal, its positions,
/// resampled path and individual speeds.
struct Prepared {
    trajectory: Trajectory,
    positions: Vec<Point>,
    resampled: Vec<Point>,
    speeds: Vec<f64>,
    /// Effective speed window, seconds (None without time steps).
    speed_window: Option<f64>,
    /// Wall clearance of each of `positions` (empty without walls),
    /// measured once for every clearance measure.
    clearances: Vec<f64>,
}

/// Where the paths are measured: the goal they are cut at, and the walls
/// and body their clearances are measured with.
struct Arena<'a> {
    goal: &'a Disc,
    walls: &'a [Wall],
    radius: f64,
}

fn prepare(
    set: &TrajectorySet,
    arena: &Arena<'_>,
    config: &ComparisonConfig,
) -> Result<(Vec<Prepared>, Vec<Skipped>), AnalysisError> {
    config.validate()?;
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    for t in &set.trajectories {
        let cut = cut_at_goal(t, arena.goal);
        let pos = positions(&cut);
        match resample_by_arc_length(&pos, config.points) {
            Ok(resampled) => {
                let speeds = windowed_speeds(&cut, config.speed_window)?;
                kept.push(Prepared {
                    speed_window: speeds.as_ref().map(|s| s.window),
                    speeds: speeds.map(|s| s.speeds).unwrap_or_default(),
                    trajectory: cut,
                    clearances: wall_clearances(&pos, arena.walls, arena.radius).collect(),
                    positions: pos,
                    resampled,
                })
            }
            Err(e) => skipped.push(Skipped { id: t.id, reason: e.to_string() }),
        }
    }
    Ok((kept, skipped))
}

/// The individual speeds of every trajectory of `set`, pooled, each cut at
/// `goal` and measured with the same `speed_window` (seconds) as in
/// [`compare_paths_with`]: the speed distribution of a group.
pub fn pooled_speeds(set: &TrajectorySet, goal: &Disc, speed_window: f64) -> Result<Vec<f64>, AnalysisError> {
    let mut all = Vec::new();
    for t in &set.trajectories {
        if let Some(s) = windowed_speeds(&cut_at_goal(t, goal), speed_window)? {
            all.extend(s.speeds);
        }
    }
    Ok(all)
}

/// [`compare_paths_with`] with the default speed window and `points`
/// points per resampled path.
pub fn compare_paths(
    scenario: &Scenario,
    real: &TrajectorySet,
    learned: &TrajectorySet,
    points: usize,
) -> Result<PathComparison, AnalysisError> {
    compare_paths_with(scenario, real, learned, &ComparisonConfig::with_points(points))
}

/// Compares every learned path with the real traces in `scenario` (walls,
/// goal and routes). Both sets are cut at the goal, measured with the same
/// speed window and resampled to the same number of points.
pub fn compare_paths_with(
    scenario: &Scenario,
    real: &TrajectorySet,
    learned: &TrajectorySet,
    config: &ComparisonConfig,
) -> Result<PathComparison, AnalysisError> {
    let walls = scenario.wall_segments();
    let arena = Arena { goal: &scenario.goal, walls: &walls, radius: scenario.agent.radius };
    let (real_p, real_skipped) = prepare(real, &arena, config)?;
    let (learned_p, learned_skipped) = prepare(learned, &arena, config)?;
    if real_p.is_empty() {
        return Err(AnalysisError::Empty { what: "the set of usable real traces" });
    }
    let routes = scenario.routes();
    let real_paths = resampled(&real_p);
    let mean_real = mean_path(&real_paths)?;
    let real_speeds = pooled(&real_p);
    let real_length = mean(&real_p.iter().map(|r| polyline_length(&r.positions)).collect::<Vec<_>>())
        .ok_or(AnalysisError::Empty { what: "the set of usable real traces" })?;

    let real_spread = real_spread(&real_p, &mean_real, real_length, scenario, config.unlike_factor)?;

    let mut paths = Vec::with_capacity(learned_p.len());
    for l in &learned_p {
        let mut nearest = (f64::INFINITY, 0);
        let (mut frechet, mut dtw_min) = (f64::INFINITY, f64::INFINITY);
        for r in &real_p {
            let d = procrustes(&r.resampled, &l.resampled, false)?.disparity;
            if d < nearest.0 {
                nearest = (d, r.trajectory.id);
            }
            frechet = frechet.min(discrete_frechet(&l.resampled, &r.resampled)?);
            dtw_min = dtw_min.min(dtw(&l.resampled, &r.resampled)?);
        }
        paths.push(PathMetrics {
            id: l.trajectory.id,
            start: *l.positions.first().ok_or(AnalysisError::Empty { what: "a learned path" })?,
            route: classify(&routes, &l.positions).map(str::to_string),
            procrustes_nearest_real: nearest.0,
            nearest_real_id: nearest.1,
            unlike_any_real: real_spread.unlike_threshold.map(|threshold| nearest.0 > threshold),
            procrustes_mean_real: procrustes(&mean_real, &l.resampled, false)?.disparity,
            path_length: polyline_length(&l.positions),
            path_length_ratio: path_length_ratio(&l.positions, real_length)?,
            mean_speed: mean(&l.speeds),
            time_to_goal: time_to_goal(&l.trajectory, &scenario.goal),
            min_wall_clearance: l.min_clearance(),
            clear_samples: count_clear(l.clearances.iter().copied()),
            frechet_nearest_real: frechet,
            dtw_nearest_real: dtw_min,
        });
    }

    let learned_speeds = pooled(&learned_p);
    let learned = LearnedSummary {
        procrustes_nearest_real: Stats::of(paths.iter().map(|p| p.procrustes_nearest_real)),
        procrustes_mean_real: Stats::of(paths.iter().map(|p| p.procrustes_mean_real)),
        path_length_ratio: Stats::of(paths.iter().map(|p| p.path_length_ratio)),
        mean_speed: Stats::of(paths.iter().filter_map(|p| p.mean_speed)),
        speed_ks_pooled: ks_statistic(&learned_speeds, &real_speeds).ok(),
        mean_speed_ratio: mean_ratio(&learned_speeds, &real_speeds),
        speed_window: Stats::of(learned_p.iter().filter_map(|l| l.speed_window)),
        time_to_goal: Stats::of(paths.iter().filter_map(|p| p.time_to_goal)),
        goal_share: share(paths.iter().filter(|p| p.time_to_goal.is_some()).count(), paths.len()),
        min_wall_clearance: Stats::of(paths.iter().filter_map(|p| p.min_wall_clearance)),
        clear_sample_share: pooled_share(paths.iter().map(|p| p.clear_samples)),
        clearance_ks_pooled: ks_statistic(&pooled_clearances(&learned_p), &pooled_clearances(&real_p)).ok(),
        shape_energy: shape_energy_distance(&resampled(&learned_p), &real_paths)?,
        frechet_nearest_real: Stats::of(paths.iter().map(|p| p.frechet_nearest_real)),
        dtw_nearest_real: Stats::of(paths.iter().map(|p| p.dtw_nearest_real)),
        unlike_any_real_share: real_spread
            .unlike_threshold
            .filter(|_| !paths.is_empty())
            .map(|_| share(paths.iter().filter(|p| p.unlike_any_real == Some(true)).count(), paths.len())),
    };
    let real_routes: Vec<Option<&str>> = real_p.iter().map(|r| classify(&routes, &r.positions)).collect();
    let route_shares = route_shares(&real_routes, &paths, &routes);

    Ok(PathComparison {
        points: config.points,
        speed_window: config.speed_window,
        real_traces: real_p.len(),
        real_skipped,
        learned_paths: learned_p.len(),
        learned_skipped,
        real_spread,
        learned,
        routes: route_shares,
        paths,
    })
}

/// The resampled paths of a group.
fn resampled<'a>(group: impl IntoIterator<Item = &'a Prepared>) -> Vec<Vec<Point>> {
    group.into_iter().map(|p| p.resampled.clone()).collect()
}

/// The individual speeds of a group, pooled over its trajectories.
fn pooled<'a>(group: impl IntoIterator<Item = &'a Prepared>) -> Vec<f64> {
    group.into_iter().flat_map(|p| p.speeds.iter().copied()).collect()
}

/// The wall clearances of every sample of a group, pooled over its
/// trajectories (cut at the goal).
fn pooled_clearances<'a>(group: impl IntoIterator<Item = &'a Prepared>) -> Vec<f64> {
    group.into_iter().flat_map(|p| p.clearances.iter().copied()).collect()
}

impl Prepared {
    /// The smallest wall clearance along the path (`None` without walls).
    fn min_clearance(&self) -> Option<f64> {
        self.clearances.iter().copied().min_by(f64::total_cmp)
    }
}

/// Mean of `a` over mean of `b`; `None` when either is empty or `b`'s mean
/// is not positive.
fn mean_ratio(a: &[f64], b: &[f64]) -> Option<f64> {
    let (a, b) = (mean(a)?, mean(b)?);
    (b > 0.0).then_some(a / b)
}

fn share(count: usize, total: usize) -> f64 {
    if total == 0 {
        0.0
    } else {
        count as f64 / total as f64
    }
}

/// The share of `(clear, measured)` counts summed over paths; `None` when
/// nothing was measured.
fn pooled_share(counts: impl Iterator<Item = (usize, usize)>) -> Option<f64> {
    let (clear, measured) = counts.fold((0, 0), |(c, m), (pc, pm)| (c + pc, m + pm));
    (measured > 0).then(|| share(clear, measured))
}

fn route_shares(
    real: &[Option<&str>],
    learned: &[PathMetrics],
    routes: &[crate::geometry::routes::Route],
) -> Vec<RouteShare> {
    const NO_ROUTE: &str = "none";
    let names = routes.iter().map(|r| r.name.as_str()).chain(std::iter::once(NO_ROUTE));
    names
        .map(|name| {
            let is = |r: Option<&str>| r.unwrap_or(NO_ROUTE) == name;
            RouteShare {
                route: name.to_string(),
                real: share(real.iter().filter(|r| is(**r)).count(), real.len()),
                learned: share(learned.iter().filter(|p| is(p.route.as_deref())).count(), learned.len()),
            }
        })
        .collect()
}

fn real_spread(
    real: &[Prepared],
    mean_real: &[Point],
    real_length: f64,
    scenario: &Scenario,
    unlike_factor: f64,
) -> Result<RealSpread, AnalysisError> {
    let n = real.len();
    let mut nearest = vec![f64::INFINITY; n];
    // Per trace at an odd position, its nearest trace at an even one.
    let mut nearest_even = vec![f64::INFINITY; n];
    let mut frechet = vec![f64::INFINITY; n];
    let mut dtw_nearest = vec![f64::INFINITY; n];
    let mut pairwise = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (&real[i].resampled, &real[j].resampled);
            let d = procrustes(a, b, false)?.disparity;
            pairwise.push(d);
            if i % 2 != j % 2 {
                let odd = if i % 2 == 1 { i } else { j };
                nearest_even[odd] = nearest_even[odd].min(d);
            }
            nearest[i] = nearest[i].min(d);
            nearest[j] = nearest[j].min(d);
            // Both distances are symmetric: one pass serves both traces.
            let f = discrete_frechet(a, b)?;
            frechet[i] = frechet[i].min(f);
            frechet[j] = frechet[j].min(f);
            let w = dtw(a, b)?;
            dtw_nearest[i] = dtw_nearest[i].min(w);
            dtw_nearest[j] = dtw_nearest[j].min(w);
        }
    }
    let to_mean = real
        .iter()
        .map(|r| procrustes(mean_real, &r.resampled, false).map(|f| f.disparity))
        .collect::<Result<Vec<_>, _>>()?;
    // Two halves of the real walkers, alternately in file order: the
    // chance difference between two real groups.
    let even = pooled(real.iter().step_by(2));
    let odd = pooled(real.iter().skip(1).step_by(2));
    let reach = real.iter().filter_map(|r| time_to_goal(&r.trajectory, &scenario.goal)).collect::<Vec<_>>();
    // With one trace there is no other: the INFINITY placeholders are
    // dropped by `Stats::of`.
    let procrustes_nearest_other = Stats::of(nearest);
    let unlike_threshold = procrustes_nearest_other.map(|s| unlike_factor * s.max);
    let unlike_any_share_halves = unlike_threshold.map(|threshold| {
        let odd = nearest_even.iter().skip(1).step_by(2);
        share(odd.clone().filter(|&&d| d > threshold).count(), odd.count())
    });
    Ok(RealSpread {
        procrustes_nearest_other,
        procrustes_pairwise: Stats::of(pairwise),
        procrustes_to_mean: Stats::of(to_mean),
        path_length: Stats::of(real.iter().map(|r| polyline_length(&r.positions))),
        path_length_ratio: Stats::of(real.iter().map(|r| polyline_length(&r.positions) / real_length)),
        mean_speed: Stats::of(real.iter().filter_map(|r| mean(&r.speeds))),
        speed_ks_halves: ks_statistic(&odd, &even).ok(),
        mean_speed_ratio_halves: mean_ratio(&odd, &even),
        speed_window: Stats::of(real.iter().filter_map(|r| r.speed_window)),
        goal_share: share(reach.len(), n),
        time_to_goal: Stats::of(reach),
        min_wall_clearance: Stats::of(real.iter().filter_map(Prepared::min_clearance)),
        clear_sample_share: pooled_share(real.iter().map(|r| count_clear(r.clearances.iter().copied()))),
        clearance_ks_halves: ks_statistic(
            &pooled_clearances(real.iter().skip(1).step_by(2)),
            &pooled_clearances(real.iter().step_by(2)),
        )
        .ok(),
        shape_energy_halves: shape_energy_distance(
            &resampled(real.iter().skip(1).step_by(2)),
            &resampled(real.iter().step_by(2)),
        )?,
        frechet_nearest_other: Stats::of(frechet),
        dtw_nearest_other: Stats::of(dtw_nearest),
        unlike_threshold,
        unlike_any_share_halves,
    })
}

/// The study's comparison of feature expectations for one IRL iteration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureComparison {
    /// IRL iteration whose f_pi was compared.
    pub iteration: u32,
    /// Number of features (length of f_demo and f_pi).
    pub features: usize,
    /// P: Procrustes disparity of the f_pi curve fitted onto the f_demo
    /// curve (no reflection).
    pub p: f64,
    /// P_random: mean P from f_demo to random vectors in its range.
    pub p_random: f64,
    /// Random vectors drawn for P_random.
    pub random_draws: usize,
    /// Seed of the random draws.
    pub seed: u64,
}

impl FeatureComparison {
    /// P and P_random for `f_pi` of `iteration` against `f_demo`.
    pub fn compute(
        f_demo: &[f64],
        f_pi: &[f64],
        iteration: u32,
        draws: usize,
        seed: u64,
    ) -> Result<Self, AnalysisError> {
        Ok(Self {
            iteration,
            features: f_demo.len(),
            p: feature_curve_fit(f_demo, f_pi, false)?.disparity,
            p_random: random_baseline(f_demo, draws, seed)?,
            random_draws: draws,
            seed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{TrajectorySample, TrajectorySource};

    fn set(paths: &[&[Point]]) -> TrajectorySet {
        TrajectorySet {
            trajectories: paths
                .iter()
                .enumerate()
                .map(|(i, p)| Trajectory {
                    id: i as u64,
                    samples: p.iter().enumerate().map(|(k, &q)| TrajectorySample::at(k as f64, q)).collect(),
                    source: TrajectorySource::default(),
                })
                .collect(),
            ..TrajectorySet::default()
        }
    }

    #[test]
    fn stats_of_values() {
        let s = Stats::of([3.0, 1.0, f64::NAN, 2.0, 10.0]).unwrap();
        assert_eq!((s.n, s.mean, s.median, s.min, s.max), (4, 4.0, 2.5, 1.0, 10.0));
        assert_eq!(Stats::of([]), None);
    }

    #[test]
    fn a_learned_copy_of_a_real_trace_is_at_distance_zero_and_short_paths_are_skipped() {
        let scenario = Scenario::default_maze().unwrap();
        let straight: &[Point] = &[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        let bent: &[Point] = &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        let single: &[Point] = &[[0.0, 0.0]];
        let real = set(&[straight, bent]);
        let learned = set(&[bent, single]);
        let c = compare_paths(&scenario, &real, &learned, 11).unwrap();
        assert_eq!((c.real_traces, c.learned_paths), (2, 1));
        assert_eq!(c.learned_skipped.len(), 1);
        assert_eq!(c.learned_skipped[0].id, 1);
        let p = &c.paths[0];
        assert_eq!(p.nearest_real_id, 1);
        assert!(p.procrustes_nearest_real < 1e-12 && p.frechet_nearest_real == 0.0 && p.dtw_nearest_real == 0.0);
        // Mean real length is 2 m, the bent path is 2 m long.
        assert_eq!(p.path_length_ratio, 1.0);
        // Samples 1 s apart, a 1 s window: n = 1, from the first sample to
        // the third; the bent path's corner makes that sqrt(2) m in 2 s.
        let bent_speed = std::f64::consts::SQRT_2 / 2.0;
        assert!((p.mean_speed.unwrap() - bent_speed).abs() < 1e-12);
        // Pooled: one bent speed against a straight 1.0 and a bent one.
        assert_eq!(c.learned.speed_ks_pooled, Some(0.5));
        let ratio = c.learned.mean_speed_ratio.unwrap();
        assert!((ratio - bent_speed / ((1.0 + bent_speed) / 2.0)).abs() < 1e-12);
        // Real vs real: the two traces are each other's nearest.
        let r = &c.real_spread;
        assert_eq!(
            r.frechet_nearest_other.unwrap().mean,
            discrete_frechet(&real_p(&c, straight), &real_p(&c, bent)).unwrap()
        );
        assert_eq!(r.speed_ks_halves, Some(1.0));
        assert!(compare_paths(&scenario, &real, &learned, 1).is_err());
        let bad_window = ComparisonConfig { speed_window: 0.0, ..ComparisonConfig::with_points(11) };
        assert!(compare_paths_with(&scenario, &real, &learned, &bad_window).is_err());
    }

    #[test]
    fn walkers_that_all_keep_one_lane_differ_in_their_wall_clearances_from_walkers_that_spread() {
        let scenario = Scenario::default_maze().unwrap();
        // Along the maze's lower corridor (outer wall at y = 0, inner wall
        // from y = 3.9 at x 4 .. 10), at 0.6 m, 1.2 m and 1.8 m from the
        // outer wall, away from the goal (x = 12.5).
        let lane = |y: f64| -> Vec<Point> { (0..7).map(|k| [4.5 + k as f64, y]).collect() };
        let (near, middle, far) = (lane(0.6), lane(1.2), lane(1.8));
        let real = set(&[&near, &middle, &far, &middle]);
        let c = compare_paths(&scenario, &real, &set(&[&near, &middle, &far, &middle]), 11).unwrap();
        assert_eq!(c.learned.clearance_ks_pooled, Some(0.0));
        // All in one lane: a quarter of the real samples are there, so the
        // KS statistic of the pooled clearances is 3/4 (the lane nearest
        // the wall, whose clearances all lie below the others').
        let one_lane = compare_paths(&scenario, &real, &set(&[&near, &near, &near]), 11).unwrap();
        assert_eq!(one_lane.learned.clearance_ks_pooled, Some(0.75));
        // Each path's shape is a real walker's all the same.
        assert!(one_lane.learned.procrustes_nearest_real.unwrap().max < 1e-12);
        // Real halves: near and far (even) against middle twice (odd): the
        // middle lies between the two, half the even samples below it.
        assert_eq!(c.real_spread.clearance_ks_halves, Some(0.5));
    }

    #[test]
    fn paths_far_from_every_real_walk_are_counted_as_unlike_any() {
        let scenario = Scenario::default_maze().unwrap();
        // Gently bent walks along the maze's lower corridor, and a zigzag
        // through it that no walker takes.
        let bent = |a: f64| -> Vec<Point> { (0..7).map(|k| [4.5 + k as f64, 1.2 + a * (k as f64).powi(2)]).collect() };
        let zigzag: Vec<Point> = (0..7).map(|k| [4.5 + k as f64, if k % 2 == 0 { 0.6 } else { 1.8 }]).collect();
        let (a1, a2, a3) = (bent(0.01), bent(0.02), bent(0.03));
        let real = set(&[&a1, &a2, &a3, &a2]);
        let c = compare_paths(&scenario, &real, &set(&[&a2, &zigzag]), 11).unwrap();
        let r = &c.real_spread;
        let farthest = r.procrustes_nearest_other.unwrap().max;
        assert!(farthest > 0.0);
        assert_eq!(r.unlike_threshold, Some(DEFAULT_UNLIKE_FACTOR * farthest));
        // The bent walk is a real one; the zigzag lies beyond the threshold.
        assert!(c.paths[1].procrustes_nearest_real > r.unlike_threshold.unwrap());
        assert_eq!(c.learned.unlike_any_real_share, Some(0.5));
        // Each path says whether it is one, and where it started.
        assert_eq!((c.paths[0].unlike_any_real, c.paths[1].unlike_any_real), (Some(false), Some(true)));
        assert_eq!((c.paths[0].start, c.paths[1].start), (a2[0], zigzag[0]));
        // Real halves (0.02 twice against 0.01 and 0.03): each odd walk is
        // within the threshold of an even one.
        assert_eq!(r.unlike_any_share_halves, Some(0.0));
        // A factor as large as the zigzag's distance allows counts none.
        let lenient = ComparisonConfig {
            unlike_factor: 2.0 * c.paths[1].procrustes_nearest_real / farthest,
            ..ComparisonConfig::with_points(11)
        };
        let c = compare_paths_with(&scenario, &real, &set(&[&a2, &zigzag]), &lenient).unwrap();
        assert_eq!(c.learned.unlike_any_real_share, Some(0.0));
        // One real trace has no nearest other: no threshold, no share.
        let one = compare_paths(&scenario, &set(&[&a1]), &set(&[&zigzag]), 11).unwrap();
        assert_eq!((one.real_spread.unlike_threshold, one.learned.unlike_any_real_share), (None, None));
        assert_eq!(one.paths[0].unlike_any_real, None);
        let below_one = ComparisonConfig { unlike_factor: 0.5, ..ComparisonConfig::with_points(11) };
        assert!(compare_paths_with(&scenario, &real, &set(&[&a2]), &below_one).is_err());
    }

    /// `path` resampled to the comparison's point count.
    fn real_p(c: &PathComparison, path: &[Point]) -> Vec<Point> {
        resample_by_arc_length(path, c.points).unwrap()
    }

    #[test]
    fn real_traces_are_cut_at_the_goal_like_the_simulated_ones() {
        let scenario = Scenario::default_maze().unwrap();
        let [gx, gy] = scenario.goal.center;
        // Straight at the goal along y = gy at 1 m/s, 0.2 m short of the
        // goal centre at the seventh sample. The real walker goes on past
        // the goal; the simulated one stops at that sample, the first inside
        // the goal disc, as the simulator does.
        let walk = |n: usize| -> Vec<Point> { (0..n).map(|k| [gx - 6.2 + k as f64, gy]).collect() };
        let (real_walk, sim_walk) = (walk(9), walk(7));
        let c = compare_paths(&scenario, &set(&[&real_walk]), &set(&[&sim_walk]), 20).unwrap();
        let p = &c.paths[0];
        assert!(p.frechet_nearest_real < 1e-12 && p.dtw_nearest_real < 1e-12, "{p:?}");
        assert!((p.path_length_ratio - 1.0).abs() < 1e-12);
        assert_eq!(p.time_to_goal, c.real_spread.time_to_goal.map(|s| s.mean));
        assert_eq!(c.learned.mean_speed_ratio, Some(1.0));
        assert_eq!(c.learned.speed_ks_pooled, Some(0.0));
    }

    #[test]
    fn p_is_zero_for_the_same_curve() {
        let f = [0.1, 0.5, 0.2, 0.9];
        let c = FeatureComparison::compute(&f, &f, 3, 10, 0).unwrap();
        assert!(c.p < 1e-12 && c.p_random > 0.0 && c.iteration == 3 && c.features == 4);
    }
}
