//! What an IRL run measures: one record per iteration, the best
//! iteration, and the run's summary.

use serde::{Deserialize, Serialize};

use super::config::{IrlConfig, TieBreak};
#[cfg(doc)]
use crate::analysis::{shape::NearestShape, speeds::SpeedReference};

/// What one iteration measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration index, from 0.
    pub iteration: u32,
    /// Learning rate used for this iteration's step.
    pub learning_rate: f64,
    /// Soft Q-learning episodes run (fewer than the budget when the stop
    /// rule ended the run).
    pub episodes: u64,
    /// Environment steps of the Soft Q-learning.
    pub train_steps: u64,
    /// ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Norm of f_pi's standard error (Monte-Carlo noise).
    pub f_pi_std_error_norm: f64,
    /// Share of rollouts that reached the goal.
    pub success_rate: f64,
    /// Share of rollouts that took the demonstrated route and reached the
    /// goal ("rational" trajectories in the reference study's sense).
    pub route_share: f64,
    /// Mean wall-contact steps per rollout.
    pub mean_wall_contacts: f64,
    /// Mean path length of successful rollouts, metres.
    pub mean_path_length: f64,
    /// ||theta|| used in this iteration.
    pub theta_norm: f64,
    /// Wall time of the iteration, seconds.
    pub wall_time_s: f64,
    /// theta used in this iteration.
    pub theta: Vec<f64>,
    /// f_pi of this iteration.
    pub f_pi: Vec<f64>,
    /// Log-likelihood per step of the fitted demonstrations' actions under
    /// this iteration's soft policy (nats; `-ln 81` is uniform).
    #[serde(default)]
    pub fit_log_likelihood: Option<f64>,
    /// The same for the held-out demonstrations.
    #[serde(default)]
    pub holdout_log_likelihood: Option<f64>,
    /// How this iteration's rollouts walk compared with the held-out
    /// demonstrations ([`walk_score`]): the criterion of the best iteration.
    #[serde(default)]
    pub holdout_walk_score: Option<f64>,
    /// Mean Procrustes disparity of the rollouts that reached the goal to
    /// their nearest held-out demonstration ([`NearestShape`]; `None`
    /// without a hold-out or without an arriving rollout).
    #[serde(default)]
    pub holdout_procrustes: Option<f64>,
    /// Kolmogorov-Smirnov statistic between the pooled individual speeds
    /// of the rollouts that reached the goal and the held-out
    /// demonstrations' ([`SpeedReference`]; `None` without a hold-out or
    /// without an arriving rollout long enough for a speed).
    #[serde(default)]
    pub holdout_speed_ks: Option<f64>,
}

