//! `pedirl sweep` (issue 16): bad sweep files refused before anything
//! runs; a sweep run locally, skipping what is done and collected; and the
//! same small sweep (the maze and a HERMES set, 2 seeds, a short protocol)
//! on a real Slurm cluster as a job array with one task requeued mid-run,
//! which must resume from its checkpoint and give, like every other task,
//! the very numbers of the same task run locally.

use std::path::{Path, PathBuf};
use std::process::Command as Std;
use std::time::{Duration, Instant};

use assert_cmd::Command;

use crate::common;

fn pedirl() -> Command {
    Command::cargo_bin("pedirl").unwrap()
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A protocol short enough for a test (seconds per task), as sweep
/// settings.
const SHORT: &str = "[settings]\ncompare_rollouts = 20\nirl.iterations = 6\nirl.first_episodes = 200\n\
                     irl.episodes = 80\nirl.rollouts = 20\nirl.prototypes.count = 16\n\
                     baseline.training.episodes = 200\n";

/// The maze task, its demonstrations named relative to the sweep file in
/// `dir`.
fn maze_task(dir: &Path) -> String {
    let demos = repo("data/maze-demos.mcap");
    let rel = pathdiff(&demos, dir);
    format!("[[task]]\nname = \"maze\"\ndemos = \"{}\"\n", rel.display())
}

/// `path` relative to `base` (both absolute): `../` up to their common
/// prefix.
fn pathdiff(path: &Path, base: &Path) -> PathBuf {
    let (p, b): (Vec<_>, Vec<_>) = (path.components().collect(), base.components().collect());
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    out
}

/// Plans `text` as `dir/NAME.toml`; the output of `sweep plan`.
fn plan(dir: &Path, name: &str, text: &str, out: &Path) -> assert_cmd::assert::Assert {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    pedirl().current_dir(dir).args(["sweep", "plan"]).arg(&file).arg("--out").arg(out).assert()
}

/// A bad sweep file is refused with its name and the key, and nothing is
/// written.
fn refused(text: &str, key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let assert = plan(dir.path(), "bad", text, &out).failure();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("bad.toml") && stderr.contains(key), "`{key}` and the file named in: {stderr}");
    assert!(!out.exists(), "nothing may be written for a refused sweep file");
}

#[test]
fn bad_sweep_files_are_refused_naming_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let maze = maze_task(dir.path());
    // These resolve against the temporary folder of `refused`, not this
    // one: an absolute path keeps the maze task valid there.
    let maze_abs = format!("[[task]]\nname = \"maze\"\ndemos = \"{}\"\n", repo("data/maze-demos.mcap").display());
    assert!(maze.contains("maze-demos.mcap"));
    // An unknown study option, in the settings and in the grid.
    refused(&format!("seeds = [0]\n[settings]\nirl.learning_rat = 0.5\n{maze_abs}"), "irl.learning_rat");
    refused(&format!("seeds = [0]\n[grid]\nirl.soft_q.gama = [0.9, 0.95]\n{maze_abs}"), "irl.soft_q.gama");
    // An unknown key of the sweep file itself.
    refused(&format!("seeds = [0]\nsede = 3\n{maze_abs}"), "sede");
    // An empty grid, and a grid key without values.
    refused(&format!("seeds = [0]\n[grid]\n{maze_abs}"), "grid");
    refused(&format!("seeds = [0]\n[grid]\nirl.learning_rate = []\n{maze_abs}"), "irl.learning_rate");
    // No seeds.
    refused(&format!("seeds = []\n{maze_abs}"), "seeds");
    // Missing files: demonstrations, a recording to import, a scenario.
    refused("seeds = [0]\n[[task]]\nname = \"gone\"\ndemos = \"no-such.mcap\"\n", "demos");
    refused(
        "seeds = [0]\n[[task]]\nname = \"gone\"\nscenario = \"hermes-bo\"\n\
         import = { format = \"juelich\", file = \"missing/bo.txt\" }\n",
        "import.file",
    );
    refused(
        &format!(
            "seeds = [0]\n[[task]]\nname = \"x\"\nscenario = \"nowhere.toml\"\ndemos = \"{}\"\n",
            repo("data/maze-demos.mcap").display()
        ),
        "scenario",
    );
    // An environment variable that is not set and has no default.
    refused(
        "seeds = [0]\n[[task]]\nname = \"x\"\ndemos = \"${PEDIRL_SURELY_UNSET_VAR}/a.mcap\"\n",
        "PEDIRL_SURELY_UNSET_VAR",
    );
    // A duplicate task name, and a duplicate variant name.
    refused(&format!("seeds = [0]\n{maze_abs}{maze_abs}"), "duplicate task name");
    refused(
        &format!("seeds = [0]\n[[variant]]\nname = \"a\"\n[[variant]]\nname = \"a\"\n{maze_abs}"),
        "duplicate variant name",
    );
    // Folds below 2, and folds beside a hold-out of the settings.
    refused(&format!("seeds = [0]\nfolds = 1\n{maze_abs}"), "folds");
    refused(&format!("seeds = [0]\nfolds = 3\n[settings]\nirl.holdout = 0.3\n{maze_abs}"), "folds");
    // A key the sweep sets itself.
    refused(&format!("seeds = [0]\n[settings]\nseed = 3\n{maze_abs}"), "settings.seed");
    // Tasks included from a file that is not there, or from the file
    // itself; a kept task that no file has.
    refused(&format!("seeds = [0]\ninclude_tasks = [\"gone.toml\"]\n{maze_abs}"), "include_tasks[0]");
    refused("seeds = [0]\ninclude_tasks = [\"bad.toml\"]\n", "loop");
    refused(&format!("seeds = [0]\nonly_tasks = [\"maze\", \"uo-050\"]\n{maze_abs}"), "no task `uo-050`");
    // No task at all.
    refused("seeds = [0]\n", "no [[task]] and no include_tasks");
}

