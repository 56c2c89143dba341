//! `pedirl crossval`: k-fold cross-validation of a study over its
//! demonstrations (the same flags as `pedirl run`), with `crossval.json`
//! and the `crossval.md` page leading with the pooled verdict.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use pedirl::report::write_crossval_report;
use pedirl::study::{CrossValidation, CrossValidationEvent};

use super::study::{StudyArgs, StudyProgress};

#[derive(Debug, Args)]
pub struct CrossvalArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Folds (k): the demonstrations are shuffled with the seed and cut
    /// into k parts; each part is held out of one fit.
    #[arg(long, default_value_t = 5)]
    folds: usize,
    /// Output directory (one study per fold in OUT/fold-J).
    #[arg(long, default_value = "runs/crossval")]
    out: PathBuf,
    /// Print crossval.json on stdout instead of the text summary.
    #[arg(long)]
    json: bool,
}

pub fn run(args: CrossvalArgs) -> anyhow::Result<()> {
    if args.study.printed_config()? {
        return Ok(());
    }
    let started = Instant::now();
    let study = args.study.study()?;
    let crossval = CrossValidation::new(&study, args.folds)?;
    let mut progress = StudyProgress::new();
    let summary = crossval.run(&args.out, args.study.resume, &mut |event| match event {
        CrossValidationEvent::FoldStarted { fold, folds, dir } => {
            noteln!("fold {} of {folds}: {}", fold + 1, dir.display());
        }
        CrossValidationEvent::Study(e) => progress.show(e),
        CrossValidationEvent::FoldFinished { outcome } => {
            let f = &outcome.fidelity;
            noteln!(
                "  held out {} demonstrations ({} steps): IRL calibrated {}, baseline {}, {}",
                f.held_out_demonstrations,
                f.held_out_steps,
                f.irl_calibrated.map_or("-".to_string(), |l| format!("{:.3}", l.per_step)),
                f.baseline.map_or("-".to_string(), |l| format!("{:.3}", l.per_step)),
                if outcome.learned() { "learned" } else { "did not learn" }
            );
        }
    })?;
    let page = args.out.join("crossval.md");
    write_crossval_report(&summary, &page)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    let nats = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    outln!(
        "{}-fold cross-validation on `{}` ({} demonstrations, {} held-out steps) in {:.1} s: IRL {}",
        summary.folds,
        summary.scenario,
        summary.demonstrations,
        summary.held_out_steps,
        started.elapsed().as_secs_f64(),
        if summary.irl_learned() { "learned" } else { "did not learn" }
    );
    outln!(
        "  held-out log-likelihood per step, pooled: IRL calibrated {}, at the acting temperature {}, iteration 0 {}, baseline {}, \
         uniform {:.3}",
        nats(summary.irl_calibrated),
        nats(summary.irl),
        nats(summary.irl_iteration_0),
        nats(summary.baseline),
        summary.uniform
    );
    outln!("  folds learned: {} of {}", summary.folds_learned(), summary.folds);
    outln!("  report:  {}", page.display());
    outln!("  summary: {}", args.out.join("crossval.json").display());
    Ok(())
}
