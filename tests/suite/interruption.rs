//! Interruption (issue 8): an IRL run killed with SIGKILL (mid-iteration,
//! or inside a checkpoint write) and resumed ends bit for bit where an
//! uninterrupted run ends; a kill between the two writes of a checkpoint is
//! harmless; a damaged checkpoint is refused, never read; and a failing
//! write (a full disk) ends the run with a clear error and leaves the
//! previous checkpoint intact.

use crate::common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use assert_cmd::Command;

use pedirl::learners::session::{train_sarsa, TrainingOptions};
use pedirl::qfunction::QFunction;
use pedirl::store::atomic::{PAUSED_MARKER, PAUSE_IN_WRITE_ENV};
use pedirl::store::checkpoint::Checkpoint;

/// Small IRL budget with enough iterations to be killed in the middle.
const IRL: [&str; 14] = [
    "--iterations",
    "6",
    "--first-episodes",
    "200",
    "--episodes",
    "60",
    "--rollouts",
    "20",
    "--prototypes",
    "16",
    "--compare-rollouts",
    "2",
    "--seed",
    "3",
];
/// How long the killed run may take to reach its first checkpoint.
const KILL_DEADLINE: Duration = Duration::from_secs(60);
/// Polling interval while waiting for the first checkpoint.
const POLL: Duration = Duration::from_millis(5);

fn irl_args(baseline: &Path, out: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> = ["irl".into()].into_iter().chain(IRL.iter().map(Into::into)).collect();
    args.extend(["--baseline".into(), baseline.into(), "--out".into(), out.into()]);
    args
}

/// iterations.jsonl without the wall times, one JSON text per record.
fn records_without_wall_time(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("iterations.jsonl"))
        .unwrap()
        .lines()
        .map(|line| {
            let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            v.to_string()
        })
        .collect()
}

/// Every file under `dir` whose name matches `pred`.
fn files_matching(dir: &Path, pred: &dyn Fn(&str) -> bool) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            found.extend(files_matching(&path, pred));
        } else if entry.file_name().to_str().is_some_and(pred) {
            found.push(path);
        }
    }
    found
}

