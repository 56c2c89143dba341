//! The report's figures, built from a [`Report`] with the plot module.

use std::path::Path;

use super::reward_map::map_speed;
use super::{Report, ReportError, FIGURES};
use crate::actions::SPEED_CHANGES;
use crate::analysis::compare::pooled_speeds;
use crate::analysis::metrics::positions;
use crate::irl::features::RewardFeatures;
use crate::plot::{
    Arena, ArenaPlot, BoxPanel, BoxPlot, Figure, HeatMap, Histogram, Labels, LineChart, PathGroup, Region, Sample,
    Segment, Series, VerticalMarker,
};
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;

/// Legend names of the learned groups, in every figure.
pub(super) const BASELINE: &str = "Sarsa baseline (greedy)";
/// See [`BASELINE`].
pub(super) const IRL: &str = "IRL (soft policy)";

/// Writes every figure of [`FIGURES`] into `dir`.
pub(super) fn write_all(report: &Report<'_>, dir: &Path) -> Result<(), ReportError> {
    let style = &report.config.style;
    let figures: [Box<dyn Figure>; FIGURES.len()] = [
        Box::new(paths(report)),
        Box::new(distributions(report)),
        Box::new(gradient(report)),
        Box::new(behaviour(report)),
        Box::new(baseline_curve(report)),
        Box::new(feature_curves(report)),
        Box::new(reward(report)),
        Box::new(speed_histogram(report)),
    ];
    for (name, figure) in FIGURES.iter().zip(figures) {
        figure.write_svg(&dir.join(name), style)?;
    }
    Ok(())
}

