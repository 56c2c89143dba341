//! No temporary file outlives a kill: every temporary file pedirl creates
//! follows one naming rule (`.pedirl-<name>.<random>.tmp`), and the
//! run-directory lock removes those a killed run left, in the run folder
//! and in `best/`, `baseline/`, `report/` and `report/figures/`
//! (docs/robustness.md, "Interruption").

use crate::common::TINY_STUDY;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use pedirl::store::atomic::{is_temp_name, temp_file_beside, PAUSED_MARKER, PAUSE_IN_WRITE_ENV};
use pedirl::store::lock::DirLock;

/// The folders of a run directory pedirl writes into.
const RUN_FOLDERS: [&str; 5] = ["", "best", "baseline", "report", "report/figures"];

/// Every file below `dir` (not through symbolic links).
fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let t = entry.file_type().unwrap();
        if t.is_dir() {
            found.extend(all_files(&entry.path()));
        } else {
            found.push(entry.path());
        }
    }
    found
}

fn temp_files(dir: &Path) -> Vec<PathBuf> {
    all_files(dir).into_iter().filter(|p| p.file_name().unwrap().to_string_lossy().ends_with(".tmp")).collect()
}

#[test]
fn the_lock_removes_every_kind_of_temporary_file_in_every_folder_of_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let outside = tmp.path().join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    let mut planted = Vec::new();
    let mut kept = Vec::new();
    for folder in RUN_FOLDERS {
        let dir = run.join(folder);
        std::fs::create_dir_all(&dir).unwrap();
        // What the writers create, kept as a kill would keep them.
        for target in ["rollouts.mcap", "q.bin", "report.md", "paths.svg", "summary.json"] {
            let (_, file) = temp_file_beside(&dir.join(target)).unwrap();
            let (_, path) = file.keep().unwrap();
            assert!(is_temp_name(&path.file_name().unwrap().to_string_lossy()), "{}", path.display());
            planted.push(path);
        }
        // The MCAP writer's name before the one rule.
        let legacy = dir.join(".rollouts.mcap.Ab3xYz.tmp");
        std::fs::write(&legacy, b"half").unwrap();
        planted.push(legacy);
        // The user's own files stay.
        for name in ["notes.tmp", ".hidden", "data.mcap"] {
            std::fs::write(dir.join(name), b"mine").unwrap();
            kept.push(dir.join(name));
        }
    }
    // A temporary-looking file behind a symbolic link is not the run's.
    let foreign = outside.join(".pedirl-x.y.tmp");
    std::fs::write(&foreign, b"not ours").unwrap();
    std::os::unix::fs::symlink(&outside, run.join("best/link")).unwrap();

    let lock = DirLock::acquire(&run).unwrap();
    for path in &planted {
        assert!(!path.exists(), "left behind: {}", path.display());
    }
    for path in kept.iter().chain([&foreign]) {
        assert!(path.exists(), "removed: {}", path.display());
    }
    drop(lock);
}

/// Starts `pedirl args`, waits until the write-pause hook stops it inside
/// the write of `file`, SIGKILLs it and returns the temporary files it left.
fn kill_in_write(args: &[String], file: &str, out: &Path) -> Vec<PathBuf> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pedirl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env(PAUSE_IN_WRITE_ENV, file)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let paused = stderr.lines().map_while(Result::ok).any(|line| line.starts_with(PAUSED_MARKER));
    assert!(paused, "pedirl {args:?} ended without reaching the write of {file}");
    child.kill().unwrap();
    child.wait().unwrap();
    temp_files(out)
}

#[test]
fn a_run_killed_inside_any_of_its_writes_leaves_no_temporary_file_after_the_next_locked_command() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let mut run: Vec<String> =
        ["run".to_string()].into_iter().chain(TINY_STUDY.iter().map(|s| s.to_string())).collect();
    run.extend(["--out".to_string(), out.display().to_string()]);
    pedirl_ok(&run);
    // The rollouts' MCAP (in baseline/ and best/), a figure, the report page
    // and the summary: the writes of every folder of a run.
    for file in ["rollouts.mcap", "rollouts.mcap:2", "paths.svg", "report.md", "summary.json:2"] {
        let left = kill_in_write(&run, file, &out);
        assert_eq!(left.len(), 1, "killed in the write of {file}: {left:?}");
        let name = left[0].file_name().unwrap().to_string_lossy().into_owned();
        assert!(is_temp_name(&name), "{name} does not follow the naming rule");
        // The next command that locks the directory removes it.
        let relock = if file.starts_with("paths.svg") || file.starts_with("report.md") {
            vec!["report".to_string(), out.display().to_string()]
        } else {
            run.clone()
        };
        pedirl_ok(&relock);
        assert!(temp_files(&out).is_empty(), "after a kill in {file}: {:?}", temp_files(&out));
    }
}

fn pedirl_ok(args: &[String]) {
    let out = Command::new(env!("CARGO_BIN_EXE_pedirl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "pedirl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}
