//! Learned paths against real ones: every metric of [`super::metrics`] per
//! learned path, the natural spread among the real traces, and the study's
//! feature-curve P against P_random. `pedirl compare` prints and writes
//! what these functions return.

use serde::Serialize;

use super::metrics::{
    discrete_frechet, dtw, ks_statistic, mean, mean_path, min_wall_clearance, path_length_ratio, polyline_length,
    positions, resample_by_arc_length, speeds, time_to_goal, MAX_PATH_POINTS, MIN_PATH_POINTS,
};
use super::procrustes::{feature_curve_fit, procrustes, random_baseline};
use super::AnalysisError;
use crate::geometry::{routes::classify, Point};
use crate::scenario::Scenario;
use crate::trajectory::{Trajectory, TrajectorySet};

/// Points per path after arc-length resampling, by default.
pub const DEFAULT_POINTS: usize = 50;

/// Random vectors averaged for P_random, by default.
pub const DEFAULT_RANDOM_DRAWS: usize = 1000;

/// A trajectory left out of the comparison, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Skipped {
    /// Trajectory id.
    pub id: u64,
    /// Why it could not be measured (too few points, zero length, ...).
    pub reason: String,
}

/// The metrics of one learned path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PathMetrics {
    /// Trajectory id (episode index for rollouts).
    pub id: u64,
    /// Route taken, by the scenario's route gates.
    pub route: Option<String>,
    /// Smallest Procrustes disparity to a real trace.
    pub procrustes_nearest_real: f64,
    /// Id of that real trace.
    pub nearest_real_id: u64,
    /// Procrustes disparity to the point-wise mean of the real traces.
    pub procrustes_mean_real: f64,
    /// Path length, metres.
    pub path_length: f64,
    /// Path length over the mean real path length.
    pub path_length_ratio: f64,
    /// Mean speed, metres per second (None with no time steps).
    pub mean_speed: Option<f64>,
    /// KS statistic of this path's speeds against all real speeds.
    pub speed_ks: Option<f64>,
    /// Time to the goal disc, seconds (None when it never got there).
    pub time_to_goal: Option<f64>,
    /// Smallest body-edge-to-wall distance, metres.
    pub min_wall_clearance: Option<f64>,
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
    /// Mean speed per real trace, metres per second.
    pub mean_speed: Option<Stats>,
    /// Time to goal per real trace that reaches it, seconds.
    pub time_to_goal: Option<Stats>,
    /// Minimum wall clearance per real trace, metres.
    pub min_wall_clearance: Option<Stats>,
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
    /// Mean speed per path.
    pub mean_speed: Option<Stats>,
    /// Speed KS statistic per path.
    pub speed_ks: Option<Stats>,
    /// KS statistic of all learned speeds against all real speeds.
    pub speed_ks_pooled: Option<f64>,
    /// Time to goal.
    pub time_to_goal: Option<Stats>,
    /// Share of learned paths that reach the goal.
    pub goal_share: f64,
    /// Minimum wall clearance.
    pub min_wall_clearance: Option<Stats>,
    /// Fréchet distance to the nearest real trace.
    pub frechet_nearest_real: Option<Stats>,
    /// DTW distance to the nearest real trace.
    pub dtw_nearest_real: Option<Stats>,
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

/// A trajectory ready to compare: its positions, resampled path and speeds.
struct Prepared<'a> {
    trajectory: &'a Trajectory,
    positions: Vec<Point>,
    resampled: Vec<Point>,
    speeds: Vec<f64>,
}

fn prepare(set: &TrajectorySet, points: usize) -> Result<(Vec<Prepared<'_>>, Vec<Skipped>), AnalysisError> {
    // An invalid point count is the caller's error, not one trajectory's.
    if points < MIN_PATH_POINTS {
        return Err(AnalysisError::TooFewPoints {
            what: "arc-length resampling (output)",
            needed: MIN_PATH_POINTS,
            got: points,
        });
    }
    if points > MAX_PATH_POINTS {
        return Err(AnalysisError::TooManyPoints {
            what: "arc-length resampling (--points)",
            limit: MAX_PATH_POINTS,
            got: points,
        });
    }
    let mut kept = Vec::new();
    let mut skipped = Vec::new();
    for t in &set.trajectories {
        let pos = positions(t);
        match resample_by_arc_length(&pos, points) {
            Ok(resampled) => kept.push(Prepared { trajectory: t, speeds: speeds(t), positions: pos, resampled }),
            Err(e) => skipped.push(Skipped { id: t.id, reason: e.to_string() }),
        }
    }
    Ok((kept, skipped))
}