/// Share of a policy's rollout steps that end clear of every wall
/// (`1 - mean wall-contact steps / mean steps`, in [0, 1]; 1 without
/// steps). With `irl.walk_score_walls` the walk score is multiplied by it.
pub fn clear_step_share(mean_wall_contacts: f64, mean_steps: f64) -> f64 {
    if mean_steps > 0.0 {
        (1.0 - mean_wall_contacts / mean_steps).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// How alike the rollouts' speeds are to the held-out demonstrations', in
/// [0, 1]: `1 - KS` of their pooled individual speeds (`holdout_speed_ks`);
/// 1 when no speed could be measured. With `irl.walk_score_speed` the walk
/// score is multiplied by it.
pub fn speed_agreement(speed_ks: Option<f64>) -> f64 {
    speed_ks.map_or(1.0, |ks| (1.0 - ks).clamp(0.0, 1.0))
}

/// How a policy's rollouts walk compared with demonstrations, in [0, 1]:
/// the share that reaches the goal by the demonstrated route (by any route
/// when the scenario defines none), times the agreement of their mean path
/// length with the demonstrations', `min(L, L_demo) / max(L, L_demo)`. An
/// untrained policy scores near 0 (it rarely arrives, and circles when it
/// does); 1 is every rollout arriving by the route with the demonstrated
/// length.
pub fn walk_score(arrival_share: f64, mean_path_length: f64, demonstrated_path_length: f64) -> f64 {
    let (lo, hi) = if mean_path_length < demonstrated_path_length {
        (mean_path_length, demonstrated_path_length)
    } else {
        (demonstrated_path_length, mean_path_length)
    };
    let agreement = if hi > 0.0 && lo > 0.0 { lo / hi } else { 0.0 };
    arrival_share * agreement
}

/// The best iteration by the documented criterion: with held-out
/// demonstrations, the [`walk_score`] against them (data the fit did not
/// see), with walk scores within a tolerance of each other decided by the
/// held-out log-likelihood ([`BestIteration::select`]); without, the
/// highest share of the loop's rollouts that take the demonstrated route
/// and reach the goal. Remaining ties go to the smaller ||f_demo - f_pi||.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestIteration {
    /// Iteration index.
    pub iteration: u32,
    /// Its route share.
    pub route_share: f64,
    /// Its ||f_demo - f_pi||.
    pub gradient_norm: f64,
    /// Its success rate.
    pub success_rate: f64,
    /// Its held-out log-likelihood per step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout_log_likelihood: Option<f64>,
    /// Its walk score against the held-out demonstrations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout_walk_score: Option<f64>,
    /// Its rollouts' mean shape distance to the held-out demonstrations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout_procrustes: Option<f64>,
    /// Its rollouts' speed KS against the held-out demonstrations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holdout_speed_ks: Option<f64>,
}

/// `walk_score_window` as a count of records.
fn window_of(config: &IrlConfig) -> usize {
    usize::try_from(config.walk_score_window).unwrap_or(usize::MAX)
}

/// How the best iteration is picked among iterations with walk scores:
/// ties within `tolerance` of the highest walk score go to `tie_break`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PickRule {
    /// Walk scores this close tie.
    pub tolerance: f64,
    /// What decides a tie.
    pub tie_break: TieBreak,
    /// Walk scores are averaged over this many iterations ending at each
    /// (`walk_score_window`; 1: each iteration's own).
    pub window: usize,
}

impl PickRule {
    /// The rule of `config` (`walk_score_tolerance`, `walk_score_tie_break`)
    /// for a run whose held-out demonstrations' mean path length has the
    /// relative standard error `length_error`: with
    /// `walk_score_noise_tolerance`, the tolerance is at least that.
    pub fn of(config: &IrlConfig, length_error: Option<f64>) -> Self {
        let noise = if config.walk_score_noise_tolerance { length_error.unwrap_or(0.0) } else { 0.0 };
        Self {
            tolerance: config.walk_score_tolerance.max(noise),
            tie_break: config.walk_score_tie_break,
            window: window_of(config),
        }
    }

    /// The walk score the rule compares for `records[index]`: its own
    /// averaged with those of the `window - 1` iterations before it that
    /// have one (None without its own).
    fn walk_score(self, records: &[&IterationRecord], index: usize) -> Option<f64> {
        records[index].holdout_walk_score?;
        let scores: Vec<f64> = records[index.saturating_sub(self.window.max(1) - 1)..=index]
            .iter()
            .filter_map(|r| r.holdout_walk_score)
            .collect();
        // One score is itself exactly, as without a window.
        Some(if scores.len() == 1 { scores[0] } else { scores.iter().sum::<f64>() / scores.len() as f64 })
    }

    /// How much `tie_break` prefers an iteration with these held-out
    /// measures, higher is better; an iteration without the measure ranks
    /// below every one with it.
    fn preference(self, held_out: HeldOutMeasures) -> f64 {
        let smaller = |d: Option<f64>| d.map_or(f64::NEG_INFINITY, |d| -d);
        match self.tie_break {
            TieBreak::Likelihood => held_out.log_likelihood.unwrap_or(f64::NEG_INFINITY),
            TieBreak::PathShape => smaller(held_out.procrustes),
            TieBreak::SpeedKs => smaller(held_out.speed_ks),
        }
    }
}

