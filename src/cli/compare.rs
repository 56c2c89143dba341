//! `pedirl compare`: learned paths against real traces, and an IRL run's
//! feature expectations against its demonstrations (the study's P).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{ArgGroup, Args};
use serde::Serialize;

use pedirl::analysis::compare::{
    compare_paths_with, ComparisonConfig, FeatureComparison, PathComparison, Stats, DEFAULT_POINTS,
    DEFAULT_RANDOM_DRAWS, DEFAULT_SPEED_WINDOW, DEFAULT_UNLIKE_FACTOR,
};
use pedirl::analysis::metrics::{MAX_PATH_POINTS, MIN_PATH_POINTS};
use pedirl::irl::IrlFiles;
use pedirl::report::format_metric as number;
use pedirl::store::mcap::read_trajectories;
use pedirl::study::analysis::best_feature_comparison;
use pedirl::study::files::StudyFiles;
use pedirl::study::read_demonstrations;
use pedirl::study::summary::StudySummary;
use pedirl::study::SelectedTraces;

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("what").required(true).multiple(true).args(["learned", "irl"])))]
pub struct CompareArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml): walls,
    /// goal, routes and the [demo_selection] applied to --real.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Real or demonstration traces (pedirl MCAP, e.g. data/maze-demos.mcap;
    /// default with --irl: the demonstrations its summary.json names).
    #[arg(long)]
    real: Option<PathBuf>,
    /// Learned rollouts, or any other paths to compare (pedirl MCAP, e.g.
    /// runs/irl/best/rollouts.mcap, or a JuPedSim run imported with
    /// `pedirl import --format jupedsim-sqlite`; default with --irl:
    /// DIR/best/rollouts.mcap).
    #[arg(long)]
    learned: Option<PathBuf>,
    /// Use every real trace, ignoring the scenario's [demo_selection].
    #[arg(long)]
    all_real: bool,
    /// Points per path after arc-length resampling (2 to 1,000: the cost
    /// grows with their square).
    #[arg(long, default_value_t = DEFAULT_POINTS,
          value_parser = super::count::<usize, { MIN_PATH_POINTS as u64 }, { MAX_PATH_POINTS as u64 }>)]
    points: usize,
    /// Window of the individual speed, seconds (PedPy's 2 x frame step /
    /// fps); each trajectory uses the frame step closest to it.
    #[arg(long, default_value_t = DEFAULT_SPEED_WINDOW)]
    speed_window: f64,
    /// A learned path is unlike any real walk when it lies further from
    /// every real trace than this many times the largest Procrustes
    /// disparity of a real trace to its nearest other (at least 1).
    #[arg(long, default_value_t = DEFAULT_UNLIKE_FACTOR)]
    unlike_factor: f64,
    /// IRL run directory (with model.json and iterations.jsonl): P of the
    /// best iteration's f_pi against f_demo, and P_random.
    #[arg(long)]
    irl: Option<PathBuf>,
    /// Random vectors averaged for P_random.
    #[arg(long, default_value_t = DEFAULT_RANDOM_DRAWS)]
    random_draws: usize,
    /// Seed of the random vectors.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print the full report as JSON on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the full report as JSON to this file (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What `pedirl compare` writes.
#[derive(Debug, Serialize)]
struct CompareReport {
    scenario: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    real_file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    learned_file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    paths: Option<PathComparison>,
    #[serde(skip_serializing_if = "Option::is_none")]
    irl_dir: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    features: Option<FeatureComparison>,
}

