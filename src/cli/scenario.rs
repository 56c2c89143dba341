//! `pedirl scenario check`, `scenario wkt` and `scenario from-wkt`.

use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;

use pedirl::scenario::Scenario;

#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Validate a scenario file and print its summary.
    Check {
        /// Scenario TOML file, or the name of a shipped scenario (maze,
        /// hermes-uo, hermes-bo, ..., eth-univ).
        file: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write a scenario's walkable area as WKT (a polygon with holes, as
    /// JuPedSim's `build_geometry` and PedPy's `WalkableArea` take it).
    Wkt {
        /// Scenario TOML file, or the name of a shipped scenario.
        file: PathBuf,
        /// Write the WKT to this file (atomically) instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Build a scenario's walls from a walkable area in WKT: every ring of
    /// the polygon becomes a closed wall whose face lies on the ring.
    FromWkt {
        /// WKT file: a POLYGON or MULTIPOLYGON, the free floor.
        wkt: PathBuf,
        /// Scenario (file or shipped name) that supplies everything but the
        /// walls: agent, start, goal, tile coding, routes, transforms.
        #[arg(long)]
        base: PathBuf,
        /// Wall thickness, metres.
        #[arg(long, default_value_t = 0.1)]
        thickness: f64,
        /// Scenario TOML to write (atomically).
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(cmd: ScenarioCommand) -> anyhow::Result<()> {
    match cmd {
        ScenarioCommand::Check { file, json } => {
            let scenario = Scenario::load_file_or_shipped(&file)?;
            let summary = scenario.summary(&file.display().to_string())?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                let [x0, y0, x1, y1] = summary.extent;
                outln!("scenario `{}` is valid ({})", summary.name, file.display());
                outln!("  walls: {} polylines, {} segments", summary.wall_polylines, summary.wall_segments);
                outln!("  extent: x {x0} .. {x1} m, y {y0} .. {y1} m");
                outln!("  reachable area: {:.1} m^2", summary.reachable_area);
                outln!("  shortest start-goal path (grid): {:.2} m", summary.shortest_path);
                outln!("  state features: {}", summary.state_len);
                outln!("  routes: {}", scenario.routes.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", "));
                outln!("  Q-table: {:.1} MB", summary.q_table_bytes as f64 / 1e6);
            }
            Ok(())
        }
        ScenarioCommand::Wkt { file, out } => {
            if let Some(out) = &out {
                super::check_output(out, &[Some(&file)])?;
            }
            let scenario = Scenario::load_file_or_shipped(&file)?;
            let area = scenario.walkable_area()?;
            match out {
                Some(out) => {
                    pedirl::store::atomic::write_bytes_atomically(&out, format!("{}\n", area.wkt).as_bytes())
                        .with_context(|| format!("writing {}", out.display()))?;
                    outln!("wrote {} (walkable area of `{}`, {:.2} m^2)", out.display(), scenario.name, area.area);
                }
                None => outln!("{}", area.wkt),
            }
            Ok(())
        }
        ScenarioCommand::FromWkt { wkt, base, thickness, out } => {
            super::check_output(&out, &[Some(&wkt), Some(&base)])?;
            let text = std::fs::read_to_string(&wkt).with_context(|| format!("cannot read {}", wkt.display()))?;
            let scenario = Scenario::load_file_or_shipped(&base)?.with_walls_from_wkt(
                &text,
                thickness,
                &wkt.display().to_string(),
            )?;
            let toml = toml::to_string(&scenario).context("writing the scenario as TOML")?;
            let header = format!(
                "# Scenario `{}` with the walls of the walkable area {} ({} m thick), written by\n\
                 # `pedirl scenario from-wkt`.\n",
                scenario.name,
                wkt.display(),
                thickness
            );
            pedirl::store::atomic::write_bytes_atomically(&out, format!("{header}{toml}").as_bytes())
                .with_context(|| format!("writing {}", out.display()))?;
            let segments = scenario.wall_segments().len();
            outln!("wrote {} ({} walls, {segments} segments)", out.display(), scenario.walls.len());
            Ok(())
        }
    }
}
