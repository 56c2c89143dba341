//! The report of grid experiments: report.md, summary.json, curves.csv and
//! SVG figures (true and recovered reward heat maps, convergence curves).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::experiment::{ExperimentRun, Peak};
use crate::plot::{Arena, Figure, FigureStyle, Grid, HeatMap, Labels, LineChart, PlotError, Series};
use crate::store::atomic::write_bytes_atomically;

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The summary could not be serialised.
    #[error("cannot serialise the summary: {0}")]
    Json(#[from] serde_json::Error),
    /// The curves could not be written as CSV.
    #[error("cannot write the curves as CSV: {0}")]
    Csv(#[from] csv::Error),
}

/// A report: a title, the runs, and findings (one sentence each) that
/// compare them.
#[derive(Debug, Clone)]
pub struct Report {
    /// Experiment name (also the heading).
    pub name: String,
    /// What the experiment shows.
    pub description: String,
    /// The runs.
    pub runs: Vec<ExperimentRun>,
    /// Measured conclusions across the runs.
    pub findings: Vec<String>,
}

/// An extra part of a report beyond the per-run table: a heading, a
/// markdown body (usually a table), an optional chart (written as
/// `<file>.svg`) and the section's numbers for summary.json.
#[derive(Debug, Clone)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Markdown body.
    pub markdown: String,
    /// A chart and its file stem.
    pub chart: Option<(String, LineChart)>,
    /// The measured numbers behind the section.
    pub data: serde_json::Value,
}

#[derive(Debug, Serialize)]
struct SectionSummary<'a> {
    title: &'a str,
    data: &'a serde_json::Value,
}

/// One run in summary.json.
#[derive(Debug, Serialize)]
struct RunSummary<'a> {
    label: &'a str,
    solver: &'a str,
    width: usize,
    height: usize,
    demos: usize,
    iterations: usize,
    final_curves: Vec<(&'a str, f64)>,
    policy_loss: f64,
    reward_loss: f64,
    true_peak: Peak,
    recovered_peak: Peak,
    true_reward: &'a [f64],
    recovered_reward: &'a [f64],
}

#[derive(Debug, Serialize)]
struct Summary<'a> {
    experiment: &'a str,
    runs: Vec<RunSummary<'a>>,
    findings: &'a [String],
    #[serde(skip_serializing_if = "Vec::is_empty")]
    sections: Vec<SectionSummary<'a>>,
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    write_bytes_atomically(path, bytes).map_err(|source| ReportError::Io { path: path.to_path_buf(), source })
}

fn heat_map(run: &ExperimentRun, reward: &[f64], title: String) -> HeatMap {
    let g = &run.grid;
    HeatMap {
        labels: Labels::new(title, "column", "row"),
        grid: Grid {
            x_range: (0.0, g.width as f64),
            y_range: (0.0, g.height as f64),
            columns: g.width,
            rows: g.height,
            values: reward.to_vec(),
        },
        colour_bar: "reward".into(),
        arena: Arena::default(),
    }
}

/// A reward as a text grid, top row first.
fn reward_table(run: &ExperimentRun, reward: &[f64]) -> String {
    let g = &run.grid;
    let mut out = String::from("|");
    for x in 0..g.width {
        let _ = write!(out, " x={x} |");
    }
    out.push_str("\n|");
    out.push_str(&"---|".repeat(g.width));
    for y in (0..g.height).rev() {
        out.push_str("\n|");
        for x in 0..g.width {
            let _ = write!(out, " {:.3} |", reward[y * g.width + x]);
        }
    }
    out.push('\n');
    out
}

/// Writes the report into `dir` (created if missing); returns the files.
pub fn write_report(dir: &Path, report: &Report, style: &FigureStyle) -> Result<Vec<PathBuf>, ReportError> {
    write_report_with_sections(dir, report, &[], style)
}