#[test]
fn a_sweep_runs_locally_skips_what_is_done_and_collects() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    // Two grid values x two seeds of the maze, the tiniest protocol. It
    // pins a setting to the value that is the serde default but not the
    // fast protocol's (walk_score_window 1 against 3): the task's
    // config.toml must still read back as planned, or the task refuses.
    let text = format!(
        "seeds = [3, 4]\n[settings]\ncompare_rollouts = 5\nirl.iterations = 2\nirl.first_episodes = 120\n\
         irl.episodes = 40\nirl.rollouts = 4\nirl.prototypes.count = 10\nbaseline.training.episodes = 150\n\
         irl.walk_score_window = 1\n\
         [grid]\nirl.learning_rate = [0.3, 0.6]\n{}",
        maze_task(dir.path())
    );
    let planned = plan(dir.path(), "tiny", &text, &out).success();
    let stdout = String::from_utf8_lossy(&planned.get_output().stdout).into_owned();
    assert!(stdout.contains("planned 4 tasks (1 task x 2 settings x 2 seeds)"), "{stdout}");
    // Planning the same file again is a no-op; a different file is refused.
    plan(dir.path(), "tiny", &text, &out).success();
    plan(dir.path(), "other", &text.replace("[3, 4]", "[5]"), &out).failure();

    let run = pedirl().arg("sweep").arg("run").arg(&out).args(["--jobs", "2"]).assert().success();
    let stderr = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
    assert_eq!(stderr.matches(": done in").count(), 4, "a progress line per task: {stderr}");
    let again = pedirl().arg("sweep").arg("run").arg(&out).assert().success();
    let stderr = String::from_utf8_lossy(&again.get_output().stderr).into_owned();
    assert_eq!(stderr.matches("done before, skipped").count(), 4, "{stderr}");

    let status = pedirl().arg("sweep").arg("status").arg(&out).assert().success();
    assert!(String::from_utf8_lossy(&status.get_output().stdout).contains("4 tasks: 4 done"));
    pedirl().arg("sweep").arg("collect").arg(&out).assert().success();
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    for setting in ["irl.learning_rate=0.3", "irl.learning_rate=0.6"] {
        assert!(md.contains(&format!("| maze | {setting} | 2/2 |")), "{setting} row in {md}");
    }
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "a header and a row per setting: {csv}");
    let svg = std::fs::read_to_string(out.join("figures/maze.svg")).unwrap();
    assert!(svg.contains("irl.learning_rate=0.3") && svg.contains("length ratio"), "box plot labels");
    // The medians in sweep.csv are those of the tasks' own results.
    let seeds: Vec<f64> = (0..2)
        .map(|i| {
            let name = format!("00{i}-maze-irl.learning_rate=0.3-s{}", 3 + i);
            let result: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join("tasks").join(name).join("result.json")).unwrap(),
            )
            .unwrap();
            result["measures"]["success_irl"].as_f64().unwrap()
        })
        .collect();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let headers = reader.headers().unwrap().clone();
    let row = reader.records().next().unwrap().unwrap();
    let median: f64 = row[headers.iter().position(|h| h == "success_median").unwrap()].parse().unwrap();
    assert_eq!(median, (seeds[0] + seeds[1]) / 2.0);

    // A stale measure (as a result written before a measure changed) is
    // measured again from the run folder, named, and nothing else moves.
    let result_path = out.join("tasks/000-maze-irl.learning_rate=0.3-s3/result.json");
    let original: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&result_path).unwrap()).unwrap();
    let mut stale = original.clone();
    stale["measures"]["speed_ks"] = serde_json::json!(9.0);
    std::fs::write(&result_path, serde_json::to_vec_pretty(&stale).unwrap()).unwrap();
    let remeasured = pedirl().arg("sweep").arg("remeasure").arg(&out).assert().success();
    let stdout = String::from_utf8_lossy(&remeasured.get_output().stdout).into_owned();
    assert!(stdout.contains("measured 4 finished tasks of 4 again"), "{stdout}");
    assert!(stdout.contains("speed_ks changed in 1 tasks: 000-maze-irl.learning_rate=0.3-s3\n"), "{stdout}");
    assert_eq!(stdout.matches(" changed in ").count(), 1, "only the stale measure changed: {stdout}");
    let restored: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&result_path).unwrap()).unwrap();
    assert_eq!(restored, original);
}