/// What a tie break can rank an iteration by: its measures against the
/// held-out demonstrations.
#[derive(Debug, Clone, Copy)]
struct HeldOutMeasures {
    log_likelihood: Option<f64>,
    procrustes: Option<f64>,
    speed_ks: Option<f64>,
}

impl From<&IterationRecord> for HeldOutMeasures {
    fn from(r: &IterationRecord) -> Self {
        Self {
            log_likelihood: r.holdout_log_likelihood,
            procrustes: r.holdout_procrustes,
            speed_ks: r.holdout_speed_ks,
        }
    }
}

impl From<&BestIteration> for HeldOutMeasures {
    fn from(b: &BestIteration) -> Self {
        Self {
            log_likelihood: b.holdout_log_likelihood,
            procrustes: b.holdout_procrustes,
            speed_ks: b.holdout_speed_ks,
        }
    }
}

impl BestIteration {
    /// The best of `records` (None if empty), taken in order as the run
    /// takes them: an iteration replaces the best so far if its walk score
    /// is higher by more than `tolerance`, or if it is within `tolerance`
    /// of the highest walk score so far and has the higher held-out
    /// log-likelihood, or with [`TieBreak::PathShape`] the smaller shape
    /// distance to the held-out demonstrations (then the higher walk score,
    /// then the smaller ||f_demo - f_pi||). The best so far thus always
    /// lies within `tolerance` of the highest walk score, and the run never
    /// needs an iteration it has passed (only the best's Q-function is
    /// kept). With `tolerance` 0 this is the exact maximum with its ties
    /// broken the same way. With a `window` above 1 the walk scores
    /// compared are averages over that many iterations ending at each
    /// ([`IrlConfig::walk_score_window`]). Without walk scores (no
    /// hold-out): the route share.
    pub fn select(records: &[IterationRecord], rule: PickRule) -> Option<Self> {
        let mut best: Option<Self> = None;
        for (i, record) in records.iter().enumerate() {
            if best.as_ref().is_none_or(|b| b.better(record, &records[..i], rule)) {
                best = Some(Self::of(record));
            }
        }
        best
    }

    pub(crate) fn of(record: &IterationRecord) -> Self {
        Self {
            iteration: record.iteration,
            route_share: record.route_share,
            gradient_norm: record.gradient_norm,
            success_rate: record.success_rate,
            holdout_log_likelihood: record.holdout_log_likelihood,
            holdout_walk_score: record.holdout_walk_score,
            holdout_procrustes: record.holdout_procrustes,
            holdout_speed_ks: record.holdout_speed_ks,
        }
    }

    /// Whether `record` replaces this best, given the `earlier` records
    /// (those before it) and the rule of [`Self::select`].
    pub(crate) fn better(&self, record: &IterationRecord, earlier: &[IterationRecord], rule: PickRule) -> bool {
        let outranks =
            |score: f64, best: f64| score > best || (score == best && record.gradient_norm < self.gradient_norm);
        let tolerance = rule.tolerance;
        let records: Vec<&IterationRecord> = earlier.iter().chain(std::iter::once(record)).collect();
        let scores: Vec<Option<f64>> = (0..records.len()).map(|i| rule.walk_score(&records, i)).collect();
        let current = scores[records.len() - 1];
        // The best so far is one of the earlier records.
        let best_score = match earlier.iter().position(|r| r.iteration == self.iteration) {
            Some(i) => scores[i],
            None => self.holdout_walk_score,
        };
        match (current, best_score) {
            (Some(score), Some(best)) => {
                let top = scores.iter().flatten().copied().fold(score, f64::max);
                let preferred = rule.preference(record.into());
                let best_preferred = rule.preference(self.into());
                score > best + tolerance
                    || (score >= top - tolerance
                        && (preferred > best_preferred || (preferred == best_preferred && outranks(score, best))))
            }
            // Without a hold-out: the route share, as in the reference study.
            _ => outranks(record.route_share, self.route_share),
        }
    }
}

