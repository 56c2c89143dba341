//! `pedirl scenario check`.

use std::path::PathBuf;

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
    }
}
