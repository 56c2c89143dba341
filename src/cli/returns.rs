//! `pedirl returns`: each demonstrated walk's discounted return under the
//! learned reward against the learned pedestrian's own walks from the
//! walk's start: whether the reward or the policy falls short of a walk.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use pedirl::irl::returns::{ReturnsConfig, WalkReturns, DEFAULT_ROLLOUTS_PER_START};
use pedirl::report::format_metric as number;
use pedirl::study::StudyRun;

#[derive(Debug, Args)]
pub struct ReturnsArgs {
    /// Study run directory written by `pedirl run` or `pedirl irl`
    /// (summary.json, best/, baseline/).
    run_dir: PathBuf,
    #[command(flatten)]
    inputs: super::StudyInputs,
    /// Walks of the learned policy from each demonstrated start.
    #[arg(long, default_value_t = DEFAULT_ROLLOUTS_PER_START,
          value_parser = super::count::<u64, 1, { super::limits::MAX_ROLLOUTS_PER_START }>)]
    rollouts_per_start: u64,
    /// Seed of those walks' pace draws and choices.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the full comparison as JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the full comparison as JSON to this file (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: ReturnsArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        super::check_not_a_study_input(out, &args.run_dir, &args.inputs.paths(), None)?;
    }
    let run = StudyRun::open(&args.run_dir, &args.inputs.open_options())?;
    let demos = run.replayed_demonstrations()?;
    for note in demos.notes() {
        noteln!("{note}");
    }
    let config = ReturnsConfig::default().rollouts_per_start(args.rollouts_per_start).seed(args.seed);
    let comparison = run.walk_returns(&demos, config)?;
    let json = serde_json::to_vec_pretty(&comparison)?;
    if let Some(out) = &args.out {
        pedirl::store::atomic::write_bytes_atomically(out, &json)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    if args.json {
        outln!("{}", String::from_utf8_lossy(&json));
        return Ok(());
    }
    outln!(
        "{}: the learned reward of iteration {} (gamma {}) on {} demonstrated walks, against {} walks of the \
         learned pedestrian (T = {}) from each one's start",
        run.scenario.name,
        comparison.iteration,
        comparison.gamma,
        comparison.walks.len(),
        comparison.config.rollouts_per_start,
        comparison.temperature
    );
    outln!(
        "{:>6}  {:>15}  {:>4}  {:>5}  {:>9}  {:>9}  {:>19}  {:>7}  {:>8}  {:>8}  {}",
        "id",
        "start x, y",
        "held",
        "steps",
        "real",
        "learned",
        "learned min..max",
        "arrive",
        ">= real",
        "LL/step",
        "largest part of real less learned"
    );
    for walk in &comparison.walks {
        outln!("{}", row(walk));
    }
    if let Some(gaps) = comparison.gaps() {
        outln!(
            "the reward rates {} of {} real walks above the mean of the pedestrian's walks from their start; \
             real less learned: median {}, min {}, max {}",
            comparison.real_preferred(),
            comparison.walks.len(),
            number(gaps.median),
            number(gaps.min),
            number(gaps.max)
        );
    }
    if let Some(parts) = comparison.median_gap_parts() {
        let parts: Vec<String> =
            parts.named().iter().map(|(name, value)| format!("{name} {}", number(*value))).collect();
        outln!("real less learned by part (median over the walks): {}", parts.join(", "));
    }
    if let Some(out) = &args.out {
        outln!("wrote {}", out.display());
    }
    Ok(())
}

/// One walk's line of the table.
fn row(walk: &WalkReturns) -> String {
    let start = format!("{:.2}, {:.2}", walk.start[0], walk.start[1]);
    let range = format!("{}..{}", number(walk.policy.min), number(walk.policy.max));
    let likelihood = walk.log_likelihood_per_step.map_or_else(|| "-".to_string(), |l| format!("{l:.2}"));
    let gap = walk.real_parts.less(&walk.policy_parts).named();
    let largest = gap
        .iter()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map_or_else(String::new, |(name, value)| format!("{name} {}", number(*value)));
    format!(
        "{:>6}  {:>15}  {:>4}  {:>5}  {:>9}  {:>9}  {:>19}  {:>6.0}%  {:>7.0}%  {:>8}  {}",
        walk.trajectory_id,
        start,
        if walk.held_out { "yes" } else { "" },
        walk.steps,
        number(walk.real),
        number(walk.policy.mean),
        range,
        100.0 * walk.policy_arrival,
        100.0 * walk.policy_at_least_real,
        likelihood,
        largest
    )
}
