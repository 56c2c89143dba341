//! `crossval.md`: the Markdown page of a k-fold cross-validation, leading
//! with the verdict on the pooled held-out log-likelihood.

use std::fmt::Write as _;
use std::path::Path;

use super::ReportError;
use crate::store::atomic::write_bytes_atomically;
use crate::study::CrossValidationSummary;

/// The Markdown page of `summary`.
pub fn crossval_markdown(summary: &CrossValidationSummary) -> String {
    let nats = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    let reference = summary.baseline.map_or(summary.uniform, |b| b.max(summary.uniform));
    let gain = summary.irl_calibrated.or(summary.irl).map_or(0.0, |l| l - reference);
    let mut s = String::new();
    let _ = writeln!(s, "# {}-fold cross-validation on `{}`\n", summary.folds, summary.scenario);
    let _ = writeln!(s, "## Did IRL learn from the demonstrations?\n");
    let verdict = if summary.irl_learned() {
        format!(
            "**Yes, by {gain:.3} nats per step**, pooled over the {} folds: every one of the {} demonstrations \
             was held out of one fit, and the policies learned without them explain their actions better than \
             uniform choice, the goal-rewarded baseline and IRL's first iterations.",
            summary.folds, summary.demonstrations
        )
    } else {
        format!(
            "**No**: pooled over the {} folds, the learned policies do not explain the held-out demonstrations' \
             actions better than uniform choice, the goal-rewarded baseline and IRL's first iterations ({gain:.3} \
             nats per step against the better of uniform and baseline).",
            summary.folds
        )
    };
    let _ = writeln!(
        s,
        "{verdict} Folds whose own verdict is \"learned\": {} of {}.\n",
        summary.folds_learned(),
        summary.folds
    );
    let _ = writeln!(
        s,
        "| log-likelihood per step of {} held-out demonstrations ({} steps), pooled, nats | value |\n|---|---|",
        summary.demonstrations, summary.held_out_steps
    );
    let _ = writeln!(s, "| IRL, best iteration at its acting temperature | {} |", nats(summary.irl));
    let _ = writeln!(
        s,
        "| IRL, best iteration at the temperature calibrated on each fold's fitted demonstrations | {} |",
        nats(summary.irl_calibrated)
    );
    let _ = writeln!(s, "| IRL, iteration 0 (theta = 0) | {} |", nats(summary.irl_iteration_0));
    let _ = writeln!(s, "| Sarsa baseline at its best temperature on each fold | {} |", nats(summary.baseline));
    let _ = writeln!(s, "| uniform choice (-ln 81) | {:.3} |\n", summary.uniform);
    let _ = writeln!(s, "## Folds\n");
    let _ = writeln!(
        s,
        "Each fold is a whole study in its folder (`pedirl report FOLDER` gives its report). The likelihoods are \
         per held-out step; the pooled values above weight each fold by its held-out steps.\n"
    );
    let _ = writeln!(
        s,
        "| fold | folder | held out | steps | best iteration | success | route | IRL | IRL calibrated (T) | iteration 0 | \
         baseline | learned |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for fold in &summary.per_fold {
        let f = &fold.fidelity;
        let calibrated = f.irl_calibrated.map_or("-".to_string(), |l| format!("{:.3} ({})", l.per_step, l.temperature));
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.1}% | {:.1}% | {} | {} | {} | {} | {} |",
            fold.fold,
            fold.dir,
            f.held_out_demonstrations,
            f.held_out_steps,
            fold.best_iteration,
            100.0 * fold.success_rate,
            100.0 * fold.route_share,
            nats(f.irl.map(|l| l.per_step)),
            calibrated,
            nats(f.irl_iteration_0),
            nats(f.baseline.map(|l| l.per_step)),
            if fold.learned() { "yes" } else { "no" }
        );
    }
    s
}

/// Writes [`crossval_markdown`] of `summary` to `path` atomically.
pub fn write_crossval_report(summary: &CrossValidationSummary, path: &Path) -> Result<(), ReportError> {
    write_bytes_atomically(path, crossval_markdown(summary).as_bytes())
        .map_err(|source| ReportError::Io { path: path.to_path_buf(), source })
}