/// What the IRL run leaves in `summary.json` (the study adds the
/// baseline and the comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IrlSummary {
    /// Scenario name.
    pub scenario: String,
    /// Iterations completed.
    pub iterations: u32,
    /// Iteration the run resumed from (0 for a fresh run).
    pub resumed_from: u32,
    /// Best iteration.
    pub best: BestIteration,
    /// Mean route share over the last 10 (or fewer) iterations.
    pub route_share_last_10: f64,
    /// Mean success rate over the last 10 (or fewer) iterations.
    pub success_rate_last_10: f64,
    /// Walk scores this close tied when the best iteration was picked
    /// ([`PickRule::of`]); absent without a hold-out and in summaries
    /// written before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pick_tolerance: Option<f64>,
    /// Demonstrated route.
    pub demonstrated_route: Option<String>,
    /// Demonstrations and their states.
    pub demonstrations: usize,
    /// Demonstration states clustered into prototypes.
    pub demonstration_states: usize,
    /// Prototypes.
    pub prototypes: usize,
    /// RBF width.
    pub sigma: f64,
    /// Wall time of this invocation, seconds.
    pub wall_time_s: f64,
    /// Mean wall time per iteration (this invocation), seconds.
    pub seconds_per_iteration: f64,
    /// Settings.
    pub config: IrlConfig,
}

