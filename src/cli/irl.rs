//! `pedirl irl`: the baseline, inverse RL from demonstrations, and the
//! comparison of the two on the scenario's route test.

use std::path::PathBuf;

use clap::Args;

use super::study::{print_summary, run_study, StudyArgs};

#[derive(Debug, Args)]
pub struct IrlArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Output directory.
    #[arg(long, default_value = "runs/irl")]
    out: PathBuf,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: IrlArgs) -> anyhow::Result<()> {
    let (study, _lock) = run_study(&args.study, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&study)?);
    } else {
        print_summary(&study, &args.out);
    }
    Ok(())
}
