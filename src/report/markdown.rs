//! `report.md`: headline numbers, figures with captions, metrics table.

use std::fmt::Write;

use super::reward_map::map_speed;
use super::Report;
use crate::analysis::compare::{PathComparison, Stats};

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

/// Rows of the metrics table: name, baseline, IRL, real.
fn metric_rows(baseline: &PathComparison, irl: &PathComparison) -> Vec<[String; 4]> {
    let real = &irl.real_spread;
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
            "Procrustes to nearest real (real: nearest other)",
            &|c| c.learned.procrustes_nearest_real,
            real.procrustes_nearest_other,
        ),
        both("Procrustes to mean real path", &|c| c.learned.procrustes_mean_real, real.procrustes_to_mean),
        both("path length ratio (to mean real)", &|c| c.learned.path_length_ratio, real.path_length_ratio),
        both("mean speed (m/s)", &|c| c.learned.mean_speed, real.mean_speed),
        row(
            "mean speed ratio, pooled (real: one half over the other)",
            baseline.learned.mean_speed_ratio.map_or("-".into(), number),
            irl.learned.mean_speed_ratio.map_or("-".into(), number),
            real.mean_speed_ratio_halves.map_or("-".into(), number),
        ),
        row(
            "speed KS vs real, pooled (real: one half vs the other)",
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
        both(
            "Frechet to nearest real (m) (real: nearest other)",
            &|c| c.learned.frechet_nearest_real,
            real.frechet_nearest_other,
        ),
        both("DTW to nearest real (m) (real: nearest other)", &|c| c.learned.dtw_nearest_real, real.dtw_nearest_other),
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
        "the highest walk score against the held-out demonstrations: the share of rollouts arriving by the \
         demonstrated route times the agreement of their path length"
            .to_string()
    } else {
        format!("highest share of rollouts on the demonstrated route `{route}` to the goal")
    };
    let _ = writeln!(
        s,
        "{} real traces (after the scenario's demonstration selection), {} IRL iterations, best iteration {} \
         ({criterion}). The Sarsa(lambda) baseline acts greedily, the IRL pedestrian with its soft policy; both \
         are rolled out from the same {} start draws.\n",
        r.real.trajectories.len(),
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
        "| path Procrustes to nearest real trace (mean) | {} | {} |",
        opt(h.procrustes_baseline_vs_real),
        opt(h.procrustes_irl_vs_real)
    );
    let _ = writeln!(
        s,
        "\nReal traces to their nearest other real trace: {} (the natural spread). \
         Feature expectations of iteration {}: P = {} against P_random = {} (mean of {} random vectors); \
         iteration 0, before any learning, already has P = {}.\n",
        opt(h.procrustes_real_vs_real),
        h.best_iteration,
        number(h.p),
        number(h.p_random),
        report.features.random_draws,
        opt(h.p_iteration_0)
    );

    let _ = writeln!(s, "## Paths\n\n![paths](figures/paths.svg)\n");
    let _ = writeln!(
        s,
        "Walls in black, start and goal discs; real traces, the baseline's greedy rollouts and the IRL soft-policy \
         rollouts drawn translucent on top of each other (at most {} per group).\n",
        report.config.max_drawn_paths
    );
    let _ = writeln!(s, "## IRL convergence\n\n![gradient](figures/convergence-gradient.svg)\n");
    let _ = writeln!(
        s,
        "||f_demo - f_pi|| per iteration (the gradient of the reward weights) with the Monte-Carlo standard error \
         of f_pi.\n\n![behaviour](figures/convergence-behaviour.svg)\n"
    );
    let _ =
        writeln!(s, "Share of the iteration's rollouts that reach the goal, and that take route `{route}` to it.\n");
    let _ = writeln!(s, "## Feature expectations after Procrustes\n\n![feature curves](figures/feature-curves.svg)\n");
    let _ = writeln!(
        s,
        "f_demo and the best iteration's f_pi drawn as curves (point i is (i, f_i)), centred and scaled to unit \
         norm, f_pi rotated and scaled onto f_demo without reflection (the reference study's Figure 7). \
         Their disparity is P = {}.\n",
        number(h.p)
    );
    let _ = writeln!(s, "## Learned reward\n\n![reward](figures/reward.svg)\n");
    let _ = writeln!(
        s,
        "R_theta of the best iteration (bias feature included, goal bonus {} and learned goal reward not shown) at \
         the centre of every {} m cell, for an agent there walking at {:.2} m/s (the demonstrations' mean speed \
         unless set) with its heading straight at the goal centre and keeping both (action features at their \
         reference 0), sensed as the simulator senses it. Grey cells: the body would overlap a wall.\n",
        r.reward.goal_bonus,
        report.config.reward_map.cell,
        map_speed(r.model, &report.config.reward_map)
    );
    let _ = writeln!(s, "## Speeds\n\n![speeds](figures/speeds.svg)\n");
    let _ = writeln!(
        s,
        "Individual speeds (PedPy's definition, paths cut at the goal) of the real traces and of the IRL rollouts, as densities on shared bins.\n"
    );
    let _ = writeln!(s, "## Metrics\n");
    let _ = writeln!(
        s,
        "Means over paths (see docs/analysis.md for each metric; paths cut at the goal, resampled to {} points).\n",
        report.config.analysis.points
    );
    let _ = writeln!(s, "| metric | Sarsa baseline | IRL | real |\n|---|---|---|---|");
    for row in metric_rows(&report.baseline_vs_real, &report.irl_vs_real) {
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
    let _ = writeln!(s, "\nRoutes taken (with or without reaching the goal):\n\n| route | Sarsa baseline | IRL | real |\n|---|---|---|---|");
    for line in routes {
        let _ = writeln!(s, "{line}");
    }
    s
}