/// Iterations recorded so far (rows of iterations.csv after the header).
fn iterations_done(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("iterations.csv")).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Where the killed run is stopped.
#[derive(Debug, Clone, Copy)]
enum Kill {
    /// In the middle of an iteration: once the first checkpoint is in
    /// place, while the second iteration trains.
    MidIteration,
    /// Inside the atomic write of this file (the n-th write of that name),
    /// paused there by the `PEDIRL_TEST_PAUSE_IN_WRITE` hook.
    MidWrite(&'static str),
}

/// Starts `pedirl irl` into `out`, kills it with SIGKILL at `kill`, and
/// checks that it was stopped in the middle of the run.
fn start_and_kill(baseline: &Path, out: &Path, kill: Kill) {
    let mut command = Process::new(env!("CARGO_BIN_EXE_pedirl"));
    command.args(irl_args(baseline, out)).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Kill::MidWrite(spec) = kill {
        command.env(PAUSE_IN_WRITE_ENV, spec);
    }
    let mut child = command.spawn().unwrap();
    match kill {
        Kill::MidIteration => {
            let started = Instant::now();
            loop {
                if let Some(status) = child.try_wait().unwrap() {
                    panic!("the run ended ({status}) before it could be killed; raise the budget");
                }
                if out.join("checkpoint.json").exists() && iterations_done(out) >= 1 {
                    break;
                }
                assert!(started.elapsed() < KILL_DEADLINE, "no checkpoint after {KILL_DEADLINE:?}");
                std::thread::sleep(POLL);
            }
        }
        Kill::MidWrite(spec) => {
            // The hook prints its marker once the temporary file is half
            // written, and then waits for the kill.
            let stderr = BufReader::new(child.stderr.take().unwrap());
            let paused = stderr.lines().map_while(Result::ok).any(|line| line.starts_with(PAUSED_MARKER));
            assert!(paused, "the run ended without reaching the write of {spec}");
            let temps = files_matching(out, &pedirl::store::atomic::is_temp_name);
            assert_eq!(temps.len(), 1, "one half-written temporary file: {temps:?}");
        }
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let at_kill = iterations_done(out);
    assert!((1..6).contains(&at_kill), "killed after {at_kill} iterations, i.e. not in the middle");
}

/// Kills and resumes a run at each of the three moments and compares it
/// with an uninterrupted one: a kill mid-iteration, one inside the write of
/// a checkpoint's Q file, and one inside the write of its state file (the
/// previous checkpoint's state is then the one read).
#[test]
fn irl_killed_with_sigkill_anywhere_resumes_to_the_uninterrupted_result() {
    let tmp = tempfile::tempdir().unwrap();
    let baseline = tmp.path().join("baseline");
    Command::cargo_bin("pedirl")
        .unwrap()
        .args(["train", "--episodes", "200", "--eval-episodes", "1", "--out"])
        .arg(&baseline)
        .assert()
        .success();

    let whole = tmp.path().join("whole");
    Command::cargo_bin("pedirl").unwrap().args(irl_args(&baseline, &whole)).assert().success();

    for (name, kill) in [
        ("mid-iteration", Kill::MidIteration),
        ("mid-q-write", Kill::MidWrite("checkpoint-q-2.bin")),
        ("mid-state-write", Kill::MidWrite("checkpoint.json:2")),
    ] {
        let killed = tmp.path().join(name);
        start_and_kill(&baseline, &killed, kill);
        if let Kill::MidWrite(_) = kill {
            // What resume will read is the complete checkpoint after
            // iteration 1, whatever the half-written file is.
            let state: serde_json::Value =
                serde_json::from_slice(&std::fs::read(killed.join("checkpoint.json")).unwrap()).unwrap();
            assert_eq!(state["step"], 1, "{name}");
            QFunction::load(&killed.join("checkpoint-q-1.bin")).unwrap();
        }

        Command::cargo_bin("pedirl").unwrap().args(irl_args(&baseline, &killed)).arg("--resume").assert().success();

        assert_eq!(records_without_wall_time(&killed), records_without_wall_time(&whole), "{name}");
        for file in ["model.json", "best/q.bin", "best/reward.json"] {
            let (a, b) = (std::fs::read(whole.join(file)).unwrap(), std::fs::read(killed.join(file)).unwrap());
            assert!(a == b, "{file} differs after kill ({name}) and resume");
        }
        let leftovers =
            files_matching(&killed, &|n| pedirl::store::atomic::is_temp_name(n) || n.starts_with("checkpoint"));
        assert!(leftovers.is_empty(), "left behind ({name}): {leftovers:?}");
    }
}

/// A kill after the checkpoint's Q file is written but before its state
/// file is replaced leaves an extra `checkpoint-q-N.bin` (and perhaps a
/// temporary file): loading uses the state's step, and the resumed run ends
/// where an uninterrupted one does.
#[test]
fn a_kill_between_the_checkpoint_q_file_and_its_state_is_harmless() {
    let scenario = common::open_room();
    let options =
        TrainingOptions { episodes: 400, checkpoint_every: 100, eval_episodes: 5, seed: 4, ..Default::default() };

    let whole = tempfile::tempdir().unwrap();
    train_sarsa(&scenario, &options, whole.path(), false, &mut |_, _, _| {}).unwrap();

    // Stop the run after its checkpoint at episode 200 (a panic in the
    // progress callback stands in for the kill).
    let cut = tempfile::tempdir().unwrap();
    let stopped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        train_sarsa(&scenario, &options, cut.path(), false, &mut |done, _, _| {
            assert!(done < 250, "killed");
        })
    }));
    assert!(stopped.is_err());
    let checkpoint = Checkpoint::new(cut.path(), "train", 1);
    let good_q = std::fs::read(checkpoint.q_path(200)).unwrap();

    // The next checkpoint got as far as its Q file (here a different Q),
    // and an atomic write was cut short.
    QFunction::new(&scenario.q_spec()).save(&checkpoint.q_path(300)).unwrap();
    std::fs::write(cut.path().join(".pedirl-killed.tmp"), b"half a file").unwrap();
    let (step, _, q): (u64, serde_json::Value, QFunction) = checkpoint.load(scenario.fingerprint()).unwrap();
    assert_eq!(step, 200, "the state's step decides which Q file is read");
    let reread = cut.path().join("reread.bin");
    q.save(&reread).unwrap();
    assert!(std::fs::read(&reread).unwrap() == good_q, "the step-200 Q file is loaded");
    std::fs::remove_file(&reread).unwrap();

    train_sarsa(&scenario, &options, cut.path(), true, &mut |_, _, _| {}).unwrap();
    for file in ["q.bin", "curve.csv"] {
        let (a, b) = (std::fs::read(whole.path().join(file)).unwrap(), std::fs::read(cut.path().join(file)).unwrap());
        assert!(a == b, "{file} differs after the simulated kill");
    }
    let leftovers =
        files_matching(cut.path(), &|n| pedirl::store::atomic::is_temp_name(n) || n.starts_with("checkpoint"));
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
}