/// Compares every learned path with the real traces in `scenario` (walls,
/// goal and routes), after resampling all paths to `points` points.
pub fn compare_paths(
    scenario: &Scenario,
    real: &TrajectorySet,
    learned: &TrajectorySet,
    points: usize,
) -> Result<PathComparison, AnalysisError> {
    let (real_p, real_skipped) = prepare(real, points)?;
    let (learned_p, learned_skipped) = prepare(learned, points)?;
    if real_p.is_empty() {
        return Err(AnalysisError::Empty { what: "the set of usable real traces" });
    }
    let walls = scenario.wall_segments();
    let radius = scenario.agent.radius;
    let routes = scenario.routes();
    let real_paths: Vec<Vec<Point>> = real_p.iter().map(|r| r.resampled.clone()).collect();
    let mean_real = mean_path(&real_paths)?;
    let real_speeds: Vec<f64> = real_p.iter().flat_map(|r| r.speeds.iter().copied()).collect();
    let real_length = mean(&real_p.iter().map(|r| polyline_length(&r.positions)).collect::<Vec<_>>())
        .ok_or(AnalysisError::Empty { what: "the set of usable real traces" })?;

    let real_spread = real_spread(&real_p, &mean_real, scenario)?;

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
            route: classify(&routes, &l.positions).map(str::to_string),
            procrustes_nearest_real: nearest.0,
            nearest_real_id: nearest.1,
            procrustes_mean_real: procrustes(&mean_real, &l.resampled, false)?.disparity,
            path_length: polyline_length(&l.positions),
            path_length_ratio: path_length_ratio(&l.positions, real_length)?,
            mean_speed: mean(&l.speeds),
            speed_ks: ks_statistic(&l.speeds, &real_speeds).ok(),
            time_to_goal: time_to_goal(l.trajectory, &scenario.goal),
            min_wall_clearance: min_wall_clearance(&l.positions, &walls, radius),
            frechet_nearest_real: frechet,
            dtw_nearest_real: dtw_min,
        });
    }

    let learned_speeds: Vec<f64> = learned_p.iter().flat_map(|l| l.speeds.iter().copied()).collect();
    let learned = LearnedSummary {
        procrustes_nearest_real: Stats::of(paths.iter().map(|p| p.procrustes_nearest_real)),
        procrustes_mean_real: Stats::of(paths.iter().map(|p| p.procrustes_mean_real)),
        path_length_ratio: Stats::of(paths.iter().map(|p| p.path_length_ratio)),
        mean_speed: Stats::of(paths.iter().filter_map(|p| p.mean_speed)),
        speed_ks: Stats::of(paths.iter().filter_map(|p| p.speed_ks)),
        speed_ks_pooled: ks_statistic(&learned_speeds, &real_speeds).ok(),
        time_to_goal: Stats::of(paths.iter().filter_map(|p| p.time_to_goal)),
        goal_share: share(paths.iter().filter(|p| p.time_to_goal.is_some()).count(), paths.len()),
        min_wall_clearance: Stats::of(paths.iter().filter_map(|p| p.min_wall_clearance)),
        frechet_nearest_real: Stats::of(paths.iter().map(|p| p.frechet_nearest_real)),
        dtw_nearest_real: Stats::of(paths.iter().map(|p| p.dtw_nearest_real)),
    };
    let real_routes: Vec<Option<&str>> = real_p.iter().map(|r| classify(&routes, &r.positions)).collect();
    let route_shares = route_shares(&real_routes, &paths, &routes);

    Ok(PathComparison {
        points,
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

fn share(count: usize, total: usize) -> f64 {
    if total == 0 {
        0.0
    } else {
        count as f64 / total as f64
    }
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

fn real_spread(real: &[Prepared<'_>], mean_real: &[Point], scenario: &Scenario) -> Result<RealSpread, AnalysisError> {
    let n = real.len();
    let mut nearest = vec![f64::INFINITY; n];
    let mut pairwise = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            let d = procrustes(&real[i].resampled, &real[j].resampled, false)?.disparity;
            pairwise.push(d);
            nearest[i] = nearest[i].min(d);
            nearest[j] = nearest[j].min(d);
        }
    }
    let to_mean = real
        .iter()
        .map(|r| procrustes(mean_real, &r.resampled, false).map(|f| f.disparity))
        .collect::<Result<Vec<_>, _>>()?;
    let walls = scenario.wall_segments();
    Ok(RealSpread {
        procrustes_nearest_other: Stats::of(nearest),
        procrustes_pairwise: Stats::of(pairwise),
        procrustes_to_mean: Stats::of(to_mean),
        path_length: Stats::of(real.iter().map(|r| polyline_length(&r.positions))),
        mean_speed: Stats::of(real.iter().filter_map(|r| mean(&r.speeds))),
        time_to_goal: Stats::of(real.iter().filter_map(|r| time_to_goal(r.trajectory, &scenario.goal))),
        min_wall_clearance: Stats::of(
            real.iter().filter_map(|r| min_wall_clearance(&r.positions, &walls, scenario.agent.radius)),
        ),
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
        // Mean real length is 2 m, the bent path is 2 m long; 1 m/s.
        assert_eq!(p.path_length_ratio, 1.0);
        assert_eq!(p.mean_speed, Some(1.0));
        assert_eq!(p.speed_ks, Some(0.0));
        assert!(compare_paths(&scenario, &real, &learned, 1).is_err());
    }

    #[test]
    fn p_is_zero_for_the_same_curve() {
        let f = [0.1, 0.5, 0.2, 0.9];
        let c = FeatureComparison::compute(&f, &f, 3, 10, 0).unwrap();
        assert!(c.p < 1e-12 && c.p_random > 0.0 && c.iteration == 3 && c.features == 4);
    }
}