/// [`write_report`] with extra sections after the findings.
pub fn write_report_with_sections(
    dir: &Path,
    report: &Report,
    sections: &[Section],
    style: &FigureStyle,
) -> Result<Vec<PathBuf>, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io { path: dir.to_path_buf(), source })?;
    let mut files = Vec::new();
    let mut md = format!("# {}\n\n{}\n\n", report.name, report.description);
    md.push_str("| run | solver | demos | iterations | policy loss | reward loss (L2, normalised) | true peak | recovered peak |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for run in &report.runs {
        let (t, r) = (run.true_peak(), run.recovered_peak());
        let iterations = run.solution.curves.first().map_or(0, |c| c.values.len());
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} | {:.4} | ({}, {}) = {:.3} | ({}, {}) = {:.3} |",
            run.label,
            run.solver,
            run.demos,
            iterations,
            run.policy_loss,
            run.reward_loss,
            t.cell.x,
            t.cell.y,
            t.reward,
            r.cell.x,
            r.cell.y,
            r.reward
        );
    }
    if !report.findings.is_empty() {
        md.push_str("\n## Findings\n\n");
        for f in &report.findings {
            let _ = writeln!(md, "- {f}");
        }
    }
    for section in sections {
        let _ = write!(md, "\n## {}\n\n{}", section.title, section.markdown);
        if let Some((stem, chart)) = &section.chart {
            let file = format!("{stem}.svg");
            chart.write_svg(&dir.join(&file), style)?;
            let _ = writeln!(md, "\n![{}]({file})", section.title);
            files.push(dir.join(file));
        }
    }
    let mut series = Vec::new();
    for (k, run) in report.runs.iter().enumerate() {
        let true_svg = format!("reward_true_{k}.svg");
        let rec_svg = format!("reward_recovered_{k}.svg");
        heat_map(run, &run.true_reward, format!("true reward ({})", run.label))
            .write_svg(&dir.join(&true_svg), style)?;
        heat_map(run, &run.solution.reward, format!("recovered reward ({}, {})", run.label, run.solver))
            .write_svg(&dir.join(&rec_svg), style)?;
        files.push(dir.join(true_svg.as_str()));
        files.push(dir.join(rec_svg.as_str()));
        let _ = write!(
            md,
            "\n## {}\n\n![true reward]({true_svg}) ![recovered reward]({rec_svg})\n\nTrue reward (top row first):\n\n{}\nRecovered reward:\n\n{}",
            run.label,
            reward_table(run, &run.true_reward),
            reward_table(run, &run.solution.reward)
        );
        for c in &run.solution.curves {
            let points = c.values.iter().enumerate().map(|(i, &v)| [(i + 1) as f64, v]).collect();
            series.push(Series::new(format!("{}: {}", run.label, c.name), points));
        }
    }
    if !series.is_empty() {
        let chart =
            LineChart::new(Labels::new(format!("{}: convergence", report.name), "iteration", "value"), series.clone());
        chart.write_svg(&dir.join("convergence.svg"), style)?;
        files.push(dir.join("convergence.svg"));
        md.push_str("\n## Convergence\n\n![convergence](convergence.svg)\n\nValues per iteration in curves.csv.\n");
    }
    write(&dir.join("curves.csv"), &curves_csv(&series)?)?;
    files.push(dir.join("curves.csv"));
    let summary = Summary {
        experiment: &report.name,
        runs: report.runs.iter().map(run_summary).collect(),
        findings: &report.findings,
        sections: sections.iter().map(|s| SectionSummary { title: &s.title, data: &s.data }).collect(),
    };
    write(&dir.join("summary.json"), serde_json::to_string_pretty(&summary)?.as_bytes())?;
    files.push(dir.join("summary.json"));
    write(&dir.join("report.md"), md.as_bytes())?;
    files.push(dir.join("report.md"));
    Ok(files)
}

fn run_summary(run: &ExperimentRun) -> RunSummary<'_> {
    RunSummary {
        label: &run.label,
        solver: &run.solver,
        width: run.grid.width,
        height: run.grid.height,
        demos: run.demos,
        iterations: run.solution.curves.first().map_or(0, |c| c.values.len()),
        final_curves: run.solution.curves.iter().filter_map(|c| Some((c.name.as_str(), *c.values.last()?))).collect(),
        policy_loss: run.policy_loss,
        reward_loss: run.reward_loss,
        true_peak: run.true_peak(),
        recovered_peak: run.recovered_peak(),
        true_reward: &run.true_reward,
        recovered_reward: &run.solution.reward,
    }
}

/// `iteration,<series 1>,<series 2>,...`; a shorter series leaves blanks.
fn curves_csv(series: &[Series]) -> Result<Vec<u8>, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["iteration".to_string()];
    header.extend(series.iter().map(|s| s.name.clone()));
    w.write_record(&header)?;
    let rows = series.iter().map(|s| s.points.len()).max().unwrap_or(0);
    for i in 0..rows {
        let mut record = vec![(i + 1).to_string()];
        record.extend(series.iter().map(|s| s.points.get(i).map_or(String::new(), |p| p[1].to_string())));
        w.write_record(&record)?;
    }
    w.into_inner().map_err(|e| ReportError::Io { path: PathBuf::from("curves.csv"), source: e.into_error() })
}