/// `pedirl train` on the open room with checkpoints every 100 episodes.
fn train_args(out: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> =
        ["train", "--episodes", "400", "--checkpoint-every", "100", "--eval-episodes", "5", "--seed", "4"]
            .into_iter()
            .map(Into::into)
            .collect();
    args.extend(["--scenario".into(), common::fixture("scenarios/open.toml").into(), "--out".into(), out.into()]);
    args
}

/// Runs `pedirl train --resume` into `dir` and returns its stderr, which
/// must come with a failure.
fn failing_resume(dir: &Path) -> String {
    let output = Command::cargo_bin("pedirl").unwrap().args(train_args(dir)).arg("--resume").assert().failure();
    String::from_utf8_lossy(&output.get_output().stderr).into_owned()
}

/// A damaged checkpoint is never read: resume refuses with the name of the
/// damaged file (there is no older checkpoint to fall back to, as a new
/// checkpoint replaces the old one). A write that fails (a full disk; here
/// the file-size limit, which fails the write the same way) ends the run
/// with an error naming the file and leaves the previous checkpoint as it
/// was, so that a later resume still ends where an uninterrupted run ends.
#[test]
fn a_damaged_checkpoint_is_refused_and_a_failed_write_keeps_the_previous_one() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    Command::cargo_bin("pedirl").unwrap().args(train_args(&whole)).assert().success();

    // Stop a run for good inside the write of its third checkpoint.
    let dir = tmp.path().join("cut");
    let mut child = Process::new(env!("CARGO_BIN_EXE_pedirl"))
        .args(train_args(&dir))
        .env(PAUSE_IN_WRITE_ENV, "checkpoint-q-300.bin")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = BufReader::new(child.stderr.take().unwrap());
    assert!(stderr.lines().map_while(Result::ok).any(|l| l.starts_with(PAUSED_MARKER)));
    child.kill().unwrap();
    child.wait().unwrap();
    let (state_path, q_path) = (dir.join("checkpoint.json"), dir.join("checkpoint-q-200.bin"));
    let (state, q) = (std::fs::read(&state_path).unwrap(), std::fs::read(&q_path).unwrap());

    let damaged: [(&Path, Vec<u8>, &str); 3] = [
        (&state_path, state[..state.len() / 2].to_vec(), "not a valid checkpoint"),
        (&q_path, q[..q.len() - 100].to_vec(), "truncated"),
        (
            &q_path,
            q.iter().enumerate().map(|(i, b)| if i == q.len() / 2 { b ^ 1 } else { *b }).collect(),
            "checksum mismatch",
        ),
    ];
    for (file, bytes, reason) in damaged {
        std::fs::write(file, bytes).unwrap();
        let stderr = failing_resume(&dir);
        let name = file.file_name().unwrap().to_str().unwrap();
        assert!(stderr.contains(name) && stderr.contains(reason), "{name}, {reason}: {stderr}");
        std::fs::write(&state_path, &state).unwrap();
        std::fs::write(&q_path, &q).unwrap();
    }

    // Writes beyond 1024 blocks fail (EFBIG instead of ENOSPC, through the
    // same error path); SIGXFSZ is ignored so the write returns the error.
    let output = Process::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1024; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_pedirl"))
        .args(train_args(&dir))
        .arg("--resume")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "the write should have failed: {stderr}");
    assert!(stderr.contains("checkpoint-q-300.bin") && stderr.contains("File too large"), "{stderr}");
    assert!(
        std::fs::read(&state_path).unwrap() == state && std::fs::read(&q_path).unwrap() == q,
        "the previous checkpoint changed"
    );
    let temps = files_matching(&dir, &pedirl::store::atomic::is_temp_name);
    assert!(temps.is_empty(), "the failed write left {temps:?}");

    Command::cargo_bin("pedirl").unwrap().args(train_args(&dir)).arg("--resume").assert().success();
    for file in ["q.bin", "curve.csv"] {
        let (a, b) = (std::fs::read(whole.join(file)).unwrap(), std::fs::read(dir.join(file)).unwrap());
        assert!(a == b, "{file} differs after the failed write and resume");
    }
}

