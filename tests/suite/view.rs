//! `pedirl view`: the rerun recording of an IRL run, checked with rerun's
//! own decoder and, when it is installed, the `rerun` command line of the
//! matching version (`rerun rrd verify`, `rerun rrd print`).

use assert_cmd::Command;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").expect("binary is built")
}

#[cfg(not(feature = "rerun"))]
#[test]
fn without_the_rerun_feature_view_says_how_to_build_it() {
    let out = pedirl().args(["view", "runs/irl"]).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("--features rerun") && err.contains("runs/irl"), "{err}");
}

#[cfg(feature = "rerun")]
mod with_rerun {
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};
    use std::process::Output;

    use pedirl::view::{entity, read_summary, viewer_version, RecordingSummary, Walker};

    use super::*;

    const EPISODES: u64 = 3;

    /// The rerun command line to check files with: `PEDIRL_RERUN_CLI`, else
    /// `rerun` on PATH; `None` (after printing why) when neither runs,
    /// unless `PEDIRL_REQUIRE_RERUN_CLI=1` makes that a failure (CI).
    fn rerun_cli() -> Option<PathBuf> {
        let cli = std::env::var_os("PEDIRL_RERUN_CLI").map_or_else(|| PathBuf::from("rerun"), PathBuf::from);
        match std::process::Command::new(&cli).arg("--version").env("CI", "1").output() {
            Ok(out) if out.status.success() => {
                let version = String::from_utf8_lossy(&out.stdout).into_owned();
                let wanted = viewer_version();
                assert!(
                    version.contains(&format!(" {wanted} ")),
                    "{} is `{}`, not version {wanted}; install rerun-sdk=={wanted}",
                    cli.display(),
                    version.lines().next().unwrap_or_default()
                );
                Some(cli)
            }
            result => {
                let why = format!("the rerun CLI `{}` does not run ({result:?})", cli.display());
                assert!(
                    std::env::var("PEDIRL_REQUIRE_RERUN_CLI").as_deref() != Ok("1"),
                    "{why}, and PEDIRL_REQUIRE_RERUN_CLI=1 requires it: pip install rerun-sdk=={}",
                    viewer_version()
                );
                println!("skipping the rerun CLI checks: {why} (pip install rerun-sdk=={})", viewer_version());
                None
            }
        }
    }

    fn rerun(cli: &Path, args: &[&str], file: &Path) -> Output {
        // CI=1: the CLI sends no usage data.
        let out = std::process::Command::new(cli).args(args).arg(file).env("CI", "1").output().unwrap();
        assert!(out.status.success(), "rerun {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
        out
    }

    /// Rows per entity as `rerun rrd print` lists the chunks:
    /// `Chunk(ID) with N rows (SIZE) - /entity/path - data columns: [...]`.
    fn printed_rows(stdout: &str) -> BTreeMap<String, usize> {
        let mut rows = BTreeMap::new();
        for line in stdout.lines().filter(|l| l.starts_with("Chunk(")) {
            let parts: Vec<&str> = line.split(" - ").collect();
            let count: usize =
                parts[0].split(" with ").nth(1).and_then(|r| r.split(' ').next()).unwrap().parse().unwrap();
            *rows.entry(parts[1].trim_matches('"').to_string()).or_default() += count;
        }
        rows
    }

    fn ids(summary: &RecordingSummary, walker: Walker) -> Vec<u64> {
        let prefix = format!("/world/{}/", walker.name());
        summary.entities.keys().filter_map(|e| e.strip_prefix(&prefix)?.strip_suffix("/path")?.parse().ok()).collect()
    }

    #[test]
    fn view_writes_a_recording_that_rerun_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let run = crate::common::tiny_irl_run(dir.path());
        let out = pedirl().arg("view").arg(&run).args(["--episodes", &EPISODES.to_string()]).assert().success();
        let stdout = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
        let file = run.join("replay.rrd");
        assert!(stdout.contains(&format!("wrote {}", file.display())), "{stdout}");

        // rerun's own decoder reads it, with the scene, every path and the
        // layout (one map view, two plot views), activated on opening.
        let summary = read_summary(&file).unwrap();
        assert!(summary.blueprint_activated && summary.blueprint_entities.contains_key("/viewport"), "{summary:?}");
        let views =
            summary.blueprint_entities.keys().filter(|e| e.matches('/').count() == 2 && e.starts_with("/view/"));
        assert_eq!(views.count(), 3, "{:?}", summary.blueprint_entities);
        assert_eq!(summary.rows(entity::WORLD).static_rows, 1, "the transform that shows the map y up");
        for scene in [entity::WALLS, entity::GOAL, entity::START] {
            assert_eq!(summary.rows(scene).static_rows, 1, "{scene}");
        }
        let demos = pedirl::store::mcap::read_trajectories(Path::new("data/maze-demos.mcap")).unwrap();
        let demo_ids = ids(&summary, Walker::Demonstration);
        assert!(!demo_ids.is_empty() && demo_ids.len() <= demos.trajectories.len(), "{demo_ids:?}");
        for walker in [Walker::Baseline, Walker::Irl] {
            assert_eq!(ids(&summary, walker), (0..EPISODES).collect::<Vec<_>>(), "{walker:?}");
        }
        for walker in Walker::ALL {
            for id in ids(&summary, walker) {
                let steps = summary.rows(&entity::agent(walker, id)).temporal_rows;
                assert!(steps >= 2, "{walker:?} {id}: {steps} positions");
                // A speed for every position, a reward for every step.
                assert_eq!(summary.rows(&entity::speed(walker, id)).temporal_rows, steps, "{walker:?} {id}");
                assert_eq!(summary.rows(&entity::reward(walker, id)).temporal_rows, steps - 1, "{walker:?} {id}");
            }
        }
        let leftovers: Vec<_> = std::fs::read_dir(&run)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| pedirl::store::atomic::is_temp_name(n))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");

        // The rerun command line of the matching version agrees.
        let Some(cli) = rerun_cli() else { return };
        let verified = rerun(&cli, &["rrd", "verify"], &file);
        let said = String::from_utf8_lossy(&verified.stderr);
        assert!(said.contains("1 file verified without error"), "{said}");
        let printed = printed_rows(&String::from_utf8_lossy(&rerun(&cli, &["rrd", "print"], &file).stdout));
        for (entity, rows) in &summary.entities {
            assert_eq!(printed.get(entity), Some(&(rows.static_rows + rows.temporal_rows)), "{entity}");
        }
        // rerun prints the blueprint's chunks with the recording's.
        for (entity, rows) in &summary.blueprint_entities {
            assert_eq!(printed.get(entity), Some(rows), "blueprint {entity}");
        }
        assert_eq!(printed.len(), summary.entities.len() + summary.blueprint_entities.len(), "{printed:?}");
    }

    #[test]
    fn view_refuses_a_directory_that_is_not_a_finished_run() {
        let dir = tempfile::tempdir().unwrap();
        let out = pedirl().arg("view").arg(dir.path()).assert().failure();
        let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
        assert!(err.contains("summary.json") && err.contains("pedirl irl"), "{err}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
