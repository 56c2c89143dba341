//! `report.md`: headline numbers, figures with captions, metrics table.

use std::fmt::Write;

use super::figures::{in_demo_units, other_features};
use super::reward_map::map_speed;
use super::{Report, TraceKind};
use crate::analysis::compare::{PathComparison, Stats};
use crate::irl::TieBreak;
use crate::study::{Criterion, FidelityCriteria, FidelityMeasures, FidelityOutcome};
use crate::world::{LaneModel, LaneSensing, PaceModel, PaceSensing};

/// A metric for a table: four decimals, or scientific notation for the
/// small values Procrustes disparities often are (which four decimals
/// would show as 0).
pub fn number(v: f64) -> String {
    const SMALL: f64 = 1e-3;
    if v != 0.0 && v.abs() < SMALL {
        format!("{v:.2e}")
    } else {
        format!("{v:.4}")
    }
}

fn mean(stats: Option<Stats>) -> String {
    stats.map_or("-".to_string(), |s| number(s.mean))
}

fn percent(v: f64) -> String {
    format!("{:.0}%", 100.0 * v)
}

/// A share near 100% with one decimal (99.6% is not 100%).
fn percent_tenths(v: f64) -> String {
    format!("{:.1}%", 100.0 * v)
}

/// A share with one decimal, or "-" where it was not measured.
pub fn share_or_dash(v: Option<f64>) -> String {
    v.map_or("-".to_string(), percent_tenths)
}

/// Rows of the metrics table: name, baseline, IRL, demonstrations (named
/// by their kind).
fn metric_rows(baseline: &PathComparison, irl: &PathComparison, kind: TraceKind) -> Vec<[String; 4]> {
    let real = &irl.real_spread;
    let k = kind.label();
    let row = |name: &str, b: String, i: String, r: String| [name.to_string(), b, i, r];
    let both = |name: &str, f: &dyn Fn(&PathComparison) -> Option<Stats>, r: Option<Stats>| {
        row(name, mean(f(baseline)), mean(f(irl)), mean(r))
    };
    vec![
        row(
            "paths compared",
            baseline.learned_paths.to_string(),
            irl.learned_paths.to_string(),
            irl.real_traces.to_string(),
        ),
        both(
            &format!("Procrustes to nearest {k} ({k}: nearest other)"),
            &|c| c.learned.procrustes_nearest_real,
            real.procrustes_nearest_other,
        ),
        both(&format!("Procrustes to mean {k} path"), &|c| c.learned.procrustes_mean_real, real.procrustes_to_mean),
        both(&format!("path length ratio (to mean {k})"), &|c| c.learned.path_length_ratio, real.path_length_ratio),
        both("mean speed (m/s)", &|c| c.learned.mean_speed, real.mean_speed),
        row(
            &format!("mean speed ratio, pooled ({k}: one half over the other)"),
            baseline.learned.mean_speed_ratio.map_or("-".into(), number),
            irl.learned.mean_speed_ratio.map_or("-".into(), number),
            real.mean_speed_ratio_halves.map_or("-".into(), number),
        ),
        row(
            &format!("speed KS vs {k}, pooled ({k}: one half vs the other)"),
            baseline.learned.speed_ks_pooled.map_or("-".into(), number),
            irl.learned.speed_ks_pooled.map_or("-".into(), number),
            real.speed_ks_halves.map_or("-".into(), number),
        ),
        both("time to goal (s)", &|c| c.learned.time_to_goal, real.time_to_goal),
        row(
            "reached the goal",
            percent(baseline.learned.goal_share),
            percent(irl.learned.goal_share),
            percent(real.goal_share),
        ),
        both("min wall clearance (m)", &|c| c.learned.min_wall_clearance, real.min_wall_clearance),
        row(
            "samples clear of walls (clearance >= 0)",
            baseline.learned.clear_sample_share.map_or("-".into(), percent_tenths),
            irl.learned.clear_sample_share.map_or("-".into(), percent_tenths),
            real.clear_sample_share.map_or("-".into(), percent_tenths),
        ),
        row(
            &format!("wall clearance KS vs {k}, pooled ({k}: one half vs the other)"),
            baseline.learned.clearance_ks_pooled.map_or("-".into(), number),
            irl.learned.clearance_ks_pooled.map_or("-".into(), number),
            real.clearance_ks_halves.map_or("-".into(), number),
        ),
        row(
            &format!("shape energy distance vs {k} ({k}: one half vs the other)"),
            baseline.learned.shape_energy.map_or("-".into(), number),
            irl.learned.shape_energy.map_or("-".into(), number),
            real.shape_energy_halves.map_or("-".into(), number),
        ),
        row(
            &format!("paths unlike any {k} walk ({k}: one half against the other)"),
            share_or_dash(baseline.learned.unlike_any_real_share),
            share_or_dash(irl.learned.unlike_any_real_share),
            share_or_dash(real.unlike_any_share_halves),
        ),
        both(
            &format!("Frechet to nearest {k} (m) ({k}: nearest other)"),
            &|c| c.learned.frechet_nearest_real,
            real.frechet_nearest_other,
        ),
        both(
            &format!("DTW to nearest {k} (m) ({k}: nearest other)"),
            &|c| c.learned.dtw_nearest_real,
            real.dtw_nearest_other,
        ),
    ]
}

