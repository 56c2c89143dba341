//! `pedirl import`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use serde::Serialize;

use pedirl::demos::import::{import_file_into, ImportOptions, ImportReport, McapSink, SpillOptions, TraceFormat};
use pedirl::scenario::Scenario;
use pedirl::store::mcap::Scene;
use pedirl::trajectory::DatasetTransform;

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// Format of the input file.
    #[arg(long, value_enum)]
    format: TraceFormat,
    /// Recording to import.
    input: PathBuf,
    /// Output MCAP file (written atomically; nothing is written on error).
    #[arg(long)]
    out: PathBuf,
    /// Scenario whose walls and goal are written into the MCAP file as its
    /// scene, and whose [demo_transform] maps the recording into its frame
    /// (see --frame).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// The frame the input's coordinates are in: `recording` (the
    /// scenario's [demo_transform] is applied) or `scenario` (already in
    /// the scenario's frame, e.g. JuPedSim output run in its WKT geometry:
    /// no transform). Default with --scenario: recording, but scenario for
    /// MCAP and JuPedSim SQLite input.
    #[arg(long, value_enum, requires = "scenario")]
    frame: Option<Frame>,
    /// Import options (TOML, see docs/import.md); the flags below override it.
    #[arg(long)]
    options: Option<PathBuf>,
    /// Recorded frames per second (default: 16 for juelich, 2.5 for eth).
    #[arg(long)]
    frame_rate: Option<f64>,
    /// Difference of frame numbers between recorded frames.
    #[arg(long)]
    frame_step: Option<u32>,
    /// Metres per file unit (default: the format's unit).
    #[arg(long)]
    unit_scale: Option<f64>,
    /// Missing frames per gap that are interpolated (0: every gap is an error).
    #[arg(long)]
    max_gap_frames: Option<u32>,
    /// Speed between samples above which the file is rejected, m/s.
    #[arg(long)]
    max_speed: Option<f64>,
    /// CSV field delimiter.
    #[arg(long)]
    csv_delimiter: Option<char>,
    /// CSV pedestrian id column.
    #[arg(long)]
    csv_id: Option<String>,
    /// CSV time column (seconds).
    #[arg(long)]
    csv_time: Option<String>,
    /// CSV frame column.
    #[arg(long)]
    csv_frame: Option<String>,
    /// CSV x column.
    #[arg(long)]
    csv_x: Option<String>,
    /// CSV y column.
    #[arg(long)]
    csv_y: Option<String>,
    /// Print the import report as JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// The frame of the input's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
enum Frame {
    /// The recording's own: the scenario's [demo_transform] maps it.
    Recording,
    /// The scenario's already: no transform beyond the unit.
    Scenario,
}

impl Frame {
    /// The default for `format` when --frame is not given: pedirl's own
    /// MCAP files and JuPedSim runs in a pedirl geometry are in the
    /// scenario's frame, recordings are not.
    fn default_for(format: TraceFormat) -> Self {
        match format {
            TraceFormat::Mcap | TraceFormat::JupedsimSqlite => Frame::Scenario,
            TraceFormat::Juelich | TraceFormat::Csv | TraceFormat::Eth => Frame::Recording,
        }
    }
}

/// `--json` output: the frame and where the transform came from, then the
/// import report.
#[derive(Debug, Serialize)]
struct JsonReport<'a> {
    frame: Option<Frame>,
    transform_from: &'a str,
    #[serde(flatten)]
    report: &'a ImportReport,
}

pub fn run(args: ImportArgs) -> anyhow::Result<()> {
    super::check_output(&args.out, &[Some(&args.input), args.scenario.as_deref(), args.options.as_deref()])?;
    let scenario = args.scenario.as_deref().map(Scenario::load_file_or_shipped).transpose()?;
    let frame = scenario.as_ref().map(|_| args.frame.unwrap_or(Frame::default_for(args.format)));
    let (options, transform_from) = import_options(&args, scenario.as_ref(), frame)?;
    let walls = scenario.as_ref().map(Scenario::wall_segments).unwrap_or_default();
    let scene = scenario.as_ref().map(|s| Scene { walls: &walls, goal: Some(s.goal), agent_radius: s.agent.radius });
    // An MCAP input keeps its own description; a recording says which
    // scenario's frame it was moved into.
    let suffix = match &scenario {
        Some(s) if args.format != TraceFormat::Mcap => format!(" in the frame of scenario `{}`", s.name),
        _ => String::new(),
    };
    // Streamed into the output one trajectory at a time, the rows sorted
    // by pedestrian through temporary files beside the output (a disk
    // that takes the output; the temporary folder may be memory).
    let spill = SpillOptions { dir: Some(spill_dir(&args.out)), ..SpillOptions::default() };
    let mut sink = McapSink::new(&args.out, scene, suffix);
    let report = import_file_into(&args.input, args.format, &options, &spill, &mut sink)?;
    let written = sink.finish()?;

    if args.json {
        let json = JsonReport { frame, transform_from: &transform_from, report: &report };
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print_report(&report)?;
        print_transform(&report, frame, &transform_from)?;
        outln!("wrote {} ({written} trajectories)", args.out.display());
    }
    Ok(())
}

