//! Output paths that would destroy an input or a special file are refused,
//! by every writer of a user path (docs/robustness.md, "Output paths"):
//! `--out` onto an input (by the same path, a hard link or a symbolic
//! link), onto a FIFO, a socket or a directory; a symbolic link is written
//! through (its target replaced, the link kept).

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};

use assert_cmd::Command;

use pedirl::store::atomic::write_bytes_atomically;
use pedirl::store::mcap::{read_trajectories, write_trajectories, McapError};
use pedirl::store::output::{check_not_input, OutputPathError};

const OPEN: &str = "tests/fixtures/scenarios/open.toml";
const JUELICH: &str = "tests/fixtures/import/juelich_good.txt";
const WKT: &str = "docs/examples/hermes-bo-walkable.wkt";

fn pedirl() -> Command {
    let mut cmd = Command::cargo_bin("pedirl").expect("binary is built");
    cmd.current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Special files an output must never replace, made in `dir`: a FIFO, a
/// socket and a directory (a device node needs root, and a regression would
/// replace it: the read-only check of `/dev/null` is a unit test of
/// `store::output`).
fn special_files(dir: &Path) -> Vec<PathBuf> {
    let fifo = dir.join("fifo");
    let status = std::process::Command::new("mkfifo").arg(&fifo).status().expect("mkfifo runs");
    assert!(status.success());
    let socket = dir.join("socket");
    let listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    std::mem::forget(listener);
    let subdir = dir.join("a-directory");
    std::fs::create_dir(&subdir).unwrap();
    vec![fifo, socket, subdir]
}

fn kind(path: &Path) -> &'static str {
    let t = std::fs::symlink_metadata(path).unwrap().file_type();
    if t.is_fifo() {
        "fifo"
    } else if t.is_socket() {
        "socket"
    } else if t.is_dir() {
        "dir"
    } else if t.is_symlink() {
        "symlink"
    } else {
        "file"
    }
}

#[test]
fn library_writers_refuse_special_files_and_leave_them_as_they_were() {
    let dir = tempfile::tempdir().unwrap();
    let set = read_trajectories(&repo("data/maze-demos.mcap")).unwrap();
    for special in special_files(dir.path()) {
        let before = kind(&special);
        let err = write_bytes_atomically(&special, b"x").unwrap_err();
        assert!(err.to_string().contains(&special.display().to_string()), "{err}");
        let err = write_trajectories(&special, &set, None).unwrap_err();
        assert!(matches!(err, McapError::Output(OutputPathError::NotRegular { .. })), "{err}");
        assert_eq!(kind(&special), before, "{} was replaced", special.display());
    }
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "temporary files left: {names:?}");
}

#[test]
fn an_output_that_is_an_input_by_path_hard_link_or_symbolic_link_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("input.txt");
    std::fs::write(&input, b"recording").unwrap();
    let hard = dir.path().join("hard.txt");
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = dir.path().join("soft.txt");
    std::os::unix::fs::symlink("input.txt", &soft).unwrap();
    let dotted = dir.path().join(".").join("input.txt");
    for out in [&input, &hard, &soft, &dotted] {
        let err = check_not_input(out, &[Path::new("other"), &input]).unwrap_err();
        assert!(matches!(err, OutputPathError::SameAsInput { .. }), "{err}");
        assert!(err.to_string().contains(&out.display().to_string()), "{err}");
    }
    check_not_input(&dir.path().join("new.mcap"), &[&input]).unwrap();
}

