//! `pedirl scenario check`.

use std::path::PathBuf;

use clap::Subcommand;

use pedirl::scenario::Scenario;

#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Validate a scenario file and print its summary.
    Check {
        /// Scenario TOML file.
        file: PathBuf,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: ScenarioCommand) -> anyhow::Result<()> {
    match cmd {
        ScenarioCommand::Check { file, json } => {
            let scenario = Scenario::load(&file)?;
            let summary = scenario.summary(&file.display().to_string())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                let [x0, y0, x1, y1] = summary.extent;
                println!("scenario `{}` is valid ({})", summary.name, file.display());
                println!("  walls: {} polylines, {} segments", summary.wall_polylines, summary.wall_segments);
                println!("  extent: x {x0} .. {x1} m, y {y0} .. {y1} m");
                println!("  reachable area: {:.1} m^2", summary.reachable_area);
                println!("  shortest start-goal path (grid): {:.2} m", summary.shortest_path);
                println!("  state features: {}", summary.state_len);
                println!(
                    "  routes: {}",
                    scenario.routes.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", ")
                );
                println!("  Q-table: {:.1} MB", summary.q_table_bytes as f64 / 1e6);
            }
            Ok(())
        }
    }
}