impl IrlSummary {
    /// The rule the run picked its best iteration by: its settings' tie
    /// break and the tolerance it recorded (its settings' without a
    /// record).
    pub fn pick_rule(&self) -> PickRule {
        PickRule {
            tolerance: self.pick_tolerance.unwrap_or(self.config.walk_score_tolerance),
            tie_break: self.config.walk_score_tie_break,
            window: window_of(&self.config),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    impl PickRule {
        /// The exact maximum of the walk score, ties to the likelihood.
        const EXACT: Self = Self { tolerance: 0.0, tie_break: TieBreak::Likelihood, window: 1 };

        /// Ties within `tolerance` to the likelihood.
        fn likelihood(tolerance: f64) -> Self {
            Self { tolerance, tie_break: TieBreak::Likelihood, window: 1 }
        }
    }

    fn record(iteration: u32, walk: Option<f64>, route_share: f64, ll: Option<f64>) -> IterationRecord {
        IterationRecord {
            iteration,
            learning_rate: 0.1,
            episodes: 1,
            train_steps: 1,
            gradient_norm: 1.0,
            f_pi_std_error_norm: 0.0,
            success_rate: route_share,
            route_share,
            mean_wall_contacts: 0.0,
            mean_path_length: 10.0,
            theta_norm: 0.0,
            wall_time_s: 0.0,
            theta: Vec::new(),
            f_pi: Vec::new(),
            fit_log_likelihood: None,
            holdout_log_likelihood: ll,
            holdout_walk_score: walk,
            holdout_procrustes: None,
            holdout_speed_ks: None,
        }
    }

    #[test]
    fn the_walk_score_is_arrivals_times_length_agreement() {
        assert_eq!(walk_score(1.0, 10.0, 10.0), 1.0);
        assert_eq!(walk_score(0.5, 20.0, 10.0), 0.25, "twice the length halves it");
        assert_eq!(walk_score(1.0, 5.0, 10.0), 0.5, "half the length too");
        assert_eq!(walk_score(0.0, 10.0, 10.0), 0.0);
        assert_eq!(walk_score(1.0, 0.0, 10.0), 0.0, "no successful rollout, no length");
        assert_eq!(clear_step_share(0.0, 40.0), 1.0);
        assert_eq!(clear_step_share(4.0, 40.0), 0.9);
        assert_eq!(clear_step_share(50.0, 40.0), 0.0, "clamped");
        assert_eq!(clear_step_share(0.0, 0.0), 1.0, "no steps, no contact");
        assert_eq!(speed_agreement(Some(0.25)), 0.75);
        assert_eq!(speed_agreement(Some(0.0)), 1.0);
        assert_eq!(speed_agreement(None), 1.0, "no measured speed, no penalty");
    }

    #[test]
    fn the_best_iteration_walks_most_like_the_held_out_demonstrations() {
        // A likely but wandering early iteration against a sharp one that
        // walks the demonstrated way: the walk score decides.
        let records = [
            record(0, Some(0.05), 0.1, Some(-4.3)),
            record(1, Some(0.95), 0.95, Some(-30.0)),
            record(2, Some(0.90), 1.0, Some(-3.0)),
        ];
        assert_eq!(BestIteration::select(&records, PickRule::EXACT).unwrap().iteration, 1);
        assert_eq!(
            BestIteration::select(&records, PickRule::likelihood(0.01)).unwrap().iteration,
            1,
            "0.05 apart is no tie"
        );
        // Equal walk scores: the held-out likelihood breaks the tie.
        let tied = [record(0, Some(0.9), 1.0, Some(-9.0)), record(1, Some(0.9), 1.0, Some(-5.0))];
        assert_eq!(BestIteration::select(&tied, PickRule::EXACT).unwrap().iteration, 1);
        // Without a hold-out: the route share, as in the reference study.
        let plain = [record(0, None, 0.2, None), record(1, None, 0.7, None), record(2, None, 0.6, None)];
        assert_eq!(BestIteration::select(&plain, PickRule::EXACT).unwrap().iteration, 1);
        assert_eq!(
            BestIteration::select(&plain, PickRule::likelihood(0.2)).unwrap().iteration,
            1,
            "route shares know no tolerance"
        );
    }

    #[test]
    fn the_noise_of_the_held_out_mean_length_widens_the_tolerance() {
        let shaped = |iteration, walk, shape| IterationRecord {
            holdout_procrustes: Some(shape),
            ..record(iteration, Some(walk), 1.0, Some(-9.0))
        };
        // The ETH scene's other flow, seed 0: an early iteration agrees in
        // length by chance, later ones walk closer in shape 2% off the
        // held-out walks' mean length.
        let records = [shaped(4, 0.988, 4.3e-3), shaped(12, 0.9968, 1.5e-2), shaped(21, 0.9862, 3.2e-3)];
        let config = IrlConfig { walk_score_noise_tolerance: true, walk_score_window: 1, ..IrlConfig::fast() };
        assert_eq!(PickRule::of(&config, Some(0.004)).tolerance, 0.01, "the noise below the tolerance keeps it");
        assert_eq!(PickRule::of(&config, None).tolerance, 0.01);
        let noisy = PickRule::of(&config, Some(0.0118));
        assert_eq!(noisy.tolerance, 0.0118);
        assert_eq!(BestIteration::select(&records, PickRule::of(&config, Some(0.004))).unwrap().iteration, 4);
        assert_eq!(BestIteration::select(&records, noisy).unwrap().iteration, 21);
        assert_eq!(PickRule::of(&IrlConfig::fast(), Some(0.0118)).tolerance, 0.01, "off, the noise is not counted");
    }

    #[test]
    fn with_the_path_shape_tie_break_ties_go_to_the_nearest_shape() {
        let shaped = |iteration, walk, ll, shape| IterationRecord {
            holdout_procrustes: shape,
            ..record(iteration, Some(walk), 1.0, Some(ll))
        };
        let records = [
            shaped(0, 0.05, -4.4, Some(9e-3)),
            shaped(7, 0.996, -27.4, Some(4e-4)),
            shaped(9, 0.999, -19.0, Some(7e-4)),
            shaped(20, 0.990, -10.3, Some(3e-4)),
            shaped(28, 0.993, -8.1, Some(9e-4)),
            shaped(29, 0.993, -7.0, None),
        ];
        let rule = PickRule { tolerance: 0.01, tie_break: TieBreak::PathShape, window: 1 };
        let best = BestIteration::select(&records, rule).unwrap();
        assert_eq!(best.iteration, 20, "within 0.01 of 0.999, the nearest shape");
        assert_eq!(best.holdout_procrustes, Some(3e-4));
        assert_eq!(
            BestIteration::select(&records, PickRule::likelihood(0.01)).unwrap().iteration,
            29,
            "the likeliest, shape unknown or not"
        );
        // The tolerance still bounds it: a nearer shape too far below the
        // top walk score does not win.
        let far = [shaped(0, 0.999, -9.0, Some(9e-4)), shaped(1, 0.95, -9.0, Some(1e-4))];
        assert_eq!(BestIteration::select(&far, rule).unwrap().iteration, 0);
        // An iteration whose shape is unknown ranks below one with a shape.
        let unknown = [shaped(0, 0.999, -9.0, None), shaped(1, 0.999, -9.5, Some(9e-4))];
        assert_eq!(BestIteration::select(&unknown, rule).unwrap().iteration, 1);
        // What the run keeps equals what select picks, record by record.
        let mut kept: Option<BestIteration> = None;
        for (i, r) in records.iter().enumerate() {
            if kept.as_ref().is_none_or(|b| b.better(r, &records[..i], rule)) {
                kept = Some(BestIteration::of(r));
            }
        }
        assert_eq!(kept, Some(best));
    }

    #[test]
    fn with_the_speed_ks_tie_break_ties_go_to_the_closest_speeds() {
        let paced = |iteration, walk, shape, ks| IterationRecord {
            holdout_procrustes: Some(shape),
            holdout_speed_ks: ks,
            ..record(iteration, Some(walk), 1.0, Some(-9.0))
        };
        let records = [
            paced(4, 0.999, 4e-4, Some(0.24)),
            paced(12, 0.995, 9e-4, Some(0.11)),
            paced(20, 0.992, 3e-4, Some(0.15)),
            paced(25, 0.97, 2e-4, Some(0.05)),
            paced(29, 0.998, 1e-4, None),
        ];
        let rule = PickRule { tolerance: 0.01, tie_break: TieBreak::SpeedKs, window: 1 };
        assert_eq!(
            BestIteration::select(&records, rule).unwrap().iteration,
            12,
            "within 0.01 of 0.999, the closest speeds"
        );
        let shape = PickRule { tolerance: 0.01, tie_break: TieBreak::PathShape, window: 1 };
        assert_eq!(BestIteration::select(&records, shape).unwrap().iteration, 29, "the same ties by shape");
        // Its serde name, as a sweep's --set gives it.
        assert_eq!(serde_json::from_str::<TieBreak>("\"speed_ks\"").unwrap(), TieBreak::SpeedKs);
    }

    #[test]
    fn a_window_averages_the_walk_scores_of_the_iterations_before() {
        let shaped = |iteration, walk: f64, shape| IterationRecord {
            holdout_procrustes: Some(shape),
            ..record(iteration, Some(walk), 1.0, Some(-9.0))
        };
        // Iteration 2 happens to walk the held-out length once; 5-7 do it
        // every time, a little less closely.
        let walks = [0.2, 0.5, 0.999, 0.6, 0.9, 0.985, 0.986, 0.987];
        let records: Vec<IterationRecord> =
            walks.iter().enumerate().map(|(i, &w)| shaped(i as u32, w, if i == 2 { 1e-4 } else { 5e-4 })).collect();
        let plain = PickRule { tolerance: 0.01, tie_break: TieBreak::PathShape, window: 1 };
        assert_eq!(BestIteration::select(&records, plain).unwrap().iteration, 2, "the single spike");
        let window = PickRule { window: 3, ..plain };
        let best = BestIteration::select(&records, window).unwrap();
        assert_eq!(best.iteration, 7, "averaged over 3: (0.985 + 0.986 + 0.987) / 3 against 0.566 at iteration 2");
        assert_eq!(best.holdout_walk_score, Some(0.987), "the summary keeps the iteration's own score");
        // What the run keeps equals what select picks.
        let mut kept: Option<BestIteration> = None;
        for (i, r) in records.iter().enumerate() {
            if kept.as_ref().is_none_or(|b| b.better(r, &records[..i], window)) {
                kept = Some(BestIteration::of(r));
            }
        }
        assert_eq!(kept, Some(best));
        // A window of 1 is each iteration's own score: the scores at hand.
        let scores: Vec<&IterationRecord> = records.iter().collect();
        assert_eq!(plain.walk_score(&scores, 5), Some(0.985));
        assert_eq!(window.walk_score(&scores, 0), Some(0.2), "fewer at the start");
        let mut config = IrlConfig::fast();
        assert_eq!(PickRule::of(&config, None).window, 3);
        config.walk_score_window = 0;
        assert!(config.validate().unwrap_err().to_string().contains("walk_score_window"));
        let json = serde_json::to_value(IrlConfig::study()).unwrap();
        // Written even when 1, so a sweep file pinning 1 on the fast
        // protocol (whose default is 3) reads back as 1.
        assert_eq!(json["walk_score_window"], serde_json::json!(1), "written when 1: {json}");
    }

    #[test]
    fn walk_scores_within_the_tolerance_go_to_the_held_out_likelihood() {
        // An early iteration with the top walk score but a policy far more
        // decisive than the walkers, then trained ones scoring about as well.
        let records = [
            record(0, Some(0.05), 0.1, Some(-4.4)),
            record(5, Some(0.999), 1.0, Some(-71.6)),
            record(6, Some(0.992), 1.0, Some(-56.6)),
            record(26, Some(0.9923), 1.0, Some(-15.6)),
            record(27, Some(0.97), 1.0, Some(-9.0)),
        ];
        assert_eq!(BestIteration::select(&records, PickRule::EXACT).unwrap().iteration, 5, "the exact maximum");
        let best = BestIteration::select(&records, PickRule::likelihood(0.01)).unwrap();
        assert_eq!(best.iteration, 26, "within 0.01 of 0.999, the likeliest; 0.97 is too far below");
        // The best stays within the tolerance of the highest walk score:
        // a clearly better one replaces a likelier one...
        let climbing = [
            record(0, Some(0.990), 1.0, Some(-10.0)),
            record(1, Some(0.995), 1.0, Some(-20.0)),
            record(2, Some(1.0005), 1.0, Some(-30.0)),
        ];
        assert_eq!(BestIteration::select(&climbing, PickRule::likelihood(0.01)).unwrap().iteration, 2);
        // ...and a likelier one must be close to the highest so far, not
        // only to the best so far.
        let sliding = [
            record(0, Some(1.0), 1.0, Some(-30.0)),
            record(1, Some(0.995), 1.0, Some(-20.0)),
            record(2, Some(0.988), 1.0, Some(-10.0)),
        ];
        assert_eq!(BestIteration::select(&sliding, PickRule::likelihood(0.01)).unwrap().iteration, 1);
        // What the run keeps equals what select picks, record by record.
        let mut best: Option<BestIteration> = None;
        for (i, r) in records.iter().enumerate() {
            if best.as_ref().is_none_or(|b| b.better(r, &records[..i], PickRule::likelihood(0.01))) {
                best = Some(BestIteration::of(r));
            }
        }
        assert_eq!(best, Some(BestIteration::select(&records, PickRule::likelihood(0.01)).unwrap()));
    }
}