/// `collect` names the fidelity criteria each task misses (tasks.csv),
/// counts the tasks meeting every one (sweep.csv, sweep.md), and with
/// `iteration_fidelity` lists every iteration with what it would have
/// delivered (iterations.csv), the picked one's row the task's own.
#[test]
fn a_sweep_with_iteration_fidelity_lists_every_iteration_and_the_criteria() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let text = format!(
        "seeds = [1]\n[settings]\niteration_fidelity = true\ncompare_rollouts = 8\nirl.iterations = 3\n\
         irl.first_episodes = 120\nirl.episodes = 40\nirl.rollouts = 4\nirl.prototypes.count = 10\n\
         baseline.training.episodes = 150\n{}",
        maze_task(dir.path())
    );
    plan(dir.path(), "iterations", &text, &out).success();
    pedirl().arg("sweep").arg("run").arg(&out).assert().success();
    let collected = pedirl().arg("sweep").arg("collect").arg(&out).assert().success();
    assert!(String::from_utf8_lossy(&collected.get_output().stdout).contains("iterations.csv"));
    let rows = |file: &str| {
        let mut reader = csv::Reader::from_path(out.join(file)).unwrap();
        let headers = reader.headers().unwrap().clone();
        let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
        (headers, rows)
    };
    let field = |(headers, row): (&csv::StringRecord, &csv::StringRecord), name: &str| {
        row[headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))].to_string()
    };
    let (task_headers, tasks) = rows("tasks.csv");
    let task = (&task_headers, &tasks[0]);
    let (iteration_headers, iterations) = rows("iterations.csv");
    assert_eq!(iterations.len(), 3, "one row per iteration");
    let picked: Vec<_> = iterations.iter().filter(|r| field((&iteration_headers, r), "picked") == "true").collect();
    assert_eq!(picked.len(), 1);
    let picked = (&iteration_headers, picked[0]);
    assert_eq!(field(picked, "iteration"), field(task, "best_iteration"));
    for (mine, theirs) in [
        ("success", "success"),
        ("route", "route"),
        ("length_ratio", "length_ratio"),
        ("speed_ks", "speed_ks"),
        ("clear_steps", "clear_steps"),
        ("procrustes", "procrustes_irl"),
        ("procrustes_baseline", "procrustes_baseline"),
        ("criteria_failed", "criteria_failed"),
    ] {
        assert_eq!(field(picked, mine), field(task, theirs), "{mine}: the picked iteration is the task's best");
    }
    // The criteria named are the ones the numbers miss.
    let number = |name: &str| field(task, name).parse::<f64>().unwrap();
    let failed = field(task, "criteria_failed");
    let named = |criterion: &str| failed.split(';').any(|c| c == criterion);
    assert_eq!(named("arrival"), number("success") < 0.98, "{failed}");
    assert_eq!(named("speed_ks"), number("speed_ks") > 0.2, "{failed}");
    assert_eq!(named("shape"), number("procrustes_irl") > number("procrustes_baseline"), "{failed}");
    // Beside the measures, the real walkers' own spread: `pedirl
    // compare`'s two halves of them against each other.
    let run = out.join("tasks").join(field(task, "name")).join("run");
    let compared = pedirl().arg("compare").arg("--irl").arg(&run).arg("--json").assert().success();
    let report: serde_json::Value = serde_json::from_slice(&compared.get_output().stdout).unwrap();
    for (column, key) in [
        ("speed_ks_real", "speed_ks_halves"),
        ("clearance_ks_real", "clearance_ks_halves"),
        ("shape_energy_real", "shape_energy_halves"),
    ] {
        let halves = report["paths"]["real_spread"][key].as_f64().unwrap_or_else(|| panic!("no {key}"));
        assert!(halves > 0.0, "{key}: two halves of 30 walkers differ");
        assert_eq!(number(column), halves, "{column} is compare's {key}");
    }
    let (group_headers, groups) = rows("sweep.csv");
    let every = field((&group_headers, &groups[0]), "every_criterion");
    assert_eq!(every, if failed.is_empty() { "1" } else { "0" });
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("## Every iteration") && md.contains("| maze | default | 1 |"), "{md}");
    // docs/pick.py replays the run's own pick on iterations.csv: the
    // defaults' rule, which it names (it exits non-zero when none of its
    // rules picks what the run did).
    let replay = Std::new("python3").arg(repo("docs/pick.py")).arg(out.join("iterations.csv")).output().unwrap();
    let stdout = String::from_utf8_lossy(&replay.stdout).into_owned();
    assert!(replay.status.success(), "{stdout}{}", String::from_utf8_lossy(&replay.stderr));
    assert!(stdout.contains("1 runs, 1 recordings") && stdout.contains("| some iteration"), "{stdout}");
    assert!(stdout.contains("picked by 'defaults:"), "{stdout}");
}