/// `pedirl run` of a study small enough to be killed at each of its writes:
/// a baseline that checkpoints every 10 of its 40 episodes, three IRL
/// iterations (checkpoints after the first and second), the comparison
/// rollouts, the summary, the report and the .rrd.
fn study_args(out: &Path) -> Vec<std::ffi::OsString> {
    let args = [
        "run",
        "--iterations",
        "3",
        "--first-episodes",
        "30",
        "--episodes",
        "15",
        "--rollouts",
        "4",
        "--baseline-episodes",
        "40",
        "--compare-rollouts",
        "2",
        "--prototypes",
        "16",
        "--seed",
        "5",
        "--set",
        "baseline.training.window=10",
        "--set",
        "baseline.training.checkpoint_every=10",
        "--set",
        "baseline.training.eval_episodes=2",
    ];
    let mut args: Vec<std::ffi::OsString> = args.iter().map(Into::into).collect();
    args.extend(["--out".into(), out.into()]);
    args
}

/// Fields that hold wall-clock time (or where the run was resumed from):
/// the only ones a resumed study may differ in.
const CLOCK_FIELDS: [&str; 4] = ["wall_time_s", "seconds_per_iteration", "steps_per_second", "resumed_from"];

/// `value` without [`CLOCK_FIELDS`], at any depth.
fn without_clock(mut value: serde_json::Value) -> serde_json::Value {
    match &mut value {
        serde_json::Value::Object(map) => {
            for field in CLOCK_FIELDS {
                map.remove(field);
            }
            for v in map.values_mut() {
                *v = without_clock(v.take());
            }
        }
        serde_json::Value::Array(items) => {
            for v in items.iter_mut() {
                *v = without_clock(v.take());
            }
        }
        _ => {}
    }
    value
}