pub fn run(args: CompareArgs) -> anyhow::Result<()> {
    let (paths, scenario_file) = resolve_paths(&args)?;
    if let Some(out) = &args.out {
        let irl_files = args.irl.as_deref().map(IrlFiles::new);
        let (model, records) = match &irl_files {
            Some(f) => (Some(f.model()), Some(f.iterations_jsonl())),
            None => (None, None),
        };
        super::check_output(
            out,
            &[
                scenario_file.as_deref(),
                paths.as_ref().map(|(real, _)| real.as_path()),
                paths.as_ref().map(|(_, learned)| learned.as_path()),
                model.as_deref(),
                records.as_deref(),
            ],
        )?;
    }
    let scenario = super::load_scenario(scenario_file.as_deref())?;
    let mut report = CompareReport {
        scenario: scenario.name.clone(),
        real_file: None,
        learned_file: None,
        paths: None,
        irl_dir: None,
        features: None,
    };
    if let Some((real_path, learned_path)) = &paths {
        // As the study reads them: the shipped maze demonstrations a run
        // recorded by name are embedded in the binary.
        let real = read_demonstrations(real_path)?;
        let real = if args.all_real {
            real
        } else {
            let selected = SelectedTraces::select(&scenario, real, real_path)?;
            if let Some(note) = selected.note() {
                noteln!("{note}");
            }
            if selected.set.trajectories.is_empty() {
                return Err(pedirl::study::StudyError::NoneSelected {
                    total: selected.total,
                    file: real_path.display().to_string(),
                })
                .context("use --all-real to compare with every trace");
            }
            selected.set
        };
        let learned = read_trajectories(learned_path)?;
        let config = ComparisonConfig {
            points: args.points,
            speed_window: args.speed_window,
            unlike_factor: args.unlike_factor,
        };
        let comparison = compare_paths_with(&scenario, &real, &learned, &config)
            .with_context(|| format!("comparing {} with {}", learned_path.display(), real_path.display()))?;
        report.real_file = Some(real_path.display().to_string());
        report.learned_file = Some(learned_path.display().to_string());
        report.paths = Some(comparison);
    }
    if let Some(dir) = &args.irl {
        report.features = Some(feature_comparison(dir, args.random_draws, args.seed)?);
        report.irl_dir = Some(dir.display().to_string());
    }

    let json = serde_json::to_vec_pretty(&report)?;
    if let Some(out) = &args.out {
        pedirl::store::atomic::write_bytes_atomically(out, &json)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    if args.json {
        outln!("{}", String::from_utf8_lossy(&json));
    } else {
        print_report(&report)?;
        if let Some(out) = &args.out {
            outln!("wrote {}", out.display());
        }
    }
    Ok(())
}

/// The real traces' file and the learned paths' file.
type RealAndLearned = (PathBuf, PathBuf);

/// The real and learned files to compare, and the scenario file: as given,
/// or, with --irl DIR of a study, what DIR's summary.json recorded and
/// DIR/best/rollouts.mcap. `None` for the paths when there is nothing to
/// compare them with (an IRL run without comparison rollouts: only its
/// feature expectations are compared).
fn resolve_paths(args: &CompareArgs) -> anyhow::Result<(Option<RealAndLearned>, Option<PathBuf>)> {
    let Some(dir) = &args.irl else {
        return match (&args.real, &args.learned) {
            (Some(real), Some(learned)) => Ok((Some((real.clone(), learned.clone())), args.scenario.clone())),
            _ => anyhow::bail!("--learned needs --real (or --irl DIR, whose summary.json names the real traces)"),
        };
    };
    let files = StudyFiles::new(dir);
    let summary = if files.summary().is_file() { Some(StudySummary::read(&files.summary())?) } else { None };
    let scenario = args.scenario.clone().or_else(|| summary.as_ref()?.scenario_file.as_ref().map(PathBuf::from));
    let learned = args.learned.clone().or_else(|| Some(files.irl_rollouts()).filter(|p| p.is_file()));
    let real = args.real.clone().or_else(|| summary.as_ref().map(|s| PathBuf::from(&s.demos_file)));
    match (real, learned) {
        (Some(real), Some(learned)) => Ok((Some((real, learned)), scenario)),
        (None, Some(_)) if args.learned.is_some() => anyhow::bail!(
            "--learned with --irl {}: no --real given and no {} to name the real traces",
            dir.display(),
            files.summary().display()
        ),
        (_, None) if args.real.is_some() => anyhow::bail!(
            "--real with --irl {}: no --learned given and no {}",
            dir.display(),
            files.irl_rollouts().display()
        ),
        _ => Ok((None, scenario)),
    }
}

/// P and P_random of the best iteration of the IRL run in `dir`.
fn feature_comparison(dir: &Path, draws: usize, seed: u64) -> anyhow::Result<FeatureComparison> {
    let files = IrlFiles::new(dir);
    let model = files.load_model()?;
    let records = files.load_records()?;
    let best = files.load_best_reward()?.iteration;
    best_feature_comparison(&model, &records, best, draws, seed).with_context(|| {
        format!("comparing feature expectations of {} ({})", dir.display(), files.iterations_jsonl().display())
    })
}

fn print_report(report: &CompareReport) -> Result<(), super::StdoutError> {
    outln!("compare on `{}`", report.scenario);
    if let Some(c) = &report.paths {
        let skipped = |n: usize| if n == 0 { String::new() } else { format!(" ({n} skipped: too short)") };
        outln!(
            "  {} learned paths vs {} real traces{}{}, cut at the goal, resampled to {} points, speed window {} s",
            c.learned_paths,
            c.real_traces,
            skipped(c.learned_skipped.len()),
            skipped(c.real_skipped.len()),
            c.points,
            c.speed_window
        );
        print_table(c)?;
        let routes: Vec<String> = c
            .routes
            .iter()
            .map(|r| format!("{} {:.0}% real / {:.0}% learned", r.route, 100.0 * r.real, 100.0 * r.learned))
            .collect();
        outln!("  routes: {}", routes.join(", "));
    }
    if let Some(f) = &report.features {
        outln!(
            "  feature expectations, best iteration {} ({} features): P = {:.3e}, P_random = {:.3e} (mean of {} draws)",
            f.iteration,
            f.features,
            f.p,
            f.p_random,
            f.random_draws
        );
    }
    Ok(())
}

/// The metrics, learned paths beside the real traces measured the same way
/// (the distances of each real trace to its nearest other one).
fn print_table(c: &PathComparison) -> Result<(), super::StdoutError> {
    const NAME: usize = 36;
    const COLUMN: usize = 10;
    let s = &c.learned;
    let r = &c.real_spread;
    outln!("  {:<NAME$} {:<w$} | real traces, each against its nearest other", "", "learned paths", w = 4 * COLUMN + 3);
    outln!(
        "  {:<NAME$} {:>COLUMN$} {:>COLUMN$} {:>COLUMN$} {:>COLUMN$} | {:>COLUMN$} {:>COLUMN$} {:>COLUMN$} {:>COLUMN$}",
        "metric",
        "mean",
        "median",
        "min",
        "max",
        "mean",
        "median",
        "min",
        "max"
    );
    let cell = |v: Option<f64>| v.map_or("-".to_string(), number);
    let cells = |st: Option<Stats>| {
        [st.map(|x| x.mean), st.map(|x| x.median), st.map(|x| x.min), st.map(|x| x.max)]
            .map(|v| format!("{:>COLUMN$}", cell(v)))
            .join(" ")
    };
    let rows: [(&str, Option<Stats>, Option<Stats>); 9] = [
        ("Procrustes to nearest real", s.procrustes_nearest_real, r.procrustes_nearest_other),
        ("Procrustes to mean real", s.procrustes_mean_real, r.procrustes_to_mean),
        ("Frechet to nearest real (m)", s.frechet_nearest_real, r.frechet_nearest_other),
        ("DTW to nearest real (m)", s.dtw_nearest_real, r.dtw_nearest_other),
        ("path length ratio", s.path_length_ratio, r.path_length_ratio),
        ("time to goal (s)", s.time_to_goal, r.time_to_goal),
        ("mean speed (m/s)", s.mean_speed, r.mean_speed),
        ("speed window (s)", s.speed_window, r.speed_window),
        ("min wall clearance (m)", s.min_wall_clearance, r.min_wall_clearance),
    ];
    for (name, learned, real) in rows {
        outln!("  {name:<NAME$} {} | {}", cells(learned), cells(real));
    }
    // Group-level numbers: the learned group against all real traces, the
    // real traces at even positions against those at odd ones.
    let scalars = [
        ("pooled speed KS (real: halves)", s.speed_ks_pooled, r.speed_ks_halves),
        ("mean speed ratio (real: halves)", s.mean_speed_ratio, r.mean_speed_ratio_halves),
        ("pooled clearance KS (real: halves)", s.clearance_ks_pooled, r.clearance_ks_halves),
        ("shape energy distance (real: halves)", s.shape_energy, r.shape_energy_halves),
        ("unlike any real walk (real: halves)", s.unlike_any_real_share, r.unlike_any_share_halves),
        ("reached the goal (share)", Some(s.goal_share), Some(r.goal_share)),
    ];
    for (name, learned, real) in scalars {
        outln!("  {name:<NAME$} {:>COLUMN$} {:>w$} | {:>COLUMN$}", cell(learned), "", cell(real), w = 3 * COLUMN + 2);
    }
    print_unlike(c)
}

/// Paths unlike any real walk listed in the text output; `--json` has
/// every path.
const LISTED_UNLIKE: usize = 10;

/// Which learned paths are unlike any real walk, and where each started:
/// the few that can move the mean disparity more than all the others.
fn print_unlike(c: &PathComparison) -> Result<(), super::StdoutError> {
    let unlike: Vec<_> = c.paths.iter().filter(|p| p.unlike_any_real == Some(true)).collect();
    if unlike.is_empty() {
        return Ok(());
    }
    outln!(
        "  paths unlike any real walk: {} of {} (id: start x, y in m; Procrustes to nearest real)",
        unlike.len(),
        c.paths.len()
    );
    for p in unlike.iter().take(LISTED_UNLIKE) {
        outln!("    {}: {:.2}, {:.2}; {}", p.id, p.start[0], p.start[1], number(p.procrustes_nearest_real));
    }
    if unlike.len() > LISTED_UNLIKE {
        outln!("    and {} more (--json lists every path)", unlike.len() - LISTED_UNLIKE);
    }
    Ok(())
}