/// With `folds = k` every seed runs once per fold, and `collect` pools
/// the folds as `pedirl crossval` does: the same settings give the same
/// pooled likelihoods.
#[test]
fn a_cross_validating_sweep_pools_its_folds_as_crossval_does() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let text = format!(
        "seeds = [2]\nfolds = 2\n[settings]\ncompare_rollouts = 5\nirl.iterations = 2\nirl.first_episodes = 120\n\
         irl.episodes = 40\nirl.rollouts = 4\nirl.prototypes.count = 10\nbaseline.training.episodes = 150\n{}",
        maze_task(dir.path())
    );
    let planned = plan(dir.path(), "folds", &text, &out).success();
    let stdout = String::from_utf8_lossy(&planned.get_output().stdout).into_owned();
    assert!(stdout.contains("planned 2 tasks (1 task x 1 setting x 1 seed x 2 folds)"), "{stdout}");
    assert!(stdout.contains("000-maze-default-s2-f0 (seed 2, fold 0)"), "{stdout}");
    pedirl().arg("sweep").arg("run").arg(&out).assert().success();
    pedirl().arg("sweep").arg("collect").arg(&out).assert().success();
    let csv = std::fs::read_to_string(out.join("crossval.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let headers = reader.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 1, "one row per recording, setting and seed: {csv}");
    let field = |name: &str| rows[0][headers.iter().position(|h| h == name).unwrap()].to_string();
    assert_eq!((field("folds_done"), field("folds"), field("demonstrations")), ("2".into(), "2".into(), "30".into()));
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("## Cross-validation (2 folds)") && md.contains("| maze | default | 1/1 |"), "{md}");

    let crossval = dir.path().join("crossval");
    pedirl()
        .args(["crossval", "--folds", "2", "--seed", "2", "--compare-rollouts", "5", "--iterations", "2"])
        .args(["--first-episodes", "120", "--episodes", "40", "--rollouts", "4", "--prototypes", "10"])
        .args(["--baseline-episodes", "150", "--demos"])
        .arg(repo("data/maze-demos.mcap"))
        .arg("--out")
        .arg(&crossval)
        .assert()
        .success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(crossval.join("crossval.json")).unwrap()).unwrap();
    for key in ["irl", "irl_calibrated", "irl_iteration_0", "baseline"] {
        let pooled: f64 = field(key).parse().unwrap();
        assert_eq!(pooled, summary[key].as_f64().unwrap(), "{key}: the sweep pools as crossval does");
    }
}

