//! The report's figures, built from a [`Report`] with the plot module.

use std::path::Path;

use super::reward_map::map_speed;
use super::{Report, ReportError, FIGURES};
use crate::analysis::compare::pooled_speeds;
use crate::analysis::metrics::positions;
use crate::plot::{
    Arena, ArenaPlot, Figure, HeatMap, Histogram, Labels, LineChart, PathGroup, Region, Sample, Segment, Series,
};
use crate::scenario::Scenario;
use crate::trajectory::TrajectorySet;

/// Writes every figure of [`FIGURES`] into `dir`.
pub(super) fn write_all(report: &Report<'_>, dir: &Path) -> Result<(), ReportError> {
    let style = &report.config.style;
    let figures: [Box<dyn Figure>; FIGURES.len()] = [
        Box::new(paths(report)),
        Box::new(gradient(report)),
        Box::new(behaviour(report)),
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
    ArenaPlot {
        labels: Labels::new(format!("Paths on `{}`", r.scenario.name), "x (m)", "y (m)"),
        arena: arena(r.scenario),
        groups: vec![
            group("real", r.real, limit),
            group("Sarsa baseline (greedy)", r.baseline_paths, limit),
            group("IRL (soft policy)", r.irl_paths, limit),
        ],
    }
}

fn per_iteration(report: &Report<'_>, value: impl Fn(&crate::irl::IterationRecord) -> f64) -> Vec<[f64; 2]> {
    report.results.records.iter().map(|r| [f64::from(r.iteration), value(r)]).collect()
}

fn gradient(report: &Report<'_>) -> LineChart {
    let mut chart = LineChart::new(
        Labels::new("IRL convergence: ||f_demo - f_pi||", "iteration", "norm"),
        vec![
            Series::new("||f_demo - f_pi||", per_iteration(report, |r| r.gradient_norm)),
            Series::new("standard error of f_pi", per_iteration(report, |r| r.f_pi_std_error_norm)),
        ],
    );
    chart.markers = true;
    chart
}

fn behaviour(report: &Report<'_>) -> LineChart {
    let route = report.headline.route.as_deref().unwrap_or("none");
    let mut chart = LineChart::new(
        Labels::new("IRL convergence: behaviour of the soft policy", "iteration", "share of rollouts"),
        vec![
            Series::new("success rate", per_iteration(report, |r| r.success_rate)),
            Series::new(format!("route `{route}` to the goal"), per_iteration(report, |r| r.route_share)),
        ],
    );
    chart.markers = true;
    chart
}

fn feature_curves(report: &Report<'_>) -> LineChart {
    let fit = &report.feature_fit;
    LineChart::new(
        Labels::new(
            format!(
                "f_demo and f_pi after Procrustes (iteration {}): P = {:.2e}, P_random = {:.2e}",
                report.features.iteration, report.features.p, report.features.p_random
            ),
            "feature index (standardised)",
            "feature expectation (standardised)",
        ),
        vec![Series::new("f_demo", fit.a_standardised.clone()), Series::new("f_pi (fitted)", fit.b_fitted.clone())],
    )
}

fn reward(report: &Report<'_>) -> HeatMap {
    let speed = map_speed(report.results.model, &report.config.reward_map);
    HeatMap {
        labels: Labels::new(
            format!("Learned reward R_theta, walking towards the goal at {speed:.2} m/s"),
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
        Labels::new("Walking speeds, real vs learned", "speed (m/s)", "density"),
        vec![Sample::new("real", all(r.real)), Sample::new("IRL (soft policy)", all(r.irl_paths))],
        report.config.speed_bins,
    )
}
