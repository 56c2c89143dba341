//! `pedirl rollout`.

use std::path::PathBuf;

use clap::Args;

#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// Scenario TOML file (default: the embedded assets/maze.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Q-function file written by `pedirl train` (DIR/q.bin).
    #[arg(long)]
    policy: PathBuf,
    /// Episodes to run.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    /// Seed of the start draws and the policy's choices.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output MCAP file.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(_args: RolloutArgs) -> anyhow::Result<()> {
    anyhow::bail!("rollout needs the MCAP writer")
}