/// Walls, start region and goal of the scenario. A start box is drawn as
/// the disc inscribed in it, a start point as a disc of the body's size.
pub(super) fn arena(scenario: &Scenario) -> Arena {
    use crate::world::spec::Region as Start;
    let walls = scenario.wall_segments().iter().map(|w| Segment { a: w.a, b: w.b, width: w.thickness }).collect();
    let (center, radius) = match scenario.start.region {
        Start::Point { at } => (at, scenario.agent.radius),
        Start::Disc { center, radius } => (center, radius),
        Start::Box { min, max } => {
            ([(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0], (max[0] - min[0]).min(max[1] - min[1]) / 2.0)
        }
    };
    let regions = vec![
        Region { name: "start".into(), center, radius },
        Region { name: "goal".into(), center: scenario.goal.center, radius: scenario.goal.radius },
    ];
    Arena { walls, regions }
}

fn group(name: &str, set: &TrajectorySet, limit: usize) -> PathGroup {
    let shown = set.trajectories.len().min(limit);
    let label = if shown < set.trajectories.len() {
        format!("{name} ({shown} of {})", set.trajectories.len())
    } else {
        format!("{name} ({shown})")
    };
    PathGroup::new(label, set.trajectories.iter().take(limit).map(positions).collect())
}

fn paths(report: &Report<'_>) -> ArenaPlot {
    let r = &report.results;
    let limit = report.config.max_drawn_paths;
    let thin = report.config.learned_line_width;
    ArenaPlot {
        labels: Labels::new(format!("Paths on `{}`", r.scenario.name), "x (m)", "y (m)"),
        arena: arena(r.scenario),
        // The demonstrations first: drawn on top of the learned paths.
        groups: vec![
            group(report.traces.label(), r.real, limit),
            group(BASELINE, r.baseline_paths, limit).with_line_width(thin),
            group(IRL, r.irl_paths, limit).with_line_width(thin),
        ],
    }
}

fn distributions(report: &Report<'_>) -> BoxPlot {
    let names = [report.traces.label(), BASELINE, IRL];
    let panel = |title: &str, y: &str, values: &dyn Fn(&super::PathMeasures) -> Vec<f64>| BoxPanel {
        title: title.into(),
        y: y.into(),
        samples: names.iter().zip(&report.measures).map(|(n, m)| Sample::new(*n, values(m))).collect(),
    };
    BoxPlot {
        title: "Distributions over paths (cut at the goal)".into(),
        panels: vec![
            panel("path length", "m", &|m| m.path_length.clone()),
            panel("time to goal (arrivals)", "s", &|m| m.time_to_goal.clone()),
            panel("smallest wall clearance", "m", &|m| m.min_wall_clearance.clone()),
        ],
        columns: 3,
    }
}

fn per_iteration(report: &Report<'_>, value: impl Fn(&crate::irl::IterationRecord) -> f64) -> Vec<[f64; 2]> {
    report.results.records.iter().map(|r| [f64::from(r.iteration), value(r)]).collect()
}

/// A chart over IRL iterations: whole-number ticks, markers, the best
/// iteration marked.
fn over_iterations(report: &Report<'_>, labels: Labels, series: Vec<Series>) -> LineChart {
    let best = report.headline.best_iteration;
    let mut chart = LineChart::new(labels, series);
    chart.markers = true;
    chart.integer_x = true;
    chart.vertical_markers.push(VerticalMarker { x: f64::from(best), name: format!("best iteration {best}") });
    chart
}

fn gradient(report: &Report<'_>) -> LineChart {
    over_iterations(
        report,
        Labels::new("IRL convergence: ||f_demo - f_pi||", "iteration", "norm"),
        vec![
            Series::new("||f_demo - f_pi||", per_iteration(report, |r| r.gradient_norm)),
            Series::new("standard error of f_pi", per_iteration(report, |r| r.f_pi_std_error_norm)),
        ],
    )
}

fn behaviour(report: &Report<'_>) -> LineChart {
    let route = report.headline.route.as_deref().unwrap_or("none");
    over_iterations(
        report,
        Labels::new("IRL convergence: behaviour of the soft policy", "iteration", "share of rollouts"),
        vec![
            Series::new("success rate", per_iteration(report, |r| r.success_rate)),
            Series::new(format!("route `{route}` to the goal"), per_iteration(report, |r| r.route_share)),
        ],
    )
}

fn baseline_curve(report: &Report<'_>) -> LineChart {
    // Each window is drawn at the number of episodes trained when it ends.
    let at = |f: fn(&crate::learners::CurveWindow) -> f64| {
        report.baseline_curve.iter().map(|w| [(w.first_episode + w.episodes) as f64, f(w)]).collect()
    };
    let window = report.baseline_curve.first().map_or(0, |w| w.episodes);
    let mut chart = LineChart::new(
        Labels::new(
            format!("Sarsa(lambda) baseline: learning curve (windows of {window} episodes)"),
            "episodes trained",
            "share",
        ),
        vec![
            Series::new("success rate (epsilon-greedy episodes)", at(|w| w.success_rate)),
            Series::new("exploration rate epsilon", at(|w| w.epsilon)),
        ],
    );
    chart.integer_x = true;
    chart
}

/// Names of the features after the RBFs (bias, goal, action indicators,
/// wall proximity), with their indices.
pub(super) fn other_features(features: &RewardFeatures) -> Vec<(usize, String)> {
    let rbf = features.prototypes.len();
    (rbf..features.len())
        .map(|i| {
            let name = if features.bias && i == rbf {
                "bias".to_string()
            } else if features.goal_index() == Some(i) {
                "goal".to_string()
            } else if features.wall_index() == Some(i) {
                "wall proximity".to_string()
            } else if features.contact_index() == Some(i) {
                "wall contact".to_string()
            } else if let Some(bands) =
                features.speed_bands.as_ref().filter(|_| features.speed_band_indices().contains(&i))
            {
                let k = i - features.speed_band_indices().start;
                format!("speed band {k} ({:.2} m/s)", bands.centres[k])
            } else {
                // The action indicators: speed changes first, then heading
                // changes, each without "no change".
                let k = i - features.state_len() - usize::from(features.goal);
                if k < SPEED_CHANGES - 1 {
                    format!("action: speed change {k}")
                } else {
                    format!("action: heading change {}", k - (SPEED_CHANGES - 1))
                }
            };
            (i, name)
        })
        .collect()
}

/// A fitted curve back in f_demo's units (undoing f_demo's centring and
/// scaling, which the Procrustes fit applied to both curves): f_demo's
/// points become (i, f_demo_i) again, f_pi's points land where the fit
/// put them relative to those.
pub(super) fn in_demo_units(report: &Report<'_>, points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let fit = &report.feature_fit;
    points.iter().map(|p| [p[0] * fit.a_norm + fit.a_centroid[0], p[1] * fit.a_norm + fit.a_centroid[1]]).collect()
}

fn feature_curves(report: &Report<'_>) -> LineChart {
    let fit = &report.feature_fit;
    let rbf = report.results.model.features.prototypes.len();
    let keep = |points: Vec<[f64; 2]>| points.into_iter().take(rbf).collect::<Vec<_>>();
    let mut chart = LineChart::new(
        Labels::new(
            format!(
                "f_demo and f_pi after Procrustes (iteration {}): P = {:.2e}, P_random = {:.2e}",
                report.features.iteration, report.features.p, report.features.p_random
            ),
            format!("RBF feature index (0..{})", rbf.saturating_sub(1)),
            "feature expectation",
        ),
        vec![
            Series::new("f_demo", keep(in_demo_units(report, &fit.a_standardised))),
            Series::new("f_pi (fitted onto f_demo)", keep(in_demo_units(report, &fit.b_fitted))),
        ],
    );
    chart.markers = true;
    chart.integer_x = true;
    chart
}

fn reward(report: &Report<'_>) -> HeatMap {
    let speed = map_speed(report.results.model, &report.config.reward_map);
    HeatMap {
        labels: Labels::new(
            format!("Learned reward R_theta, walking the demonstrations' way at {speed:.2} m/s"),
            "x (m)",
            "y (m)",
        ),
        grid: report.reward_map.clone(),
        colour_bar: "R_theta".into(),
        arena: arena(report.results.scenario),
    }
}

fn speed_histogram(report: &Report<'_>) -> Histogram {
    let r = &report.results;
    // The speeds of the metrics table: cut at the goal, with its window.
    // That window was checked when the table was computed, so the empty
    // fallback cannot be reached.
    let window = report.irl_vs_real.speed_window;
    let all = |set: &TrajectorySet| pooled_speeds(set, &r.scenario.goal, window).unwrap_or_default();
    Histogram::new(
        Labels::new(format!("Walking speeds, {} vs learned", report.traces.label()), "speed (m/s)", "density"),
        vec![
            Sample::new(report.traces.label(), all(r.real)),
            Sample::new(BASELINE, all(r.baseline_paths)),
            Sample::new(IRL, all(r.irl_paths)),
        ],
        report.config.speed_bins,
    )
}
