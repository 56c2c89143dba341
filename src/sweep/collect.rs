//! Aggregating a sweep's finished tasks: per task (recording) and setting,
//! min / median / max over the seeds of each measure, as `sweep.csv`
//! (one row per recording and setting), `tasks.csv` (one row per task),
//! `sweep.md` and a box-plot figure per recording in `figures/`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::measures::{IterationOutcome, Measures, TaskResult};
use super::plan::Plan;
use super::SweepError;
use crate::plot::{BoxPanel, BoxPlot, Figure, FigureStyle, Sample};
use crate::store::atomic::write_bytes_atomically;
use crate::study::{criteria_names, CrossValidationSummary, FidelityCriteria, FoldOutcome};

/// How a measure is written in `sweep.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    /// A share, as a percentage.
    Percent,
    /// A share near 100%, as a percentage with one decimal (99.6% is not
    /// 100%).
    PercentTenths,
    /// Fixed decimals.
    Fixed(usize),
    /// Scientific notation (Procrustes disparities are small).
    Scientific,
}

/// One column of the tables.
struct Column {
    /// CSV name.
    key: &'static str,
    /// Markdown header.
    header: &'static str,
    /// Its value in a task's result.
    value: fn(&TaskResult) -> Option<f64>,
    format: Format,
    /// Drawn in the recording's box plot.
    plotted: bool,
}

const fn column(
    key: &'static str,
    header: &'static str,
    value: fn(&TaskResult) -> Option<f64>,
    format: Format,
    plotted: bool,
) -> Column {
    Column { key, header, value, format, plotted }
}

fn m(r: &TaskResult) -> &Measures {
    &r.measures
}

/// The measures of the tables, in order.
const COLUMNS: [Column; 21] = [
    column("success", "success", |r| Some(m(r).success_irl), Format::Percent, true),
    column("route", "route", |r| Some(m(r).route_irl), Format::Percent, true),
    column("length_ratio", "length ratio", |r| m(r).paths.length_ratio, Format::Fixed(2), true),
    column("speed_ratio", "speed ratio", |r| m(r).paths.speed_ratio, Format::Fixed(2), true),
    column("time_ratio", "time ratio", |r| m(r).paths.time_ratio, Format::Fixed(2), true),
    column("speed_ks", "speed KS", |r| m(r).paths.speed_ks, Format::Fixed(2), false),
    column("speed_ks_real", "speed KS real halves", |r| m(r).speed_ks_real, Format::Fixed(2), false),
    column("min_clearance_m", "min clearance, m", |r| m(r).paths.min_clearance, Format::Fixed(3), false),
    column("clear_steps", "steps clear of walls", |r| m(r).paths.clear_steps, Format::PercentTenths, false),
    column("clearance_ks", "clearance KS", |r| m(r).paths.clearance_ks, Format::Fixed(2), false),
    column("clearance_ks_real", "clearance KS real halves", |r| m(r).clearance_ks_real, Format::Fixed(2), false),
    column("shape_energy", "shape energy", |r| m(r).paths.shape_energy, Format::Scientific, false),
    column("shape_energy_real", "shape energy real halves", |r| m(r).shape_energy_real, Format::Scientific, false),
    column("unlike_any_real", "unlike any real walk", |r| m(r).paths.unlike_any_real, Format::PercentTenths, false),
    column("procrustes_irl", "Procrustes IRL", |r| m(r).procrustes_irl, Format::Scientific, true),
    column("procrustes_baseline", "Procrustes baseline", |r| m(r).procrustes_baseline, Format::Scientific, false),
    column("procrustes_real", "Procrustes real vs real", |r| m(r).procrustes_real, Format::Scientific, false),
    column("p", "P(f_demo, f_pi)", |r| Some(m(r).p), Format::Scientific, false),
    column(
        "log_likelihood_calibrated",
        "held-out LL, calibrated",
        |r| m(r).log_likelihood_calibrated,
        Format::Fixed(2),
        false,
    ),
    column("best_iteration", "best iteration", |r| Some(f64::from(m(r).best_iteration)), Format::Fixed(0), false),
    column("wall_time_s", "wall time, s", |r| Some(r.wall_time_s), Format::Fixed(0), true),
];

