//! `pedirl import`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Args;

use pedirl::demos::import::{import_file, ImportOptions, ImportReport, TraceFormat};
use pedirl::scenario::Scenario;
use pedirl::store::mcap::{write_trajectories, Scene};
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
    /// Scenario whose [demo_transform] maps the recording into its frame
    /// (not applied to MCAP input, which is pedirl's own metres) and whose
    /// walls and goal are written into the MCAP file as its scene.
    #[arg(long)]
    scenario: Option<PathBuf>,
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

pub fn run(args: ImportArgs) -> anyhow::Result<()> {
    super::check_output(&args.out, &[Some(&args.input), args.scenario.as_deref(), args.options.as_deref()])?;
    let scenario = args.scenario.as_deref().map(Scenario::load_file_or_shipped).transpose()?;
    let options = import_options(&args, scenario.as_ref())?;
    let (mut set, report) = import_file(&args.input, args.format, &options)?;

    let walls = scenario.as_ref().map(Scenario::wall_segments).unwrap_or_default();
    let scene = scenario.as_ref().map(|s| Scene { walls: &walls, goal: Some(s.goal), agent_radius: s.agent.radius });
    if let Some(s) = &scenario {
        if args.format != TraceFormat::Mcap {
            set.description = format!("{} in the frame of scenario `{}`", set.description, s.name);
        }
    }
    write_trajectories(&args.out, &set, scene.as_ref())?;

    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report)?;
        if let (Some(s), TraceFormat::Mcap) = (&scenario, args.format) {
            outln!(
                "  note: MCAP input is not moved by the scenario's demo_transform; only the scene of `{}` was added",
                s.name
            );
        }
        outln!("wrote {} ({} trajectories)", args.out.display(), set.trajectories.len());
    }
    Ok(())
}

/// The options file (or defaults), the scenario's transform, then the flags.
fn import_options(args: &ImportArgs, scenario: Option<&Scenario>) -> anyhow::Result<ImportOptions> {
    let mut options = match &args.options {
        Some(path) => read_options(path)?,
        None => ImportOptions::default(),
    };
    if let Some(s) = scenario {
        // MCAP files are pedirl's own: already metres, usually already in
        // the scenario frame, so the recording's transform does not apply.
        if args.format != TraceFormat::Mcap && s.demo_transform != DatasetTransform::default() {
            if options.transform != DatasetTransform::default() {
                bail!(
                    "both the options file's [transform] and scenario `{}`'s [demo_transform] set a transform; keep one",
                    s.name
                );
            }
            options.transform = s.demo_transform;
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
    Ok(options)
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