#[test]
fn a_failed_task_is_reported_with_its_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let demos = dir.path().join("demos.mcap");
    std::fs::copy(repo("data/maze-demos.mcap"), &demos).unwrap();
    let out = dir.path().join("sweep");
    plan(dir.path(), "one", "seeds = [0]\n[[task]]\nname = \"maze\"\ndemos = \"demos.mcap\"\n", &out).success();
    // The demonstrations vanish between planning and running.
    std::fs::remove_file(&demos).unwrap();
    let run = pedirl().arg("sweep").arg("run").arg(&out).assert().failure();
    let stderr = String::from_utf8_lossy(&run.get_output().stderr).into_owned();
    assert!(stderr.contains("FAILED") && stderr.contains("demos.mcap"), "{stderr}");
    let status = pedirl().arg("sweep").arg("status").arg(&out).assert().success();
    let stdout = String::from_utf8_lossy(&status.get_output().stdout).into_owned();
    assert!(
        stdout.contains("1 failed") && stdout.contains("000-maze-default-s0 failed: ") && stdout.contains("demos.mcap"),
        "{stdout}"
    );
    let collect = pedirl().arg("sweep").arg("collect").arg(&out).assert().failure();
    assert!(String::from_utf8_lossy(&collect.get_output().stderr).contains("nothing to collect"));
}