/// What a study's file must equal between two runs: its bytes, except for
/// the clock fields of the JSON files and of `iterations.csv`, the run
/// directory's own path (recorded as the baseline's), and for the .rrd,
/// which carries a random recording id, random layout ids and log times:
/// there, what it records (rows per entity, the layout's entities by kind).
fn comparable(path: &Path, dir: &Path) -> String {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut bytes = std::fs::read(path).unwrap();
    let textual = [".json", ".jsonl", ".csv", ".md", ".svg"].iter().any(|ext| name.ends_with(ext));
    if textual {
        bytes = String::from_utf8(bytes).unwrap().replace(&dir.display().to_string(), "<run>").into_bytes();
    }
    let text = || String::from_utf8(bytes.clone()).unwrap();
    if name.ends_with(".json") {
        without_clock(serde_json::from_slice(&bytes).unwrap()).to_string()
    } else if name.ends_with(".jsonl") {
        text().lines().map(|l| without_clock(serde_json::from_str(l).unwrap()).to_string() + "\n").collect()
    } else if name == "iterations.csv" {
        let text = text();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let clock = header.iter().position(|c| *c == "wall_time_s").unwrap();
        text.lines()
            .map(|l| {
                l.split(',').enumerate().filter(|(i, _)| *i != clock).map(|(_, f)| f).collect::<Vec<_>>().join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
    } else if name.ends_with(".rrd") {
        let mut summary = pedirl::view::read_summary(path).unwrap();
        // rerun names the layout's views and containers by random ids, as
        // it does the recording: compare their kinds and rows.
        let mut layout: Vec<(String, usize)> = std::mem::take(&mut summary.blueprint_entities)
            .into_iter()
            .map(|(entity, rows)| {
                let mut parts: Vec<&str> = entity.split('/').collect();
                if matches!(parts.get(1), Some(&"view") | Some(&"container")) && parts.len() > 2 {
                    parts[2] = "<id>";
                }
                (parts.join("/"), rows)
            })
            .collect();
        layout.sort();
        format!("{summary:?} layout {layout:?}")
    } else {
        format!("{} bytes, fnv {:016x}", bytes.len(), pedirl::seeds::fingerprint_bytes(&bytes))
    }
}

/// Every file of the study in `dir` (relative path, comparable content),
/// without the lock.
fn study_files(dir: &Path) -> std::collections::BTreeMap<String, String> {
    files_matching(dir, &|name| name != ".lock")
        .into_iter()
        .map(|p| (p.strip_prefix(dir).unwrap().display().to_string(), comparable(&p, dir)))
        .collect()
}

/// Starts the study into `out` paused in its `n`-th atomic write (`None`:
/// not paused; it is killed as soon as its directory exists, before any
/// write). Returns false when the run finished without reaching that write.
fn start_study_and_kill(out: &Path, n: Option<usize>) -> bool {
    let mut command = Process::new(env!("CARGO_BIN_EXE_pedirl"));
    command.args(study_args(out)).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Some(n) = n {
        command.env(PAUSE_IN_WRITE_ENV, format!("*:{n}"));
    }
    let mut child = command.spawn().unwrap();
    match n {
        Some(_) => {
            let stderr = BufReader::new(child.stderr.take().unwrap());
            if !stderr.lines().map_while(Result::ok).any(|line| line.starts_with(PAUSED_MARKER)) {
                assert!(child.wait().unwrap().success(), "the run failed");
                return false;
            }
        }
        None => {
            let started = Instant::now();
            while !out.join(".lock").exists() {
                assert!(started.elapsed() < KILL_DEADLINE, "no run directory after {KILL_DEADLINE:?}");
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    true
}

/// A study SIGKILLed at every one of its atomic writes (the `*:n` form of
/// the write-pause hook: checkpoints of the baseline and of IRL, the
/// baseline's q.bin, curve and summary, model.json, every iteration's
/// records and best/ files, irl-finished.json, both rollouts' MCAP, the
/// summary, every figure, report.md and replay.rrd), and once before its
/// first write, then resumed with `--resume`: every file equals the
/// uninterrupted run's (wall-clock fields excepted), and no temporary or
/// checkpoint file is left. Killed inside write n, the disk holds what a
/// kill anywhere between writes n - 1 and n leaves (plus a half-written
/// temporary file), so this covers every point of the run.
#[test]
fn a_study_killed_at_every_write_resumes_to_the_uninterrupted_result() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    Command::new(env!("CARGO_BIN_EXE_pedirl")).args(study_args(&reference)).assert().success();
    let expected = study_files(&reference);
    assert!(expected.contains_key("replay.rrd") || !cfg!(feature = "rerun"), "{:?}", expected.keys());

    // Two kills at a time; write n = 0 stands for the kill before any
    // write. A run that finishes without reaching write n has fewer.
    let next = AtomicUsize::new(0);
    let writes = AtomicUsize::new(usize::MAX);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let n = next.fetch_add(1, Ordering::SeqCst);
                if n > writes.load(Ordering::SeqCst) {
                    return;
                }
                let out = tmp.path().join(format!("killed-{n}"));
                if !start_study_and_kill(&out, (n > 0).then_some(n)) {
                    writes.fetch_min(n - 1, Ordering::SeqCst);
                    std::fs::remove_dir_all(&out).unwrap();
                    return;
                }
                let resumed =
                    Command::new(env!("CARGO_BIN_EXE_pedirl")).args(study_args(&out)).arg("--resume").assert();
                let stderr = String::from_utf8_lossy(&resumed.get_output().stderr).into_owned();
                assert!(resumed.get_output().status.success(), "resume after a kill in write {n} failed: {stderr}");
                let got = study_files(&out);
                for (file, content) in &expected {
                    assert_eq!(got.get(file), Some(content), "{file} after a kill in write {n}");
                }
                let extra: Vec<&String> = got.keys().filter(|f| !expected.contains_key(*f)).collect();
                assert!(extra.is_empty(), "left after a kill in write {n}: {extra:?}");
                std::fs::remove_dir_all(&out).unwrap();
            });
        }
    });
    let writes = writes.into_inner();
    assert!((30..usize::MAX).contains(&writes), "the study made {writes} writes");
}

/// `--resume` into a directory that holds no study refuses at once.
#[test]
fn resuming_a_study_that_never_started_names_the_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("nothing");
    let failed = Command::new(env!("CARGO_BIN_EXE_pedirl")).args(study_args(&out)).arg("--resume").assert().failure();
    let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
    assert!(err.contains("nothing") && err.contains("nothing to resume"), "{err}");
    assert!(!out.exists());
}
