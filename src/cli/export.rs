//! `pedirl export`: trajectories in the formats PedPy and JuPedSim read.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use pedirl::scenario::Scenario;
use pedirl::store::ecosystem::{export, ExportFormat, Geometry};
use pedirl::store::mcap::read_trajectories;
use pedirl::study::SelectedTraces;

/// Margin of the bounding-box geometry written without --scenario, metres.
const BOUNDING_BOX_MARGIN: f64 = 1.0;

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Format to write.
    #[arg(long, value_enum)]
    format: ExportFormat,
    /// pedirl MCAP trajectory file (rollouts, imported or synthetic
    /// demonstrations).
    input: PathBuf,
    /// Output file (written atomically; nothing is written on error).
    #[arg(long)]
    out: PathBuf,
    /// Scenario (file or shipped name) whose walkable area goes into the
    /// JuPedSim file's geometry table; without it, the trajectories'
    /// bounding box widened by 1 m.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Only the trajectories the scenario's [demo_selection] selects.
    #[arg(long, requires = "scenario")]
    selected: bool,
    /// Frames per second of the frame grid (default: the file's rate, else
    /// one frame per median time step). Every sample must lie on it.
    #[arg(long)]
    frame_rate: Option<f64>,
    /// Print what was written as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    super::check_output(&args.out, &[Some(&args.input), args.scenario.as_deref()])?;
    let scenario = args.scenario.as_deref().map(Scenario::load_file_or_shipped).transpose()?;
    let mut set = read_trajectories(&args.input)?;
    let mut selected_note = None;
    if let (true, Some(s)) = (args.selected, &scenario) {
        let selected = SelectedTraces::select(s, set, &args.input)?;
        selected_note = selected.note();
        set = selected.set;
    }
    let geometry = match (&scenario, args.format) {
        (Some(s), ExportFormat::JupedsimSqlite) => {
            let area = s.walkable_area().with_context(|| format!("the walkable area of scenario `{}`", s.name))?;
            Geometry { wkt: area.wkt, bounds: area.bounds }
        }
        _ => Geometry::bounding_box(&set, BOUNDING_BOX_MARGIN),
    };
    let summary = export(&args.out, args.format, &set, args.frame_rate, &geometry)?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        if let Some(note) = selected_note {
            outln!("{note}");
        }
        outln!(
            "wrote {} ({} trajectories, {} rows, frames {} .. {} at {} fps)",
            summary.file.display(),
            summary.trajectories,
            summary.rows,
            summary.frames[0],
            summary.frames[1],
            summary.fps
        );
        if args.format == ExportFormat::JupedsimSqlite {
            match &scenario {
                Some(s) => outln!("  geometry: the walkable area of scenario `{}`", s.name),
                None => {
                    outln!("  geometry: the trajectories' bounding box plus {BOUNDING_BOX_MARGIN} m (no --scenario)")
                }
            }
        }
    }
    Ok(())
}