#[test]
fn the_recordings_sweep_of_the_docs_plans() {
    for (var, probe) in [
        ("PEDIRL_HERMES_DIR", common::hermes_file(common::HERMES_BO)),
        ("PEDIRL_ETH_DIR", common::eth_file("obsmat.txt")),
    ] {
        if probe.is_none() {
            println!("skipping: {var} data missing");
            return;
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let hermes = common::hermes_file(common::HERMES_BO).unwrap();
    let eth = common::eth_file("obsmat.txt").unwrap();
    // Plans a sweep file of docs/sweeps into `name`; what it prints.
    let plan = |file: &str, name: &str| -> String {
        let assert = pedirl()
            .current_dir(repo(""))
            .env("PEDIRL_HERMES_DIR", hermes.parent().unwrap())
            .env("PEDIRL_ETH_DIR", eth.parent().unwrap())
            .args(["sweep", "plan", &format!("docs/sweeps/{file}"), "--out"])
            .arg(dir.path().join(name))
            .assert()
            .success();
        String::from_utf8_lossy(&assert.get_output().stdout).into_owned()
    };
    // Every sweep file of the docs plans, each once, into a folder of its
    // name; what planning it printed, by file.
    let mut files: Vec<String> = std::fs::read_dir(repo("docs/sweeps"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 50, "{files:?}");
    let printed: std::collections::BTreeMap<&str, String> =
        files.iter().map(|file| (file.as_str(), plan(file, file.trim_end_matches(".toml")))).collect();
    let stdout = &printed["recordings.toml"];
    assert!(stdout.contains("planned 40 tasks (8 tasks x 1 setting x 5 seeds)"), "{stdout}");
    let tasks: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("recordings/tasks.json")).unwrap()).unwrap();
    assert_eq!(tasks["tasks"].as_array().unwrap().len(), 40);
    // Each sweep file of the docs, and what planning it prints.
    let planned = [
        ("crossval.toml", "200 tasks (8 tasks x 1 setting x 5 seeds x 5 folds)"),
        ("opposite-flows.toml", "30 tasks (3 tasks x 1 setting x 10 seeds)"),
        ("opposite-flows-full.toml", "3 tasks (3 tasks x 1 setting x 1 seed)"),
        ("destination-own.toml", "24 tasks (8 tasks x 1 setting x 3 seeds)"),
        ("untrained.toml", "24 tasks (8 tasks x 1 setting x 3 seeds)"),
        ("destination-beyond.toml", "48 tasks (8 tasks x 2 settings x 3 seeds)"),
        ("destination-beyond-seeds-3-4.toml", "16 tasks (8 tasks x 1 setting x 2 seeds)"),
        ("eth-out.toml", "10 tasks (1 task x 1 setting x 10 seeds)"),
        ("noise-tolerance.toml", "50 tasks (5 tasks x 1 setting x 10 seeds)"),
        ("held-out-starts.toml", "20 tasks (2 tasks x 1 setting x 10 seeds)"),
        ("held-out-starts-corridors.toml", "15 tasks (3 tasks x 1 setting x 5 seeds)"),
        ("iteration-fidelity.toml", "60 tasks (12 tasks x 1 setting x 5 seeds)"),
        ("iteration-fidelity-seeds-5-9.toml", "20 tasks (4 tasks x 1 setting x 5 seeds)"),
        ("iteration-fidelity-seeds-15-19.toml", "60 tasks (12 tasks x 1 setting x 5 seeds)"),
        ("change-19.toml", "80 tasks (8 tasks x 1 setting x 10 seeds)"),
        ("eth-out-change-19.toml", "10 tasks (1 task x 1 setting x 10 seeds)"),
        ("learning-rate.toml", "40 tasks (4 tasks x 2 settings x 5 seeds)"),
        ("seeds-20-24.toml", "60 tasks (12 tasks x 1 setting x 5 seeds)"),
        ("table-rows.toml", "20 tasks (4 tasks x 1 setting x 5 seeds)"),
        ("walkable-path-20-24.toml", "45 tasks (9 tasks x 1 setting x 5 seeds)"),
        ("exploring-share.toml", "20 tasks (4 tasks x 1 setting x 5 seeds)"),
        ("holdout-none.toml", "10 tasks (2 tasks x 1 setting x 5 seeds)"),
        ("balanced-starts.toml", "20 tasks (4 tasks x 1 setting x 5 seeds)"),
        ("balanced-starts-more-seeds.toml", "20 tasks (2 tasks x 1 setting x 10 seeds)"),
        ("balanced-starts-hermes.toml", "25 tasks (5 tasks x 1 setting x 5 seeds)"),
        ("change-20.toml", "80 tasks (8 tasks x 1 setting x 10 seeds)"),
        ("seeds-20-24-change-20.toml", "60 tasks (12 tasks x 1 setting x 5 seeds)"),
        ("full-change-20.toml", "8 tasks (8 tasks x 1 setting x 1 seed)"),
        ("destination-balanced.toml", "45 tasks (9 tasks x 1 setting x 5 seeds)"),
        ("rbf-width.toml", "90 tasks (9 tasks x 2 settings x 5 seeds)"),
        ("rbf-width-between.toml", "45 tasks (9 tasks x 1 setting x 5 seeds)"),
        ("rbf-width-cap.toml", "45 tasks (9 tasks x 1 setting x 5 seeds)"),
        ("rbf-width-cap-seeds-5-9.toml", "45 tasks (9 tasks x 1 setting x 5 seeds)"),
        ("rbf-width-cap-opposite-flows.toml", "30 tasks (3 tasks x 1 setting x 10 seeds)"),
        ("rbf-width-cap-values.toml", "90 tasks (9 tasks x 2 settings x 5 seeds)"),
        ("rbf-width-cap-full.toml", "40 tasks (8 tasks x 1 setting x 5 seeds)"),
        ("full-eth-seeds-1-4.toml", "4 tasks (1 task x 1 setting x 4 seeds)"),
    ];
    for (file, tasks) in planned {
        let stdout = printed.get(file).unwrap_or_else(|| panic!("{file} is no sweep file of docs/sweeps"));
        assert!(stdout.contains(&format!("planned {tasks}")), "{file}: {stdout}");
    }
    // The files run with change 20's pick or later plan its window of 3;
    // every file whose results ran before it pins its window of 1, so
    // that it plans the configurations of its committed results.
    let window_of_3 = [
        "change-20",
        "eth-out-change-20",
        "opposite-flows-change-20",
        "seeds-20-24-change-20",
        "full-change-20",
        // Every-iteration runs of change 20's training: docs/pick.py
        // replays every pick rule on them.
        "iteration-fidelity",
        "iteration-fidelity-seeds-5-9",
        "iteration-fidelity-rest-5-9",
        "iteration-fidelity-seeds-10-14",
        "iteration-fidelity-seeds-15-19",
        "iteration-fidelity-eth-out-20-24",
        "learning-rate",
        "exploring-radius",
        "table-rows",
        "walkable-path-20-24",
        "exploring-share",
        "holdout-none",
    ];
    // The defaults' files, run again with change 21's balanced starts,
    // and those that tried them; every other file pins them off (0), as
    // its results ran.
    let balanced = [
        "recordings",
        "recordings-seeds-5-9",
        "opposite-flows",
        "opposite-flows-full",
        "eth-out",
        "full",
        "crossval",
        "seeds-20-24",
        "seeds-15-19",
        "balanced-starts",
        "balanced-starts-more-seeds",
        "balanced-starts-hermes",
        "destination-balanced",
        "rbf-width",
        "rbf-width-between",
        "rbf-width-cap",
        "rbf-width-cap-seeds-5-9",
        "rbf-width-cap-opposite-flows",
        "rbf-width-cap-values",
        "rbf-width-cap-full",
        "full-eth-seeds-1-4",
    ];
    for file in &files {
        let name = file.trim_end_matches(".toml");
        for task in std::fs::read_dir(dir.path().join(name).join("tasks")).unwrap() {
            let config = std::fs::read_to_string(task.unwrap().path().join("config.toml")).unwrap();
            let window = config.contains("walk_score_window = 3");
            let since_20 = window_of_3.contains(&name) || balanced.contains(&name);
            assert_eq!(window, since_20, "{file}: change 20's window planned: {window}");
            // Older files pin 1 on the fast protocol: it must be written,
            // or the task would read back as fast's 3 and refuse to run.
            assert!(window || config.contains("walk_score_window = 1"), "{file}: {config}");
            let radius = config.contains("start_balance_radius = 1.0");
            assert_eq!(radius, balanced.contains(&name), "{file}: change 21's balanced starts planned: {radius}");
            assert!(radius || config.contains("start_balance_radius = 0.0"), "{file}: {config}");
        }
    }
}

/// Whether a Slurm cluster answers (`sinfo` lists a usable node); without
/// one the test skips, unless `PEDIRL_REQUIRE_SLURM=1` (CI) makes that a
/// failure.
fn slurm_available() -> bool {
    let nodes = Std::new("sinfo").args(["-h", "-N", "-o", "%T"]).output();
    let usable = match &nodes {
        Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout)
            .lines()
            .any(|s| ["idle", "mixed", "allocated"].contains(&s.trim().trim_end_matches('*'))),
        _ => false,
    };
    if !usable {
        let why = format!("no Slurm cluster answers `sinfo` ({nodes:?})");
        assert!(
            std::env::var("PEDIRL_REQUIRE_SLURM").as_deref() != Ok("1"),
            "{why}, and PEDIRL_REQUIRE_SLURM=1 requires one (.ci/slurm.sh starts one)"
        );
        println!("skipping the Slurm sweep: {why}");
    }
    usable
}

