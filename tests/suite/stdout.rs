//! Printing to a closed pipe (`pedirl ... | head`) or a full disk
//! (`> /dev/full`) never panics, for every command: a closed pipe ends the
//! command quietly with status 0, a full disk with status 1 and a message
//! naming standard output (docs/robustness.md, "Standard output").

use crate::common::TINY_STUDY;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn binary() -> PathBuf {
    assert_cmd::cargo::cargo_bin("pedirl")
}

fn command(args: &[String]) -> Command {
    let mut cmd = Command::new(binary());
    cmd.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    cmd
}

/// Every command that prints, with arguments that make it quick; `scratch`
/// holds their outputs, `tag` keeps two rounds apart.
fn every_command(scratch: &Path, tag: &str) -> Vec<Vec<String>> {
    let p = |name: &str| scratch.join(format!("{tag}-{name}")).display().to_string();
    let open = "tests/fixtures/scenarios/open.toml";
    let juelich = "tests/fixtures/import/juelich_good.txt";
    let words = |s: &str| s.split_whitespace().map(str::to_string).collect::<Vec<_>>();
    let with = |s: &str, tail: &[String]| {
        let mut v = words(s);
        v.extend(tail.iter().cloned());
        v
    };
    let tiny: Vec<String> = TINY_STUDY.iter().map(|s| s.to_string()).collect();
    let study = p("study");
    vec![
        words("--help"),
        words("--version"),
        words("import --help"),
        words("scenario check assets/maze.toml"),
        words("scenario check assets/maze.toml --json"),
        with(&format!("import --format juelich {juelich} --out"), &[p("import.mcap")]),
        with(&format!("import --format juelich {juelich} --json --out"), &[p("import-json.mcap")]),
        with("demos synth --walkers 2 --seed 1 --out", &[p("synth.mcap")]),
        with("replay --traces data/maze-demos.mcap --out", &[p("replay")]),
        with("replay --traces data/maze-demos.mcap --json --out", &[p("replay-json")]),
        with(&format!("train --scenario {open} --episodes 20 --eval-episodes 2 --out"), &[p("train")]),
        with(&format!("train --scenario {open} --episodes 20 --eval-episodes 2 --json --out"), &[p("train-json")]),
        with("compare --real data/maze-demos.mcap --learned data/maze-demos.mcap --points 20", &[]),
        with("compare --real data/maze-demos.mcap --learned data/maze-demos.mcap --points 20 --json", &[]),
        words("scenario wkt maze"),
        with("export --format pedpy-txt data/maze-demos.mcap --out", &[p("export.txt")]),
        with("export --format jupedsim-sqlite data/maze-demos.mcap --scenario maze --out", &[p("export.sqlite")]),
        with("import --format jupedsim-sqlite", &[p("export.sqlite"), "--out".into(), p("jupedsim.mcap")]),
        words("irl --print-config"),
        words("run --print-config"),
        with("grid maxent-5x5 --iterations 5 --demos 5 --out", &[p("grid")]),
        words("bench --seconds 0.02"),
        with("bench --seconds 0.02 --json", &[]),
        {
            let mut v = with("run --out", std::slice::from_ref(&study));
            v.extend(tiny.iter().cloned());
            v
        },
        {
            let mut v = with("run --json --out", &[p("study-json")]);
            v.extend(tiny.iter().cloned());
            v
        },
        {
            let mut v = with("irl --json --out", &[p("irl")]);
            v.extend(tiny.iter().cloned());
            v
        },
        // These read the study above (run in order).
        with("report", std::slice::from_ref(&study)),
        with("compare --random-draws 5 --irl", std::slice::from_ref(&study)),
        with("rollout --episodes 2 --policy", &[format!("{study}/best/q.bin"), "--out".into(), p("rollout.mcap")]),
        with("view --episodes 1", &[study.clone(), "--out".into(), p("view.rrd")]),
    ]
}

/// `/dev/full` (a device whose writes fail with "no space left"), or
/// `None` with a note on systems without it.
fn dev_full() -> Option<&'static Path> {
    let full = Path::new("/dev/full");
    if full.exists() {
        Some(full)
    } else {
        println!("skipping: no /dev/full on this system");
        None
    }
}

fn stderr_of(child: std::process::Child) -> (std::process::ExitStatus, String) {
    let out = child.wait_with_output().expect("the command ran");
    (out.status, String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn every_command_printing_to_a_full_disk_fails_with_a_message_and_no_panic() {
    let Some(full) = dev_full() else {
        return;
    };
    let scratch = tempfile::tempdir().unwrap();
    for args in every_command(scratch.path(), "full") {
        let sink = std::fs::OpenOptions::new().write(true).open(full).unwrap();
        let child = command(&args).stdout(sink).stderr(Stdio::piped()).spawn().unwrap();
        let (status, stderr) = stderr_of(child);
        assert!(!stderr.contains("panicked"), "pedirl {args:?} panicked: {stderr}");
        assert_eq!(status.code(), Some(1), "pedirl {args:?}: {stderr}");
        assert!(stderr.contains("error: writing to standard output: No space left on device"), "{args:?}: {stderr}");
    }
}

#[test]
fn every_command_printing_into_a_closed_pipe_ends_quietly() {
    let scratch = tempfile::tempdir().unwrap();
    for args in every_command(scratch.path(), "pipe") {
        let mut child = command(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        // The reader goes away before the command prints, like `| head -0`.
        drop(child.stdout.take());
        let mut stderr = String::new();
        child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
        let status = child.wait().unwrap();
        assert!(!stderr.contains("panicked"), "pedirl {args:?} panicked: {stderr}");
        assert_eq!(status.code(), Some(0), "pedirl {args:?}: {stderr}");
        assert!(!stderr.contains("error"), "pedirl {args:?}: {stderr}");
    }
    // The work was done: the files were written before anything was printed.
    assert!(scratch.path().join("pipe-study/summary.json").is_file());
    assert!(scratch.path().join("pipe-import.mcap").is_file());
}

#[test]
fn a_closed_stderr_does_not_turn_an_error_into_a_panic() {
    let Some(full) = dev_full() else {
        return;
    };
    for args in [vec!["scenario", "check", "no-such-file.toml"], vec!["no-such-command"]] {
        let sink = std::fs::OpenOptions::new().write(true).open(full).unwrap();
        let status = Command::new(binary()).args(&args).stderr(sink).status().unwrap();
        assert!(matches!(status.code(), Some(1 | 2)), "pedirl {args:?}: {status}");
    }
}