/// The folder of `out` (the working directory for a bare file name).
fn spill_dir(out: &Path) -> PathBuf {
    match out.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The options file (or defaults), the scenario's transform when the input
/// is in the recording's frame, then the flags; and where the transform
/// came from, in words.
fn import_options(
    args: &ImportArgs,
    scenario: Option<&Scenario>,
    frame: Option<Frame>,
) -> anyhow::Result<(ImportOptions, String)> {
    let mut options = match &args.options {
        Some(path) => read_options(path)?,
        None => ImportOptions::default(),
    };
    let mut from = match &args.options {
        Some(path) if options.transform != DatasetTransform::default() => {
            format!("the options file {}'s [transform]", path.display())
        }
        _ => "no transform: the format's own unit".to_string(),
    };
    if let (Some(s), Some(frame)) = (scenario, frame) {
        let has_transform = s.demo_transform != DatasetTransform::default();
        // `--unit-scale 1 --scenario S` once still swapped, flipped and
        // shifted by S's transform without a word: with a transform to
        // apply, a unit scale without --frame is ambiguous.
        if has_transform && args.frame.is_none() && args.unit_scale.is_some() && frame == Frame::Recording {
            bail!(
                "--unit-scale with --scenario `{}`, whose [demo_transform] also scales, swaps, mirrors or shifts: \
                 say --frame recording to apply that transform (with your unit scale) or --frame scenario if \
                 the traces are already in the scenario's frame",
                s.name
            );
        }
        match frame {
            Frame::Recording if has_transform => {
                if options.transform != DatasetTransform::default() {
                    bail!(
                        "both the options file's [transform] and scenario `{}`'s [demo_transform] set a transform; keep one",
                        s.name
                    );
                }
                options.transform = s.demo_transform;
                from = format!("scenario `{}`'s [demo_transform] (--frame recording)", s.name);
            }
            Frame::Recording => {
                from = format!("scenario `{}` has no [demo_transform]: {from}", s.name);
            }
            Frame::Scenario => {
                from = format!("input already in scenario `{}`'s frame (--frame scenario): {from}", s.name);
            }
        }
    }
    if let Some(v) = args.frame_rate {
        options.frame_rate = Some(v);
    }
    if let Some(v) = args.frame_step {
        options.frame_step = Some(v);
    }
    if let Some(v) = args.unit_scale {
        options.transform.unit_scale = Some(v);
        from = format!("{from}, unit scale from --unit-scale");
    }
    if let Some(v) = args.max_gap_frames {
        options.repair.max_gap_frames = v;
    }
    if let Some(v) = args.max_speed {
        options.max_speed = v;
    }
    if let Some(v) = args.csv_delimiter {
        options.csv.delimiter = v;
    }
    for (flag, field) in [
        (&args.csv_id, &mut options.csv.id),
        (&args.csv_time, &mut options.csv.time),
        (&args.csv_frame, &mut options.csv.frame),
        (&args.csv_x, &mut options.csv.x),
        (&args.csv_y, &mut options.csv.y),
    ] {
        if let Some(name) = flag {
            field.clone_from(name);
        }
    }
    Ok((options, from))
}

/// Every transform step applied, and where the transform came from.
fn print_transform(r: &ImportReport, frame: Option<Frame>, from: &str) -> Result<(), super::StdoutError> {
    let frame = match frame {
        Some(Frame::Recording) => "recording",
        Some(Frame::Scenario) => "scenario",
        None => "file (no --scenario)",
    };
    let steps = if r.transform.is_identity() { "none".to_string() } else { r.transform.steps.join(", then ") };
    outln!("  frame: {frame}; transform from {from}");
    outln!("  transform applied: {steps}");
    Ok(())
}

fn read_options(path: &Path) -> anyhow::Result<ImportOptions> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read import options {}", path.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("import options {}: {e}", path.display()))
}

fn print_report(r: &ImportReport) -> Result<(), super::StdoutError> {
    outln!("imported {} ({}, layout {})", r.file.display(), r.format.name(), r.layout);
    let rate = match (r.frame_rate, r.frame_step) {
        (Some(rate), Some(step)) => format!("{rate} fps, frame step {step}, "),
        (Some(rate), None) => format!("{rate} Hz, "),
        _ => String::new(),
    };
    outln!("  {rate}unit {} m, {} comment/blank lines ignored", r.unit_scale, r.lines_ignored);
    outln!("  pedestrians: {} read, {} kept", r.pedestrians_read, r.pedestrians_kept);
    outln!("  samples: {} read, {} kept", r.samples_read, r.samples_kept);
    if r.repairs.is_empty() {
        outln!("  repairs and drops: none");
    }
    for repair in &r.repairs {
        let shown: Vec<String> = repair.pedestrians.iter().take(10).map(u64::to_string).collect();
        let more = repair.pedestrians.len().saturating_sub(shown.len());
        let more = if more > 0 { format!(" and {more} more") } else { String::new() };
        outln!(
            "  {}: {} times, {} samples, pedestrians {}{more} ({})",
            serde_json::to_value(repair.kind).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default(),
            repair.count,
            repair.samples,
            shown.join(", "),
            repair.reason
        );
    }
    Ok(())
}