fn slurm(args: &[&str]) -> String {
    let out = Std::new(args[0]).args(&args[1..]).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The state of array task `job` (`JOBID_INDEX`) in squeue, if queued.
fn queue_state(job: &str) -> Option<String> {
    let out = Std::new("squeue").args(["-h", "-j", job, "-o", "%T"]).output().ok()?;
    let state = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (!state.is_empty()).then_some(state)
}

fn wait_for(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "timed out after {timeout:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

#[test]
fn a_sweep_on_slurm_resumes_a_requeued_task_and_matches_the_local_run() {
    if !slurm_available() {
        return;
    }
    let Some(hermes) = common::hermes_file(common::HERMES_BO) else { return };
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    // The recording through the environment variable the docs describe.
    let text = format!(
        "seeds = [0, 1]\n{SHORT}{}[[task]]\nname = \"bo-050\"\nscenario = \"hermes-bo\"\n\
         import = {{ format = \"juelich\", file = \"${{PEDIRL_HERMES_DIR}}/{}\" }}\n",
        maze_task(dir.path()),
        common::HERMES_BO
    );
    let file = dir.path().join("small.toml");
    std::fs::write(&file, &text).unwrap();
    let hermes_dir = hermes.parent().unwrap();
    let on_slurm = dir.path().join("slurm");
    let here = dir.path().join("local");
    for out in [&on_slurm, &here] {
        pedirl()
            .env("PEDIRL_HERMES_DIR", hermes_dir)
            .args(["sweep", "plan"])
            .arg(&file)
            .arg("--out")
            .arg(out)
            .assert()
            .success();
    }

    pedirl().arg("sweep").arg("slurm").arg(&on_slurm).args(["--cpus-per-task", "1", "--mem", "1G"]).assert().success();
    let jobs = json(&on_slurm.join("slurm/jobs.json"));
    let job_id = jobs[0]["job_id"].as_str().unwrap().to_string();
    let victim = format!("{job_id}_0");
    let task0 = on_slurm.join("tasks/000-maze-default-s0");
    // Requeue task 0 once its IRL has checkpointed an iteration, while it
    // still runs.
    wait_for("task 0 to checkpoint an IRL iteration", Duration::from_secs(240), || {
        task0.join("run/checkpoint.json").is_file()
    });
    assert!(!task0.join("result.json").exists(), "task 0 finished before it could be requeued; lengthen SHORT");
    slurm(&["scontrol", "requeue", &victim]);
    let killed_at =
        std::fs::read_to_string(task0.join("run/iterations.csv")).map(|t| t.lines().count() - 1).unwrap_or(0);
    println!("requeued {victim} after {killed_at} IRL iterations");
    wait_for("the requeued task to be pending", Duration::from_secs(60), || {
        queue_state(&victim).is_some_and(|s| s == "PENDING")
    });
    let status = pedirl().arg("sweep").arg("status").arg(&on_slurm).assert().success();
    let status = String::from_utf8_lossy(&status.get_output().stdout).into_owned();
    assert!(status.contains("000-maze-default-s0 pending"), "{status}");
    // Slurm holds a requeued job for about two minutes; release it now.
    slurm(&["scontrol", "update", &format!("JobId={victim}"), "StartTime=now"]);
    let results = |root: &Path| {
        (0..4).all(|i| {
            let plan = json(&root.join("tasks.json"));
            root.join("tasks").join(plan["tasks"][i]["name"].as_str().unwrap()).join("result.json").is_file()
        })
    };
    wait_for("the job array", Duration::from_secs(400), || results(&on_slurm) && queue_state(&job_id).is_none());
    let resumed = json(&task0.join("result.json"));
    assert!(resumed["resumed_from"].as_u64().unwrap() >= 1, "task 0 resumed from its checkpoint: {resumed}");
    let log = std::fs::read_to_string(on_slurm.join(format!("slurm/{job_id}_0.out"))).unwrap();
    assert!(log.contains("restart 1") && log.contains("--resume"), "the rerun resumed: {log}");
    pedirl().arg("sweep").arg("collect").arg(&on_slurm).assert().success();
    println!("Slurm part: {:.0} s", started.elapsed().as_secs_f64());

    pedirl()
        .env("PEDIRL_HERMES_DIR", hermes_dir)
        .arg("sweep")
        .arg("run")
        .arg(&here)
        .args(["--jobs", "2"])
        .assert()
        .success();
    pedirl().arg("sweep").arg("collect").arg(&here).assert().success();

    // Every task gave the same numbers on Slurm (one of them killed and
    // resumed) as here; only wall times, hosts and resume counts differ.
    let plan = json(&here.join("tasks.json"));
    for task in plan["tasks"].as_array().unwrap() {
        let name = task["name"].as_str().unwrap();
        let (a, b) = (
            json(&on_slurm.join("tasks").join(name).join("result.json")),
            json(&here.join("tasks").join(name).join("result.json")),
        );
        assert_eq!(a["measures"], b["measures"], "{name}: measures");
        let (a, b) = (
            json(&on_slurm.join("tasks").join(name).join("run/summary.json")),
            json(&here.join("tasks").join(name).join("run/summary.json")),
        );
        assert_eq!(a["headline"], b["headline"], "{name}: headline of summary.json");
        assert!(!a["headline"].is_null());
        for part in ["baseline", "irl_best"] {
            assert_eq!(a[part], b[part], "{name}: {part} of summary.json");
        }
    }
    let table = |root: &Path| {
        let csv = std::fs::read_to_string(root.join("sweep.csv")).unwrap();
        let mut reader = csv::Reader::from_reader(csv.as_bytes());
        let headers = reader.headers().unwrap().clone();
        reader
            .records()
            .map(|r| {
                let r = r.unwrap();
                headers
                    .iter()
                    .zip(r.iter())
                    .filter(|(h, _)| !h.starts_with("wall_time"))
                    .map(|(_, v)| v.to_string())
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(table(&on_slurm), table(&here), "sweep.csv without wall times");
    println!("whole test: {:.0} s", started.elapsed().as_secs_f64());
}