/// Min, median and max of `values` (not empty).
fn spread(values: &[f64]) -> Option<(f64, f64, f64)> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let median = if n % 2 == 1 { sorted[n / 2] } else { (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0 };
    Some((sorted[0], median, sorted[n - 1]))
}

fn formatted(v: f64, format: Format) -> String {
    match format {
        Format::Percent => format!("{:.0}%", 100.0 * v),
        Format::PercentTenths => format!("{:.1}%", 100.0 * v),
        Format::Fixed(d) => format!("{v:.d$}"),
        Format::Scientific => format!("{v:.1e}"),
    }
}

/// The finished tasks of one recording and setting.
struct Group<'a> {
    task: &'a str,
    setting: &'a str,
    planned: usize,
    results: Vec<&'a TaskResult>,
}

impl Group<'_> {
    fn values(&self, column: &Column) -> Vec<f64> {
        self.results.iter().filter_map(|r| (column.value)(r)).filter(|v| v.is_finite()).collect()
    }

    /// Its tasks whose best iteration meets every fidelity criterion.
    fn meeting_every_criterion(&self) -> usize {
        self.results.iter().filter(|r| r.measures.criteria_failed().is_empty()).count()
    }
}

/// What `collect` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    /// Tasks with a result.
    pub finished: usize,
    /// Tasks in the plan.
    pub planned: usize,
    /// Names of the tasks without a result.
    pub missing: Vec<String>,
    /// `sweep.csv`.
    pub csv: PathBuf,
    /// `tasks.csv`.
    pub tasks_csv: PathBuf,
    /// `crossval.csv` (a sweep with `folds`).
    pub crossval_csv: Option<PathBuf>,
    /// `iterations.csv` (tasks run with `iteration_fidelity`).
    pub iterations_csv: Option<PathBuf>,
    /// `sweep.md`.
    pub markdown: PathBuf,
    /// The figures.
    pub figures: Vec<PathBuf>,
}

/// Aggregates the finished tasks of `plan` into `out` (the sweep folder by
/// convention).
pub fn collect(plan: &Plan, out: &Path) -> Result<Collected, SweepError> {
    let mut results = Vec::new();
    let mut missing = Vec::new();
    for task in &plan.tasks {
        let files = plan.files(task);
        if files.is_done() {
            results.push(TaskResult::read(&files)?);
        } else {
            missing.push(task.name.clone());
        }
    }
    if results.is_empty() {
        return Err(SweepError::NothingFinished { dir: plan.root.clone(), total: plan.tasks.len() });
    }
    let mut groups = Vec::new();
    for task in plan.task_names() {
        for setting in plan.setting_names() {
            let planned = plan.tasks.iter().filter(|t| t.task == task && t.setting == setting).count();
            if planned == 0 {
                continue;
            }
            let results = results.iter().filter(|r| r.task == task && r.setting == setting).collect();
            groups.push(Group { task, setting, planned, results });
        }
    }
    let figures_dir = out.join("figures");
    std::fs::create_dir_all(&figures_dir).map_err(|source| SweepError::Write { path: figures_dir.clone(), source })?;
    let mut figures = Vec::new();
    for task in plan.task_names() {
        let path = figures_dir
            .join(format!("{}.svg", task.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '.', "_")));
        if box_plot(task, &groups).write_svg(&path, &FigureStyle::default()).is_ok() {
            figures.push(path);
        }
    }
    let write = |path: PathBuf, bytes: Vec<u8>| -> Result<PathBuf, SweepError> {
        write_bytes_atomically(&path, &bytes).map_err(|source| SweepError::Write { path: path.clone(), source })?;
        Ok(path)
    };
    let csv = write(
        out.join("sweep.csv"),
        groups_csv(&groups).map_err(|message| SweepError::Parse { path: out.join("sweep.csv"), message })?,
    )?;
    let tasks_csv = write(
        out.join("tasks.csv"),
        tasks_csv(&results).map_err(|message| SweepError::Parse { path: out.join("tasks.csv"), message })?,
    )?;
    let iterations_csv = if results.iter().any(|r| r.measures.iteration_outcomes.is_some()) {
        let path = out.join("iterations.csv");
        let bytes = iterations_csv(&results).map_err(|message| SweepError::Parse { path: path.clone(), message })?;
        Some(write(path, bytes)?)
    } else {
        None
    };
    let pooled = pooled_folds(plan, &results);
    let crossval_csv = if pooled.is_empty() {
        None
    } else {
        let path = out.join("crossval.csv");
        let bytes = crossval_csv(&pooled).map_err(|message| SweepError::Parse { path: path.clone(), message })?;
        Some(write(path, bytes)?)
    };
    let mut page = markdown(plan, &groups, &results, &missing, &figures, out);
    if !pooled.is_empty() {
        page.push_str(&crossval_markdown(plan, &pooled));
    }
    let markdown = write(out.join("sweep.md"), page.into_bytes())?;
    Ok(Collected {
        finished: results.len(),
        planned: plan.tasks.len(),
        missing,
        csv,
        tasks_csv,
        crossval_csv,
        iterations_csv,
        markdown,
        figures,
    })
}