/// The whole page.
pub(super) fn render(report: &Report<'_>) -> String {
    let r = &report.results;
    let h = &report.headline;
    let route = h.route.as_deref().unwrap_or("none");
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(s, "# IRL study report: `{}`\n", r.scenario.name);
    let criterion = if h.log_likelihood_irl.is_some() {
        let irl = r.irl_config;
        let walls = if irl.walk_score_walls { " times the share of their steps clear of walls" } else { "" };
        let speeds = if irl.walk_score_speed { " times one minus the KS statistic of their speeds" } else { "" };
        let tolerance = r.pick_tolerance.unwrap_or(irl.walk_score_tolerance);
        let ties = if tolerance > 0.0 {
            let breaker = match irl.walk_score_tie_break {
                TieBreak::Likelihood => "the held-out log-likelihood",
                TieBreak::PathShape => {
                    "the rollouts' path shape (mean Procrustes distance to the nearest held-out demonstration)"
                }
                TieBreak::SpeedKs => "the rollouts' speeds (KS statistic against the held-out demonstrations' speeds)",
            };
            let within = if tolerance > irl.walk_score_tolerance {
                format!(
                    "{tolerance:.4} (the relative standard error of the held-out demonstrations' mean path length, \
                     larger than `walk_score_tolerance` = {})",
                    irl.walk_score_tolerance
                )
            } else {
                tolerance.to_string()
            };
            format!("; walk scores within {within} of the highest count as a tie, which {breaker} breaks")
        } else {
            String::new()
        };
        let window = match irl.walk_score_window {
            1 => String::new(),
            n => format!(", averaged over the {n} iterations ending at each"),
        };
        format!(
            "the highest walk score against the held-out demonstrations: the share of rollouts arriving by the \
             demonstrated route times the agreement of their path length{walls}{speeds}{window}{ties}"
        )
    } else {
        format!("highest share of rollouts on the demonstrated route `{route}` to the goal")
    };
    let kind = report.traces;
    let k = kind.label();
    let provenance = match kind {
        TraceKind::Real => "",
        TraceKind::Synthetic => {
            " **The demonstrations are synthetic**: generated by `pedirl demos synth` (their recorded source), \
             no person walked them; the comparison below is with them, not with real pedestrians."
        }
        TraceKind::Mixed => {
            " **Some demonstrations are synthetic** (generated by `pedirl demos synth`, by their recorded source), \
             the others real."
        }
    };
    let _ = writeln!(
        s,
        "{} {} (after the scenario's demonstration selection), {} IRL iterations, best iteration {} \
         ({criterion}). The Sarsa(lambda) baseline acts greedily, the IRL pedestrian with its soft policy; both \
         are rolled out from the same {} start draws.{provenance}\n",
        r.real.trajectories.len(),
        kind.traces(),
        r.records.len(),
        h.best_iteration,
        r.baseline.episodes
    );
    let _ = writeln!(s, "## Did IRL learn?\n");
    let nats = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    match (h.irl_learned, r.fidelity) {
        (Some(learned), Some(f)) => {
            let reference = f.baseline.map_or(f.uniform, |b| b.per_step.max(f.uniform));
            let gain = f.irl_calibrated.or(f.irl).map_or(0.0, |l| l.per_step - reference);
            let verdict = if learned {
                format!(
                    "**Yes, by {gain:.3} nats per step**: the learned values, at the temperature calibrated on the \
                     fitted demonstrations, explain the held-out demonstrations' actions better than uniform \
                     choice, the goal-rewarded baseline and its own first iteration. \
                     It reaches the goal in {} of fresh rollouts (the baseline {}).",
                    percent(h.success_irl),
                    percent(h.success_baseline)
                )
            } else if f.best_is_iteration_0 {
                format!(
                    "**No**: the best iteration is iteration 0 (theta = 0), before any step towards the \
                     demonstrations; treat the numbers below as those of a policy that did not learn from them. It \
                     reaches the goal in {} of fresh rollouts (the baseline {}).",
                    percent(h.success_irl),
                    percent(h.success_baseline)
                )
            } else {
                format!(
                    "**No**: the learned policy does not explain the held-out demonstrations' actions better than \
                     uniform choice, the goal-rewarded baseline and its own first iteration ({gain:.3} nats per step \
                     against the better of uniform and baseline); treat the numbers below as those of a policy that \
                     did not learn from the demonstrations. It reaches the goal in {} of fresh rollouts (the \
                     baseline {}).",
                    percent(h.success_irl),
                    percent(h.success_baseline)
                )
            };
            let _ = writeln!(s, "{verdict}\n");
            let _ = writeln!(
                s,
                "| log-likelihood per step of {} held-out demonstrations ({} steps), nats | value |\n|---|---|",
                f.held_out_demonstrations, f.held_out_steps
            );
            let _ = writeln!(
                s,
                "| IRL, best iteration (T = {}) | {} |",
                f.irl.map_or(0.0, |l| l.temperature),
                nats(h.log_likelihood_irl)
            );
            let _ = writeln!(
                s,
                "| IRL, best iteration at the temperature calibrated on the fitted demonstrations (T = {}) | {} |",
                f.irl_calibrated.map_or(0.0, |l| l.temperature),
                nats(h.log_likelihood_irl_calibrated)
            );
            let _ = writeln!(s, "| IRL, iteration 0 (theta = 0) | {} |", nats(f.irl_iteration_0));
            let _ = writeln!(
                s,
                "| Sarsa baseline at its best temperature (T = {}) | {} |",
                f.baseline.map_or(0.0, |l| l.temperature),
                nats(h.log_likelihood_baseline)
            );
            let _ = writeln!(s, "| uniform choice (-ln 81) | {} |\n", nats(h.log_likelihood_uniform));
            let _ = writeln!(
                s,
                "This is one hold-out drawn with the seed; `pedirl crossval` holds every demonstration out once \
                 (k folds) and pools the likelihoods.\n"
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "No demonstrations were held out of the fit (`holdout = 0`), so there is no evidence either way; \
                 the route share and P below are measured on the loop's own terms.\n"
            );
        }
    }
    let _ = writeln!(s, "## Headline\n");
    let _ = writeln!(s, "| | Sarsa baseline | IRL |\n|---|---|---|");
    let _ = writeln!(
        s,
        "| route `{route}` to the goal | {} | {} |",
        percent(h.route_share_baseline),
        percent(h.route_share_irl)
    );
    let _ =
        writeln!(s, "| success (reached the goal) | {} | {} |", percent(h.success_baseline), percent(h.success_irl));
    let opt = |v: Option<f64>| v.map_or("-".to_string(), number);
    let _ = writeln!(
        s,
        "| path Procrustes to nearest {k} trace (mean) | {} | {} |",
        opt(h.procrustes_baseline_vs_real),
        opt(h.procrustes_irl_vs_real)
    );
    let _ = writeln!(
        s,
        "| paths unlike any {k} walk (share) | {} | {} |",
        share_or_dash(h.unlike_any_real_baseline),
        share_or_dash(h.unlike_any_real_irl)
    );
    let _ = writeln!(
        s,
        "\nThe {} to their nearest other one: {} (the natural spread). \
         Feature expectations of iteration {}: P = {} against P_random = {} (mean of {} random vectors); \
         iteration 0, before any learning, already has P = {}.\n",
        kind.traces(),
        opt(h.procrustes_real_vs_real),
        h.best_iteration,
        number(h.p),
        number(h.p_random),
        report.features.random_draws,
        opt(h.p_iteration_0)
    );

    let paths = FidelityMeasures::of(&report.irl_vs_real);
    let outcome = FidelityOutcome {
        success: h.success_irl,
        route: h.route.as_ref().map(|_| h.route_share_irl),
        paths: &paths,
        procrustes: h.procrustes_irl_vs_real,
        procrustes_baseline: h.procrustes_baseline_vs_real,
    };
    let criteria = FidelityCriteria::default();
    let failed = criteria.failed(&outcome);
    let verdict = if failed.is_empty() {
        "**meets every one**".to_string()
    } else {
        let names: Vec<&str> = failed.iter().map(|c| c.name()).collect();
        let missed: Vec<String> = failed
            .iter()
            .map(|&c| missed_by(c, &outcome, report.irl_vs_real.real_spread.speed_ks_halves, kind.traces()))
            .collect();
        format!("**misses {} of {}: {}** ({})", failed.len(), Criterion::ALL.len(), names.join(", "), missed.join("; "))
    };
    let _ = writeln!(
        s,
        "Fidelity criteria: the IRL pedestrian {verdict}. The criteria: {}; measured against the {} as in the \
         metrics table.\n",
        criteria.description(),
        kind.traces()
    );
    let _ = writeln!(s, "## Paths\n\n![paths](figures/paths.svg)\n");
    let _ = writeln!(
        s,
        "Walls in black, drawn as the capsules the physics uses (thickness and round ends); the start region \
         (purple) and the goal disc (red). The {} are drawn on top, the baseline's greedy rollouts and the IRL \
         soft-policy rollouts below them in thinner lines (at most {} per group, all translucent).\n",
        kind.traces(),
        report.config.max_drawn_paths
    );
    let _ = writeln!(s, "## Distributions\n\n![distributions](figures/distributions.svg)\n");
    let _ = writeln!(
        s,
        "Path length, time to the goal (of the paths that reach it) and smallest wall clearance (body edge to \
         wall surface) of every path, cut at the goal: boxes span the quartiles, the bar is the median, whiskers \
         reach the furthest value within 1.5 interquartile ranges, dots lie beyond; n under each box. The metrics \
         table gives their means.\n"
    );
    let _ = writeln!(s, "## IRL convergence\n\n![gradient](figures/convergence-gradient.svg)\n");
    let _ = writeln!(
        s,
        "||f_demo - f_pi|| per iteration (the gradient of the reward weights) with the Monte-Carlo standard error \
         of f_pi; the dashed line marks the best iteration ({}).\n\n![behaviour](figures/convergence-behaviour.svg)\n",
        h.best_iteration
    );
    let _ = writeln!(
        s,
        "Share of the iteration's rollouts that reach the goal, and that take route `{route}` to it; the dashed \
         line marks the best iteration.\n"
    );
    let _ = writeln!(s, "## Baseline learning\n\n![baseline curve](figures/baseline-curve.svg)\n");
    let _ = writeln!(
        s,
        "The Sarsa(lambda) baseline's training (its `curve.csv`): the share of each window's episodes that reach \
         the goal while exploring (epsilon-greedy), and the exploration rate at the window's end. Its greedy \
         rollouts above reach the goal in {}.\n",
        percent(h.success_baseline)
    );
    let _ = writeln!(s, "## Feature expectations after Procrustes\n\n![feature curves](figures/feature-curves.svg)\n");
    let others = other_features(&r.model.features);
    let _ = writeln!(
        s,
        "f_demo and the best iteration's f_pi drawn as curves (point i is (i, f_i)), f_pi rotated and scaled onto \
         f_demo without reflection (the reference study's Figure 7; P = {} is the disparity of the whole vectors). \
         Drawn in f_demo's units (the fit's centring and scaling of f_demo undone), and only the {} RBF features: \
         the {} features after them are on another scale (the bias feature is the discounted episode length), so \
         they would squeeze the RBF curve flat; they are listed here instead.\n",
        number(h.p),
        r.model.features.prototypes.len(),
        others.len()
    );
    if !others.is_empty() {
        let demo = in_demo_units(report, &report.feature_fit.a_standardised);
        let fitted = in_demo_units(report, &report.feature_fit.b_fitted);
        let _ = writeln!(s, "| feature | index | f_demo | f_pi | f_pi fitted onto f_demo |\n|---|---|---|---|---|");
        for (i, name) in &others {
            let value = |points: &[[f64; 2]]| points.get(*i).map_or("-".to_string(), |p| number(p[1]));
            let raw = report.f_pi.get(*i).map_or("-".to_string(), |v| number(*v));
            let _ = writeln!(s, "| {name} | {i} | {} | {raw} | {} |", value(&demo), value(&fitted));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Learned reward\n\n![reward](figures/reward.svg)\n");
    let _ = writeln!(
        s,
        "R_theta of the best iteration (bias feature included, goal bonus {} and learned goal reward not shown) at \
         the centre of every {} m cell, for an agent there walking at {:.2} m/s (the demonstrations' mean speed \
         unless set) **in the demonstrations' direction of travel at that place** (the mean direction of their \
         steps in the cell, or in the nearest cell they cross), keeping speed and heading (action features at \
         their reference 0), sensed as the simulator senses it. Grey cells have no value: the body would overlap \
         a wall there, or no walker gets there (outside the walls).\n",
        r.reward.goal_bonus,
        report.config.reward_map.cell,
        map_speed(r.model, &report.config.reward_map)
    );
    let _ = writeln!(s, "## Speeds\n\n![speeds](figures/speeds.svg)\n");
    let _ = writeln!(
        s,
        "Individual speeds (PedPy's definition, paths cut at the goal) of the {}, the baseline's and the IRL \
         rollouts, as densities on shared bins.\n",
        kind.traces()
    );
    if let Some(pace) = &r.model.pace {
        let line = if pace.line.slope == 0.0 {
            "not from their entry speed (no significant slope)".to_string()
        } else {
            format!("{} m/s of pace per m/s of entry speed, plus a demonstrated residual", number(pace.line.slope))
        };
        let sensing = match pace.sensing {
            PaceSensing::Speed => format!(
                "each senses their speed times {:.2} m/s (the mean demonstrated pace) over their own",
                pace.reference()
            ),
            PaceSensing::SpeedAndDimension => format!(
                "each senses their speed times {:.2} m/s (the mean demonstrated pace) over their own, and the \
                 learned Q-function their pace as a state dimension (`irl.pace_sensing = \"speed_and_dimension\"`)",
                pace.reference()
            ),
            PaceSensing::Dimension => "each senses their plain speed and their pace as a state dimension of the \
                                       reward and the Q-function (`irl.pace_sensing = \"dimension\"`)"
                .to_string(),
            PaceSensing::RewardDimension => "each senses their plain speed and their pace as a state dimension of the \
                                             reward (`irl.pace_sensing = \"reward_dimension\"`)"
                .to_string(),
        };
        let sensing = if pace.share == PaceModel::FULL_SHARE {
            sensing
        } else {
            format!(
                "{sensing}, their pace taken as {:.2} m/s plus {} of its difference from it (`irl.pace_share`)",
                pace.reference(),
                pace.share
            )
        };
        let _ = writeln!(
            s,
            "Walkers keep a pace (`irl.pace`, docs/irl.md \"Tried: a pace per walker\"): {sensing}; simulated walkers \
             draw theirs within {:.2}-{:.2} m/s, {line}.\n",
            pace.line.range[0], pace.line.range[1]
        );
        if let Some(lane) = &pace.lane {
            let _ = writeln!(s, "{}\n", lane_line(lane));
        }
        if let Some(destination) = &pace.destination {
            let place = if destination.beyond == 0.0 {
                "where it entered the goal".to_string()
            } else {
                format!("{} m past where it entered the goal (`irl.destination_beyond`)", destination.beyond)
            };
            let _ = writeln!(
                s,
                "Walkers head for a destination of their own (`irl.destination_neighbours`, docs/irl.md \"Tried: a \
                 destination per walker\"): each demonstration senses the goal line towards {place}; a simulated \
                 walker towards the end of the walk of one of the {} of the {} demonstrated states nearest to their \
                 start.\n",
                destination.neighbours,
                destination.places.len()
            );
        }
    }
    let _ = writeln!(s, "## Metrics\n");
    let _ = writeln!(
        s,
        "Means over paths (see docs/analysis.md for each metric; paths cut at the goal, resampled to {} points).\n",
        report.config.analysis.points
    );
    let _ = writeln!(s, "| metric | Sarsa baseline | IRL | {k} |\n|---|---|---|---|");
    for row in metric_rows(&report.baseline_vs_real, &report.irl_vs_real, kind) {
        let _ = writeln!(s, "| {} |", row.join(" | "));
    }
    let routes: Vec<String> = report
        .irl_vs_real
        .routes
        .iter()
        .map(|share| {
            let baseline =
                report.baseline_vs_real.routes.iter().find(|b| b.route == share.route).map_or(0.0, |b| b.learned);
            format!(
                "| `{}` | {} | {} | {} |",
                share.route,
                percent(baseline),
                percent(share.learned),
                percent(share.real)
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "\nRoutes taken (with or without reaching the goal):\n\n| route | Sarsa baseline | IRL | {k} |\n|---|---|---|---|"
    );
    for line in routes {
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The report's line on the walkers' lanes (`irl.lane`).
fn lane_line(lane: &LaneModel) -> String {
    let reference = lane.line.reference;
    let sensing = match lane.sensing {
        LaneSensing::Scale => {
            format!("each senses the walls' distances times {reference:.2} m (the mean kept clearance) over their own")
        }
        LaneSensing::Offset => format!(
            "each senses the walls plainly and the nearest one's distance minus their own clearance as a state \
             dimension (`irl.lane_sensing = \"offset\"`; mean kept clearance {reference:.2} m)"
        ),
    };
    let sensing = if lane.share == LaneModel::FULL_SHARE {
        sensing
    } else {
        format!(
            "{sensing}, their clearance taken as {reference:.2} m plus {} of its difference from it (`irl.lane_share`)",
            lane.share
        )
    };
    let line = if lane.line.slope == 0.0 {
        "not from their entry clearance (no significant slope)".to_string()
    } else {
        format!(
            "{} m of kept clearance per m of entry clearance, plus a demonstrated residual",
            number(lane.line.slope)
        )
    };
    format!(
        "Walkers keep a lane (`irl.lane`, docs/irl.md \"Tried: a lane per walker\"): {sensing}; simulated walkers draw \
         the clearance they keep (body edge to the nearest wall) within {:.2}-{:.2} m, {line}.",
        lane.line.range[0], lane.line.range[1]
    )
}

/// What a missed criterion measured, for the report's criteria line; the
/// speed KS with the real walkers' own (`speed_ks_halves`: two halves of
/// them against each other), since that criterion's line is fixed while
/// the walkers' spread is not.
fn missed_by(
    criterion: Criterion,
    outcome: &FidelityOutcome<'_>,
    speed_ks_halves: Option<f64>,
    traces: &str,
) -> String {
    let or_dash = |v: Option<f64>, f: fn(f64) -> String| v.map_or("-".to_string(), f);
    let paths = outcome.paths;
    match criterion {
        Criterion::Arrival => format!("{} arrive", percent_tenths(outcome.success)),
        Criterion::Route => format!("{} by the route", share_or_dash(outcome.route)),
        Criterion::Length => format!("length ratio {}", or_dash(paths.length_ratio, number)),
        Criterion::Speed => format!("speed ratio {}", or_dash(paths.speed_ratio, number)),
        Criterion::Time => format!("time ratio {}", or_dash(paths.time_ratio, number)),
        Criterion::SpeedKs => {
            let ks = or_dash(paths.speed_ks, three_decimals);
            match speed_ks_halves {
                Some(halves) => format!("speed KS {ks}, where two halves of the {traces} differ by {halves:.3}"),
                None => format!("speed KS {ks}"),
            }
        }
        Criterion::Walls => format!("{} of the steps clear of walls", share_or_dash(paths.clear_steps)),
        Criterion::Shape => format!(
            "Procrustes {} against the baseline's {}",
            or_dash(outcome.procrustes, three_digits),
            or_dash(outcome.procrustes_baseline, three_digits)
        ),
    }
}

fn three_decimals(v: f64) -> String {
    format!("{v:.3}")
}

/// Three significant digits: two disparities that are near (a missed
/// shape is often a near tie) stay told apart.
fn three_digits(v: f64) -> String {
    format!("{v:.2e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missed_criterion_names_what_it_measured() {
        let paths = FidelityMeasures {
            length_ratio: Some(1.2),
            speed_ratio: Some(0.85),
            time_ratio: Some(1.3),
            speed_ks: Some(0.23011),
            min_clearance: Some(-0.01),
            clear_steps: Some(0.9849),
            clearance_ks: None,
            shape_energy: None,
            unlike_any_real: None,
        };
        let outcome = FidelityOutcome {
            success: 0.975,
            route: Some(0.9),
            paths: &paths,
            procrustes: Some(3.541e-3),
            procrustes_baseline: Some(3.478e-3),
        };
        let failed = FidelityCriteria::default().failed(&outcome);
        assert_eq!(failed, Criterion::ALL.to_vec(), "every criterion missed");
        let said: Vec<String> =
            failed.iter().map(|&c| missed_by(c, &outcome, Some(0.31784), "synthetic walks")).collect();
        assert_eq!(
            said,
            [
                "97.5% arrive",
                "90.0% by the route",
                "length ratio 1.2000",
                "speed ratio 0.8500",
                "time ratio 1.3000",
                "speed KS 0.230, where two halves of the synthetic walks differ by 0.318",
                "98.5% of the steps clear of walls",
                "Procrustes 3.54e-3 against the baseline's 3.48e-3",
            ]
        );
        assert_eq!(missed_by(Criterion::SpeedKs, &outcome, None, "real traces"), "speed KS 0.230");
        let unmeasured = FidelityOutcome { route: None, procrustes: None, ..outcome };
        assert_eq!(missed_by(Criterion::Route, &unmeasured, None, "real traces"), "- by the route");
        assert_eq!(
            missed_by(Criterion::Shape, &unmeasured, None, "real traces"),
            "Procrustes - against the baseline's 3.48e-3"
        );
    }
}
