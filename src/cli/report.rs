//! `pedirl report RUN_DIR`: figures and a Markdown page for a finished
//! `pedirl irl` / `pedirl run` directory.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use pedirl::analysis::compare::DEFAULT_UNLIKE_FACTOR;
use pedirl::store::lock::DirLock;

use pedirl::report::{format_share, write_study_report};
use pedirl::study::{Headline, OpenOptions, StudyRun};

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Run directory of `pedirl irl` or `pedirl run`.
    run_dir: PathBuf,
    /// Output directory (default RUN_DIR/report).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Scenario TOML file (default: the one recorded in summary.json).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Real traces (default: the demonstrations recorded in summary.json).
    #[arg(long)]
    demos: Option<PathBuf>,
}

pub fn run(args: ReportArgs) -> anyhow::Result<()> {
    let run = StudyRun::open(&args.run_dir, &OpenOptions { scenario: args.scenario, demos: args.demos })?;
    let real = run.real()?;
    if let Some(note) = real.note() {
        noteln!("{note}");
    }
    // The run directory is locked for the default report folder inside it
    // (a run still writing there is refused), else the report folder;
    // either way what a killed report left is removed under the lock.
    let (out, locked) = match args.out {
        Some(out) => (out.clone(), out),
        None => (run.files.report_dir(), args.run_dir.clone()),
    };
    std::fs::create_dir_all(&locked).with_context(|| format!("creating {}", locked.display()))?;
    let lock = DirLock::acquire(&locked)?;
    let headline = write_study_report(&run, &real.set, &out)?;
    drop(lock);
    outln!("wrote {}", out.join("report.md").display());
    print_headline(&headline)?;
    Ok(())
}

/// The headline numbers, one line each.
pub fn print_headline(h: &Headline) -> Result<(), super::StdoutError> {
    let route = h.route.as_deref().unwrap_or("none");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3e}"));
    outln!(
        "  route `{route}` to the goal: baseline {:.0}%, IRL {:.0}%; success: baseline {:.0}%, IRL {:.0}%",
        100.0 * h.route_share_baseline,
        100.0 * h.route_share_irl,
        100.0 * h.success_baseline,
        100.0 * h.success_irl
    );
    if let (Some(irl), Some(baseline), Some(uniform)) =
        (h.log_likelihood_irl, h.log_likelihood_baseline, h.log_likelihood_uniform)
    {
        let verdict = if h.irl_learned == Some(true) {
            "IRL beats uniform choice, the baseline and its first iteration"
        } else {
            "IRL did NOT learn (it does not beat uniform choice, the baseline and its first iteration)"
        };
        let calibrated = match (h.log_likelihood_irl_calibrated, h.calibrated_temperature) {
            (Some(l), Some(t)) => format!(" ({l:.3} at T = {t} calibrated on the fitted demonstrations)"),
            _ => String::new(),
        };
        outln!(
            "  held-out log-likelihood per step: IRL {irl:.3}{calibrated}, baseline {baseline:.3}, uniform \
             {uniform:.3}: {verdict}"
        );
    }
    outln!(
        "  feature expectations (iteration {}): P = {:.3e}, P_random = {:.3e}; iteration 0: P = {}",
        h.best_iteration,
        h.p,
        h.p_random,
        opt(h.p_iteration_0)
    );
    outln!(
        "  path Procrustes to the nearest real trace: IRL {}, baseline {}; real vs nearest other real {}",
        opt(h.procrustes_irl_vs_real),
        opt(h.procrustes_baseline_vs_real),
        opt(h.procrustes_real_vs_real)
    );
    outln!(
        "  paths unlike any real walk (further than {} times the farthest real walk from its nearest other): \
         IRL {}, baseline {}",
        DEFAULT_UNLIKE_FACTOR,
        format_share(h.unlike_any_real_irl),
        format_share(h.unlike_any_real_baseline)
    );
    Ok(())
}