/// Every command writing a user-named file, as (arguments before the output
/// path, arguments after, its inputs).
fn file_writers(scratch: &Path) -> Vec<(Vec<String>, Vec<PathBuf>)> {
    let q = scratch.join("train/q.bin");
    pedirl()
        .args(["train", "--scenario", OPEN, "--episodes", "10", "--eval-episodes", "1", "--out"])
        .arg(scratch.join("train"))
        .assert()
        .success();
    let s = |p: &Path| p.display().to_string();
    let demos = repo("data/maze-demos.mcap");
    let words = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        (
            words(&["import", "--format", "juelich", JUELICH, "--scenario", OPEN, "--out"]),
            vec![repo(JUELICH), repo(OPEN)],
        ),
        (words(&["demos", "synth", "--walkers", "1", "--scenario", OPEN, "--out"]), vec![repo(OPEN)]),
        (
            [words(&["rollout", "--episodes", "1", "--scenario", OPEN, "--policy"]), vec![s(&q), "--out".into()]]
                .concat(),
            vec![q.clone(), repo(OPEN)],
        ),
        (
            words(&["compare", "--real", &s(&demos), "--learned", &s(&demos), "--points", "10", "--out"]),
            vec![demos.clone()],
        ),
        (
            words(&["export", "--format", "jupedsim-sqlite", &s(&demos), "--scenario", OPEN, "--out"]),
            vec![demos.clone(), repo(OPEN)],
        ),
        (words(&["export", "--format", "pedpy-txt", &s(&demos), "--out"]), vec![demos.clone()]),
        (words(&["scenario", "wkt", OPEN, "--out"]), vec![repo(OPEN)]),
        (words(&["scenario", "from-wkt", WKT, "--base", OPEN, "--out"]), vec![repo(WKT), repo(OPEN)]),
    ]
}

#[test]
fn every_command_refuses_an_output_onto_its_input_or_a_special_file() {
    let dir = tempfile::tempdir().unwrap();
    let scratch = dir.path().join("scratch");
    std::fs::create_dir(&scratch).unwrap();
    let specials = special_files(dir.path());
    for (args, inputs) in file_writers(&scratch) {
        // Each input by its own path, a hard link and a symbolic link (of
        // copies, so that a regression cannot damage the repository).
        for (i, input) in inputs.iter().enumerate() {
            let copy = dir.path().join(format!("copy-{i}-{}", input.file_name().unwrap().to_string_lossy()));
            std::fs::copy(input, &copy).unwrap();
            let hard = dir.path().join(format!("hard-{i}"));
            let soft = dir.path().join(format!("soft-{i}"));
            let _ = std::fs::remove_file(&hard);
            let _ = std::fs::remove_file(&soft);
            std::fs::hard_link(&copy, &hard).unwrap();
            std::os::unix::fs::symlink(&copy, &soft).unwrap();
            let replaced: Vec<String> = args
                .iter()
                .map(
                    |a| if Path::new(a) == input || repo(a) == *input { copy.display().to_string() } else { a.clone() },
                )
                .collect();
            let bytes = std::fs::read(&copy).unwrap();
            for out in [&copy, &hard, &soft] {
                let failed = pedirl().args(&replaced).arg(out).assert().failure();
                let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
                assert!(
                    err.contains("same file as the input") && err.contains(&out.display().to_string()),
                    "{args:?} {err}"
                );
                assert_eq!(std::fs::read(&copy).unwrap(), bytes, "{args:?} --out {} changed the input", out.display());
            }
            assert_eq!(kind(&soft), "symlink");
        }
        for special in &specials {
            let before = kind(special);
            let failed = pedirl().args(&args).arg(special).assert().failure();
            let err = String::from_utf8_lossy(&failed.get_output().stderr).into_owned();
            assert!(
                err.contains("not a regular file") && err.contains(&special.display().to_string()),
                "{args:?} {err}"
            );
            assert_eq!(kind(special), before, "{args:?} replaced {}", special.display());
        }
    }
}

#[test]
fn a_symbolic_link_output_is_written_through_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("target.mcap");
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink("target.mcap", &link).unwrap();
    pedirl().args(["import", "--format", "juelich", JUELICH, "--out"]).arg(&link).assert().success();
    assert_eq!(kind(&link), "symlink", "the link is kept");
    assert_eq!(read_trajectories(&target).unwrap().trajectories.len(), 2, "its target holds the output");
    // Again, now replacing the existing target.
    pedirl().args(["demos", "synth", "--walkers", "3", "--out"]).arg(&link).assert().success();
    assert_eq!(kind(&link), "symlink");
    assert_eq!(read_trajectories(&target).unwrap().trajectories.len(), 3);
}
