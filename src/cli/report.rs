//! `pedirl report RUN_DIR`: figures and a Markdown page for a finished
//! `pedirl irl` / `pedirl run` directory.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use pedirl::irl::run::IrlFiles;
use pedirl::learners::Greedy;
use pedirl::output::mcap::read_trajectories;
use pedirl::output::report::{Headline, Report, ReportConfig, StudyResults};
use pedirl::trajectory::TrajectorySet;

use super::study::{compare_seed, load_policy, roll_out, select_real, SummaryFile};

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
    let out = args.out.clone().unwrap_or_else(|| args.run_dir.join("report"));
    let headline = write_report(&args.run_dir, &out, args.scenario.as_deref(), args.demos.as_deref())?;
    println!("wrote {}", out.join("report.md").display());
    print_headline(&headline);
    Ok(())
}

/// Reads the run in `run_dir`, rolls out its baseline, and writes the
/// report into `out`; returns the headline numbers.
pub fn write_report(run_dir: &Path, out: &Path, scenario: Option<&Path>, demos: Option<&Path>) -> anyhow::Result<Headline> {
    let summary_path = run_dir.join("summary.json");
    let text = std::fs::read_to_string(&summary_path)
        .with_context(|| format!("reading {} (is {} a `pedirl irl` run directory?)", summary_path.display(), run_dir.display()))?;
    let summary: SummaryFile =
        serde_json::from_str(&text).with_context(|| format!("{}: not the summary of an IRL run", summary_path.display()))?;
    let scenario_path = scenario.map(Path::to_path_buf).or(summary.scenario_file.as_ref().map(PathBuf::from));
    let scenario = super::load_scenario(scenario_path.as_deref())?;
    let demos_path = demos
        .map(Path::to_path_buf)
        .or(summary.demos_file.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(super::study::DEFAULT_DEMOS));
    let real = select_real(&scenario, read_trajectories(&demos_path)?, &demos_path)?;

    let files = IrlFiles { dir: run_dir.to_path_buf() };
    let model = files.load_model()?;
    let records = files.load_records()?;
    let reward = files.load_best_reward()?;
    let irl_paths = read_trajectories(&files.best_dir().join("rollouts.mcap"))?;

    // The baseline's greedy rollouts from the comparison's start draws:
    // the same episodes its evaluation in summary.json measured.
    let recorded = PathBuf::from(&summary.baseline_dir).join("q.bin");
    let q_path = if recorded.is_file() { recorded } else { run_dir.join("baseline").join("q.bin") };
    let baseline_q = load_policy(&scenario, &q_path)?;
    let mut baseline_paths = TrajectorySet { description: "Sarsa(lambda) baseline, greedy".into(), ..TrajectorySet::default() };
    roll_out(
        &scenario,
        &baseline_q,
        &Greedy,
        "Sarsa(lambda) baseline, greedy policy",
        summary.baseline.episodes,
        compare_seed(summary.irl.config.seed),
        |t| {
            baseline_paths.trajectories.push(t);
            Ok(())
        },
    )?;

    let results = StudyResults {
        scenario: &scenario,
        real: &real,
        baseline_paths: &baseline_paths,
        irl_paths: &irl_paths,
        baseline: &summary.baseline,
        irl: &summary.irl_best,
        model: &model,
        records: &records,
        reward: &reward,
    };
    let report = Report::build(results, ReportConfig::default()).with_context(|| format!("reporting on {}", run_dir.display()))?;
    report.write(out)?;
    Ok(report.headline)
}

/// The headline numbers, one line each.
pub fn print_headline(h: &Headline) {
    let route = h.route.as_deref().unwrap_or("none");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3e}"));
    println!(
        "  route `{route}` to the goal: baseline {:.0}%, IRL {:.0}%; success: baseline {:.0}%, IRL {:.0}%",
        100.0 * h.route_share_baseline,
        100.0 * h.route_share_irl,
        100.0 * h.success_baseline,
        100.0 * h.success_irl
    );
    println!("  feature expectations (iteration {}): P = {:.3e}, P_random = {:.3e}", h.best_iteration, h.p, h.p_random);
    println!(
        "  path Procrustes to the nearest real trace: IRL {}, baseline {}; real vs nearest other real {}",
        opt(h.procrustes_irl_vs_real),
        opt(h.procrustes_baseline_vs_real),
        opt(h.procrustes_real_vs_real)
    );
}