fn box_plot(task: &str, groups: &[Group<'_>]) -> BoxPlot {
    let mine: Vec<&Group<'_>> = groups.iter().filter(|g| g.task == task).collect();
    let panels = COLUMNS
        .iter()
        .filter(|c| c.plotted)
        .map(|c| BoxPanel {
            title: c.header.into(),
            y: c.header.into(),
            samples: mine.iter().map(|g| Sample::new(g.setting, g.values(c))).collect(),
        })
        .collect();
    BoxPlot { title: format!("{task}: over seeds, per setting"), panels, columns: 3 }
}

fn groups_csv(groups: &[Group<'_>]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![
        "task".to_string(),
        "setting".into(),
        "seeds_done".into(),
        "seeds_planned".into(),
        "learned".into(),
        "every_criterion".into(),
    ];
    for c in &COLUMNS {
        for s in ["min", "median", "max"] {
            header.push(format!("{}_{s}", c.key));
        }
    }
    w.write_record(&header).map_err(|e| e.to_string())?;
    for g in groups {
        let learned = g.results.iter().filter(|r| r.measures.irl_learned == Some(true)).count();
        let mut row = vec![
            g.task.to_string(),
            g.setting.to_string(),
            g.results.len().to_string(),
            g.planned.to_string(),
            learned.to_string(),
            g.meeting_every_criterion().to_string(),
        ];
        for c in &COLUMNS {
            match spread(&g.values(c)) {
                Some((lo, med, hi)) => row.extend([lo, med, hi].map(|v| v.to_string())),
                None => row.extend(["", "", ""].map(String::from)),
            }
        }
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

fn tasks_csv(results: &[TaskResult]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = ["index", "name", "task", "setting", "seed", "learned"].map(String::from).to_vec();
    header.extend(COLUMNS.iter().map(|c| c.key.to_string()));
    header.extend(["resumed_from", "host", "criteria_failed"].map(String::from));
    w.write_record(&header).map_err(|e| e.to_string())?;
    for r in results {
        let learned = r.measures.irl_learned.map_or(String::new(), |l| l.to_string());
        let mut row =
            vec![r.index.to_string(), r.name.clone(), r.task.clone(), r.setting.clone(), r.seed.to_string(), learned];
        row.extend(COLUMNS.iter().map(|c| (c.value)(r).map_or(String::new(), |v| v.to_string())));
        row.extend([r.resumed_from.to_string(), r.host.clone(), criteria_names(&r.measures.criteria_failed())]);
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

fn markdown(
    plan: &Plan,
    groups: &[Group<'_>],
    results: &[TaskResult],
    missing: &[String],
    figures: &[PathBuf],
    out: &Path,
) -> String {
    let mut s = String::new();
    let folds = plan.tasks.iter().filter_map(|t| t.fold).max().map(|f| f + 1);
    let total: f64 = results.iter().map(|r| r.wall_time_s).sum();
    let longest = results.iter().map(|r| r.wall_time_s).fold(0.0, f64::max);
    let _ = writeln!(s, "# Sweep {}\n", plan.sweep_file.display());
    let _ = writeln!(
        s,
        "{} of {} tasks finished ({} recordings x {} settings x {} seeds{}); task wall time {:.0} s in total, {:.0} s \
         the longest. Each cell is min / median / max over the {}; ratios are IRL over real, measured on the best \
         iteration's fresh rollouts against all real traces (docs/sweeps.md).\n",
        results.len(),
        plan.tasks.len(),
        plan.task_names().len(),
        plan.setting_names().len(),
        plan.tasks.iter().map(|t| t.seed).collect::<std::collections::BTreeSet<_>>().len(),
        folds.map_or(String::new(), |k| format!(" x {k} folds")),
        total,
        longest,
        if folds.is_some() { "seeds and folds" } else { "seeds" }
    );
    let _ = write!(s, "| recording | setting | seeds |");
    for c in &COLUMNS {
        let _ = write!(s, " {} |", c.header);
    }
    let _ = writeln!(s, " verdict | every criterion |");
    let _ = writeln!(s, "|{}", "---|".repeat(COLUMNS.len() + 5));
    for g in groups {
        let _ = write!(s, "| {} | {} | {}/{} |", g.task, g.setting, g.results.len(), g.planned);
        for c in &COLUMNS {
            let cell = spread(&g.values(c)).map_or("-".to_string(), |(lo, med, hi)| {
                format!("{} / {} / {}", formatted(lo, c.format), formatted(med, c.format), formatted(hi, c.format))
            });
            let _ = write!(s, " {cell} |");
        }
        let with_verdict = g.results.iter().filter(|r| r.measures.irl_learned.is_some()).count();
        let learned = g.results.iter().filter(|r| r.measures.irl_learned == Some(true)).count();
        let _ =
            writeln!(s, " {learned}/{with_verdict} learned | {}/{} |", g.meeting_every_criterion(), g.results.len());
    }
    let _ = writeln!(
        s,
        "\nEvery criterion: {} (the best iteration's; tasks.csv names the criteria each task misses).",
        FidelityCriteria::default().description()
    );
    if groups.iter().any(|g| g.results.iter().any(|r| r.measures.iteration_outcomes.is_some())) {
        s.push_str(&iterations_markdown(groups));
    }
    if !missing.is_empty() {
        let _ = writeln!(s, "\nNot finished ({}): {}.", missing.len(), missing.join(", "));
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures {
            let rel = f.strip_prefix(out).unwrap_or(f);
            let name = rel.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let _ = writeln!(s, "![{name}: the main measures over seeds, per setting]({})\n", rel.display());
        }
    }
    s
}

/// The section on the runs that measured every iteration
/// (`iteration_fidelity`): how often the picked iteration meets every
/// criterion against how often some iteration of the run does (the most
/// any pick could deliver).
fn iterations_markdown(groups: &[Group<'_>]) -> String {
    let mut s = String::from(
        "\n## Every iteration\n\nRuns that compared every iteration's policy with the real traces \
         (`iteration_fidelity`; iterations.csv has every iteration). A pick can do no better than the runs in \
         which some iteration meets every criterion.\n\n| recording | setting | runs | picked meets every criterion \
         | some iteration does | iterations that do, median share |\n|---|---|---|---|---|---|\n",
    );
    for g in groups {
        let runs: Vec<&[IterationOutcome]> =
            g.results.iter().filter_map(|r| r.measures.iteration_outcomes.as_deref()).collect();
        if runs.is_empty() {
            continue;
        }
        let meets = |o: &IterationOutcome| o.criteria_failed.is_empty();
        let picked = runs.iter().filter(|run| run.iter().any(|o| o.picked && meets(o))).count();
        let some = runs.iter().filter(|run| run.iter().any(meets)).count();
        let shares: Vec<f64> =
            runs.iter().map(|run| run.iter().filter(|o| meets(o)).count() as f64 / run.len().max(1) as f64).collect();
        let share = spread(&shares).map_or("-".into(), |(_, median, _)| formatted(median, Format::Percent));
        let _ = writeln!(s, "| {} | {} | {} | {picked} | {some} | {share} |", g.task, g.setting, runs.len());
    }
    s
}

/// `iterations.csv`: one row per iteration of every run that measured
/// them all.
fn iterations_csv(results: &[TaskResult]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let header = [
        "name",
        "task",
        "setting",
        "seed",
        "iteration",
        "picked",
        "holdout_walk_score",
        "holdout_procrustes",
        "holdout_log_likelihood",
        "holdout_speed_ks",
        "gradient_norm",
        "success",
        "route",
        "length_ratio",
        "speed_ratio",
        "time_ratio",
        "speed_ks",
        "min_clearance_m",
        "clear_steps",
        "clearance_ks",
        "shape_energy",
        "unlike_any_real",
        "procrustes",
        "procrustes_baseline",
        "criteria_failed",
    ];
    w.write_record(header).map_err(|e| e.to_string())?;
    let cell = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in results {
        for o in r.measures.iteration_outcomes.iter().flatten() {
            let (f, p) = (&o.fidelity, &o.fidelity.paths);
            let row = [
                r.name.clone(),
                r.task.clone(),
                r.setting.clone(),
                r.seed.to_string(),
                f.iteration.to_string(),
                o.picked.to_string(),
                cell(o.holdout_walk_score),
                cell(o.holdout_procrustes),
                cell(o.holdout_log_likelihood),
                cell(o.holdout_speed_ks),
                o.gradient_norm.to_string(),
                f.success.to_string(),
                f.route.to_string(),
                cell(p.length_ratio),
                cell(p.speed_ratio),
                cell(p.time_ratio),
                cell(p.speed_ks),
                cell(p.min_clearance),
                cell(p.clear_steps),
                cell(p.clearance_ks),
                cell(p.shape_energy),
                cell(p.unlike_any_real),
                cell(f.procrustes),
                cell(r.measures.procrustes_baseline),
                criteria_names(&o.criteria_failed),
            ];
            w.write_record(&row).map_err(|e| e.to_string())?;
        }
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// The folds of one task, setting and seed of a cross-validating sweep.
struct PooledSeed<'a> {
    task: &'a str,
    setting: &'a str,
    seed: u64,
    /// Folds with a result.
    done: usize,
    /// Folds planned.
    planned: usize,
    /// The pooled likelihoods, once every fold is done.
    pooled: Option<CrossValidationSummary>,
}

/// Every task, setting and seed whose tasks are folds, with the pooled
/// likelihoods of those whose folds are all done (the same pooling as
/// `pedirl crossval`).
fn pooled_folds<'a>(plan: &'a Plan, results: &'a [TaskResult]) -> Vec<PooledSeed<'a>> {
    let mut out = Vec::new();
    for task in plan.task_names() {
        for setting in plan.setting_names() {
            let seeds: std::collections::BTreeSet<u64> = plan
                .tasks
                .iter()
                .filter(|t| t.task == task && t.setting == setting && t.fold.is_some())
                .map(|t| t.seed)
                .collect();
            for seed in seeds {
                let planned = plan
                    .tasks
                    .iter()
                    .filter(|t| t.task == task && t.setting == setting && t.seed == seed && t.fold.is_some())
                    .count();
                let folds: Vec<FoldOutcome> = results
                    .iter()
                    .filter(|r| r.task == task && r.setting == setting && r.seed == seed)
                    .filter_map(|r| {
                        Some(FoldOutcome {
                            fold: r.fold?,
                            dir: r.name.clone(),
                            best_iteration: r.measures.best_iteration,
                            success_rate: r.measures.success_irl,
                            route_share: r.measures.route_irl,
                            fidelity: r.fidelity.clone()?,
                        })
                    })
                    .collect();
                let done = folds.len();
                let demonstrations = folds.iter().map(|f| f.fidelity.held_out_demonstrations).sum();
                let pooled =
                    (done == planned).then(|| CrossValidationSummary::pool(task.to_string(), demonstrations, folds));
                out.push(PooledSeed { task, setting, seed, done, planned, pooled });
            }
        }
    }
    out
}

fn crossval_csv(pooled: &[PooledSeed<'_>]) -> Result<Vec<u8>, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "task",
        "setting",
        "seed",
        "folds_done",
        "folds",
        "demonstrations",
        "held_out_steps",
        "irl",
        "irl_calibrated",
        "irl_iteration_0",
        "baseline",
        "uniform",
        "learned",
        "folds_learned",
    ])
    .map_err(|e| e.to_string())?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for p in pooled {
        let mut row = vec![
            p.task.to_string(),
            p.setting.to_string(),
            p.seed.to_string(),
            p.done.to_string(),
            p.planned.to_string(),
        ];
        match &p.pooled {
            Some(c) => row.extend([
                c.demonstrations.to_string(),
                c.held_out_steps.to_string(),
                opt(c.irl),
                opt(c.irl_calibrated),
                opt(c.irl_iteration_0),
                opt(c.baseline),
                c.uniform.to_string(),
                c.irl_learned().to_string(),
                c.folds_learned().to_string(),
            ]),
            None => row.extend(std::iter::repeat_n(String::new(), 9)),
        }
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())
}

/// The cross-validation section of `sweep.md`: per recording and setting,
/// min / median / max over the seeds of the pooled likelihoods.
fn crossval_markdown(plan: &Plan, pooled: &[PooledSeed<'_>]) -> String {
    let mut s = String::new();
    let folds = pooled.iter().map(|p| p.planned).max().unwrap_or(0);
    let _ = writeln!(
        s,
        "\n## Cross-validation ({folds} folds)\n\nPer seed, the held-out log-likelihood per step pooled over its {folds} \
         folds (every demonstration held out once, as `pedirl crossval`); each cell is min / median / max over the \
         seeds whose folds are all done; gain is calibrated IRL minus the better of uniform choice and the baseline \
         (crossval.csv has every seed).\n"
    );
    let _ = writeln!(
        s,
        "| recording | setting | seeds | IRL at its temperature | IRL calibrated | iteration 0 | baseline | gain | \
         verdict | folds learned |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    for task in plan.task_names() {
        for setting in plan.setting_names() {
            let mine: Vec<&PooledSeed<'_>> = pooled.iter().filter(|p| p.task == task && p.setting == setting).collect();
            if mine.is_empty() {
                continue;
            }
            let done: Vec<&CrossValidationSummary> = mine.iter().filter_map(|p| p.pooled.as_ref()).collect();
            let cell = |value: &dyn Fn(&CrossValidationSummary) -> Option<f64>| {
                let values: Vec<f64> = done.iter().filter_map(|c| value(c)).collect();
                spread(&values).map_or("-".to_string(), |(lo, med, hi)| format!("{lo:.3} / {med:.3} / {hi:.3}"))
            };
            let gain = |c: &CrossValidationSummary| {
                c.irl_calibrated.or(c.irl).map(|l| l - c.baseline.map_or(c.uniform, |b| b.max(c.uniform)))
            };
            let learned = done.iter().filter(|c| c.irl_learned()).count();
            let folds_learned: usize = done.iter().map(|c| c.folds_learned()).sum();
            let folds_total: usize = done.iter().map(|c| c.folds).sum();
            let _ = writeln!(
                s,
                "| {task} | {setting} | {}/{} | {} | {} | {} | {} | {} | {learned}/{} learned | {folds_learned}/{folds_total} |",
                done.len(),
                mine.len(),
                cell(&|c| c.irl),
                cell(&|c| c.irl_calibrated),
                cell(&|c| c.irl_iteration_0),
                cell(&|c| c.baseline),
                cell(&gain),
                done.len()
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_min_median_max() {
        assert_eq!(spread(&[3.0, 1.0, 2.0]), Some((1.0, 2.0, 3.0)));
        assert_eq!(spread(&[4.0, 1.0]), Some((1.0, 2.5, 4.0)));
        assert_eq!(spread(&[]), None);
    }

    #[test]
    fn cells_are_formatted_by_kind() {
        assert_eq!(formatted(0.92, Format::Percent), "92%");
        assert_eq!(formatted(0.9964, Format::PercentTenths), "99.6%");
        assert_eq!(formatted(1.2345, Format::Fixed(2)), "1.23");
        assert_eq!(formatted(0.00234, Format::Scientific), "2.3e-3");
    }
}
