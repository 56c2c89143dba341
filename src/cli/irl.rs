//! `pedirl irl`: the baseline, inverse RL from demonstrations, and the
//! comparison of the two on the scenario's route test.

use std::path::PathBuf;

use clap::Args;

use super::study::{print_summary, StudyArgs, StudyProgress};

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
    if args.study.printed_config()? {
        return Ok(());
    }
    let study = args.study.study()?;
    let mut progress = StudyProgress::new();
    let (summary, _lock) = study.run(&args.out, args.study.resume, &mut |e| progress.show(e))?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_summary(&summary, &args.out)?;
    }
    Ok(())
}
