//! The streamed import (docs/robustness.md, "Memory"): rows sorted by
//! pedestrian through a bounded buffer and spilled runs give exactly what
//! the unspilled import gives, the runs are gone on every exit, and the
//! per-pedestrian and per-file limits refuse with file, pedestrian and line.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};

use pedirl::demos::import::{
    import_bytes, import_bytes_into, import_file_into, CollectSink, ImportError, ImportOptions, ImportReport,
    SpillOptions, TraceFormat, TrajectorySink, MAX_PEDESTRIANS, MAX_SAMPLES_PER_PEDESTRIAN,
};
use pedirl::store::mcap::TrajectorySetMeta;
use pedirl::trajectory::{Trajectory, TrajectorySet};

/// Spill options putting runs into `dir` after `buffer_rows` rows.
fn spill_into(dir: &Path, buffer_rows: usize) -> SpillOptions {
    SpillOptions { dir: Some(dir.to_path_buf()), buffer_rows }
}

/// Files this process holds open in `dir`: the spill runs are unlinked
/// from the start, so a directory listing never shows them, but
/// `/proc/self/fd` does (as `DIR/#inode (deleted)` or similar).
fn open_files_in(dir: &Path) -> usize {
    let Ok(fds) = std::fs::read_dir("/proc/self/fd") else { return 0 };
    let dir = dir.to_string_lossy().into_owned();
    fds.flatten()
        .filter_map(|fd| std::fs::read_link(fd.path()).ok())
        .filter(|target| target.to_string_lossy().starts_with(&format!("{dir}/")))
        .count()
}

/// Collects the set and records the most spill files seen open at once
/// while trajectories were handed on (during the merge).
struct WatchingSink {
    dir: PathBuf,
    inner: CollectSink,
    most_open: usize,
}

impl WatchingSink {
    fn new(dir: &Path) -> Self {
        Self { dir: dir.to_path_buf(), inner: CollectSink::default(), most_open: 0 }
    }
}

impl TrajectorySink for WatchingSink {
    fn begin(&mut self, meta: TrajectorySetMeta) -> Result<(), ImportError> {
        self.inner.begin(meta)
    }

    fn trajectory(&mut self, trajectory: Trajectory) -> Result<(), ImportError> {
        self.most_open = self.most_open.max(open_files_in(&self.dir));
        self.inner.trajectory(trajectory)
    }
}

/// The result of an import as text that tells every bit apart (Debug
/// prints -0.0 and the shortest round-trip form of each float).
fn outcome(result: &Result<(TrajectorySet, ImportReport), ImportError>) -> String {
    match result {
        Ok((set, report)) => format!("{set:?}\n{report:?}"),
        Err(e) => format!("error: {e:?}"),
    }
}

/// A random trace of `format`: pedestrians with random ids interleaved at
/// random, each walking forward in frames (or seconds) with gaps, exact
/// repeats and now and then a single-sample pedestrian; with `faults`,
/// also conflicting repeats, backward steps, long gaps and jumps.
fn random_trace(rng: &mut impl Rng, format: TraceFormat, faults: bool) -> String {
    let pedestrians = rng.random_range(1..12);
    // Per pedestrian: id, next frame, position (file units), remaining rows.
    let mut walkers: Vec<(u64, i64, [f64; 2], usize)> = (0..pedestrians)
        .map(|_| {
            let rows = if rng.random_bool(0.15) { 1 } else { rng.random_range(2..40) };
            // Ids from a small range, so now and then two walks share one
            // (interleaved: mostly an error, found the same way).
            (rng.random_range(0..200), rng.random_range(0..50), [rng.random_range(0.0..5.0), 0.0], rows)
        })
        .collect();
    let step = match format {
        TraceFormat::Eth => 6,
        _ => 1,
    };
    let mut text = String::new();
    if format == TraceFormat::Csv {
        text.push_str("id,time,x,y\n");
    }
    while walkers.iter().any(|w| w.3 > 0) {
        let i = rng.random_range(0..walkers.len());
        let (id, frame, position, left) = &mut walkers[i];
        if *left == 0 {
            continue;
        }
        *left -= 1;
        let (f, [x, y]) = (*frame, *position);
        let mut line = |frame: i64, x: f64, y: f64| match format {
            TraceFormat::Juelich => writeln!(text, "{id} {frame} {:.1} {:.1} 170.0", x * 100.0, y * 100.0),
            TraceFormat::Csv => writeln!(text, "{id},{},{x},{y}", frame as f64 / 4.0),
            _ => writeln!(text, "{frame} {id} {x} 0 {y} 0.5 0 {}", x / 10.0),
        };
        line(f, x, y).unwrap();
        if rng.random_bool(0.1) {
            // An exact repeat, now or (out of line) later in the file.
            line(f, x, y).unwrap();
        }
        if faults && rng.random_bool(0.02) {
            line(f, x + 0.5, y).unwrap();
        }
        if faults && rng.random_bool(0.02) {
            line(f - step, x, y).unwrap();
        }
        let gap = if faults && rng.random_bool(0.02) {
            40
        } else if rng.random_bool(0.2) {
            3
        } else {
            1
        };
        let jump = if faults && rng.random_bool(0.02) { 500.0 } else { 0.1 };
        *frame += gap * step;
        position[1] += jump * gap as f64;
    }
    text
}

/// Spilled through runs of a few rows (many runs, the intermediate merge
/// of MAX_MERGE_RUNS included) or not at all, every random interleaved
/// input gives the same set and report, or the same error.
#[test]
fn the_spilled_import_equals_the_unspilled_one_on_random_interleaved_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let (mut spilled_cases, mut imported) = (0, 0);
    for seed in 0..300u64 {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        for format in [TraceFormat::Juelich, TraceFormat::Csv, TraceFormat::Eth] {
            let text = random_trace(&mut rng, format, seed % 3 == 0);
            let options = ImportOptions::default();
            let name = Path::new("random.txt");
            let whole = import_bytes(name, text.as_bytes(), format, &options);
            imported += usize::from(whole.is_ok());
            for buffer_rows in [1, 2, 7] {
                let mut sink = WatchingSink::new(dir.path());
                let spilled = import_bytes_into(
                    name,
                    text.as_bytes(),
                    format,
                    &options,
                    &spill_into(dir.path(), buffer_rows),
                    &mut sink,
                )
                .map(|report| (sink.inner.into_set(), report));
                assert_eq!(
                    outcome(&spilled),
                    outcome(&whole),
                    "seed {seed}, {format:?}, {buffer_rows} rows a run, input:\n{text}"
                );
                if sink.most_open > 1 {
                    spilled_cases += 1;
                }
                assert_eq!(open_files_in(dir.path()), 0, "seed {seed}: a spill file is still open");
            }
        }
    }
    // Most inputs have far more rows than the budgets, so several runs
    // were open during the merge (on Linux, where /proc tells).
    // Successes and errors both occur, in good numbers.
    assert!((300..600).contains(&imported), "{imported} of 900 inputs imported");
    if Path::new("/proc/self/fd").exists() {
        assert!(spilled_cases > 600, "only {spilled_cases} imports merged several runs");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// Every fixture in every text format gives the same result or error
/// with a one-row spill budget as in memory.
#[test]
fn every_fixture_imports_the_same_through_one_row_runs() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/import");
    let dir = tempfile::tempdir().unwrap();
    let mut compared = 0;
    for entry in std::fs::read_dir(&fixtures).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        for format in [TraceFormat::Juelich, TraceFormat::Csv, TraceFormat::Eth] {
            let options = ImportOptions::default();
            let whole = import_bytes(&path, &bytes, format, &options);
            let mut sink = CollectSink::default();
            let spilled = import_file_into(&path, format, &options, &spill_into(dir.path(), 1), &mut sink)
                .map(|report| (sink.into_set(), report));
            assert_eq!(outcome(&spilled), outcome(&whole), "{} as {format:?}", path.display());
            compared += 1;
        }
    }
    assert!(compared >= 60, "only {compared} comparisons");
}

/// A trace of `pedestrians` interleaved pedestrians of `frames` frames each.
fn interleaved(pedestrians: u64, frames: i64) -> String {
    let mut text = String::new();
    for frame in 0..frames {
        for id in 1..=pedestrians {
            writeln!(text, "{id} {frame} {} {}", id * 50, frame * 5).unwrap();
        }
    }
    text
}

/// The spill files are unlinked from the start and closed when the import
/// ends: none is left open or in the folder after a success, after an
/// error found while merging and after one found while reading.
#[test]
fn spill_files_are_gone_after_success_and_after_errors() {
    let dir = tempfile::tempdir().unwrap();
    let format = TraceFormat::Juelich;
    let options = ImportOptions::default();
    let good = interleaved(20, 30);

    let mut sink = WatchingSink::new(dir.path());
    let report = import_bytes_into(
        Path::new("good.txt"),
        good.as_bytes(),
        format,
        &options,
        &spill_into(dir.path(), 25),
        &mut sink,
    )
    .unwrap();
    assert_eq!((report.pedestrians_kept, report.samples_kept), (20, 600));
    if Path::new("/proc/self/fd").exists() {
        // 600 rows in runs of 25: 24 runs, all open during the merge.
        assert_eq!(sink.most_open, 24);
    }
    assert_eq!(open_files_in(dir.path()), 0);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    // The last pedestrian steps back: found in the merge, with spill files open.
    let backwards = format!("{good}20 100 1000 500\n20 50 1000 250\n");
    let mut sink = WatchingSink::new(dir.path());
    let err = import_bytes_into(
        Path::new("back.txt"),
        backwards.as_bytes(),
        format,
        &options,
        &spill_into(dir.path(), 25),
        &mut sink,
    )
    .unwrap_err();
    assert!(matches!(err, ImportError::FramesBackwards { line: 602, pedestrian: 20, .. }), "{err:?}");
    assert!(err.to_string().starts_with("back.txt: line 602:"), "{err}");
    assert_eq!(open_files_in(dir.path()), 0);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    // A broken last line: found while reading, after runs were spilled.
    let broken = format!("{good}1 99 x 0\n");
    let err = import_bytes_into(
        Path::new("broken.txt"),
        broken.as_bytes(),
        format,
        &options,
        &spill_into(dir.path(), 25),
        &mut CollectSink::default(),
    )
    .unwrap_err();
    assert!(matches!(err, ImportError::NotNumeric { line: 601, .. }), "{err:?}");
    assert_eq!(open_files_in(dir.path()), 0);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

    // A folder that cannot take the runs is a typed error naming it.
    let missing = dir.path().join("missing");
    let err = import_bytes_into(
        Path::new("good.txt"),
        good.as_bytes(),
        format,
        &options,
        &spill_into(&missing, 25),
        &mut CollectSink::default(),
    )
    .unwrap_err();
    assert!(matches!(err, ImportError::Spill { .. }), "{err:?}");
    assert!(err.to_string().contains("good.txt") && err.to_string().contains("missing"), "{err}");
}

/// Errors are found in file order while the file is read (format, range,
/// limits), then per pedestrian in order of first appearance (repeats,
/// backward steps, gaps, speeds): a broken line after a backward step is
/// the error reported, and an earlier pedestrian's error comes before a
/// later pedestrian's even when it is further down the file.
#[test]
fn errors_are_found_while_reading_then_per_pedestrian() {
    let options = ImportOptions::default();
    let import = |text: &str| import_bytes(Path::new("order.txt"), text.as_bytes(), TraceFormat::Juelich, &options);
    let err = import("1 5 0 0\n1 4 0 0\n1 6 x 0\n").unwrap_err();
    assert!(matches!(err, ImportError::NotNumeric { line: 3, .. }), "{err:?}");
    // Pedestrian 2 steps back on line 4, pedestrian 1 (first seen on
    // line 1) on line 5: pedestrian 1's comes first.
    let err = import("1 1 0 0\n2 1 0 0\n2 3 0 0\n2 2 0 0\n1 0 0 0\n").unwrap_err();
    assert!(matches!(err, ImportError::FramesBackwards { line: 5, pedestrian: 1, .. }), "{err:?}");
}

/// One pedestrian past MAX_SAMPLES_PER_PEDESTRIAN is refused with file,
/// pedestrian and line: by its rows as they are read, and by the samples
/// gap filling would make.
#[test]
fn one_pedestrian_beyond_the_sample_limit_is_refused_naming_file_pedestrian_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let spill = spill_into(dir.path(), SpillOptions::default().buffer_rows);
    let mut text = String::with_capacity(20 * MAX_SAMPLES_PER_PEDESTRIAN);
    for frame in 0..=MAX_SAMPLES_PER_PEDESTRIAN {
        writeln!(text, "7 {frame} 0 {}", frame / 16).unwrap();
    }
    let err = import_bytes_into(
        Path::new("giant.txt"),
        text.as_bytes(),
        TraceFormat::Juelich,
        &ImportOptions::default(),
        &spill,
        &mut CollectSink::default(),
    )
    .unwrap_err();
    let line = MAX_SAMPLES_PER_PEDESTRIAN + 1;
    assert!(
        matches!(err, ImportError::TooManySamples { line: l, pedestrian: 7, limit, .. }
            if l == line && limit == MAX_SAMPLES_PER_PEDESTRIAN),
        "{err:?}"
    );
    let message = err.to_string();
    assert!(message.starts_with(&format!("giant.txt: line {line}: pedestrian 7 ")), "{message}");
    assert_eq!(open_files_in(dir.path()), 0);

    // Rows 1,001 frames apart (1,000 missing, the most the gap limit
    // fills): 1 + 999 x 1,001 = 1,000,000 samples fit, the 1,001st row's
    // gap passes the limit.
    let mut options = ImportOptions::default();
    options.repair.max_gap_frames = 1_000;
    let mut text = String::new();
    for row in 0..1_001 {
        writeln!(text, "3 {} 0 {}", row * 1_001, row * 100).unwrap();
    }
    let err = import_bytes(Path::new("gaps.txt"), text.as_bytes(), TraceFormat::Juelich, &options).unwrap_err();
    assert!(matches!(err, ImportError::TooManySamples { line: 1001, pedestrian: 3, .. }), "{err:?}");
    assert!(err.to_string().starts_with("gaps.txt: line 1001: pedestrian 3 "), "{err}");
    // One row fewer is exactly the limit, and imports.
    let fewer: String = text.lines().take(1_000).map(|l| format!("{l}\n")).collect();
    let (set, _) = import_bytes(Path::new("gaps.txt"), fewer.as_bytes(), TraceFormat::Juelich, &options).unwrap();
    assert_eq!(set.trajectories[0].samples.len(), MAX_SAMPLES_PER_PEDESTRIAN);
}

/// More than MAX_PEDESTRIANS distinct ids are refused at the first row of
/// the one past the limit.
#[test]
fn more_pedestrians_than_the_limit_are_refused_naming_file_pedestrian_and_line() {
    let mut text = String::with_capacity(16 * MAX_PEDESTRIANS);
    for id in 0..=MAX_PEDESTRIANS {
        writeln!(text, "{id} 0 0 0").unwrap();
    }
    let err = import_bytes(Path::new("crowd.txt"), text.as_bytes(), TraceFormat::Juelich, &ImportOptions::default())
        .unwrap_err();
    let (line, id) = (MAX_PEDESTRIANS + 1, MAX_PEDESTRIANS as u64);
    assert!(
        matches!(err, ImportError::TooManyPedestrians { line: l, pedestrian, .. } if l == line && pedestrian == id),
        "{err:?}"
    );
    assert!(err.to_string().starts_with(&format!("crowd.txt: line {line}: pedestrian {id} ")), "{err}");
}

/// `pedirl import` of a file larger than the sort buffer (so it spills
/// beside its output and merges) writes the same file as writing the set
/// the unspilled library import collects, and leaves only that file.
#[test]
fn the_cli_import_of_a_file_past_the_sort_buffer_writes_what_the_unspilled_import_collects() {
    use assert_cmd::Command;
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("many.txt");
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("many.mcap");
    // 150 pedestrians of 5,000 frames, frame by frame: 750,000 rows, more
    // than the default buffer (about 700,000).
    let text = interleaved(150, 5_000);
    assert!(text.lines().count() > SpillOptions::default().buffer_rows);
    std::fs::write(&input, &text).unwrap();
    Command::cargo_bin("pedirl")
        .unwrap()
        .args(["import", "--format", "juelich"])
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let names: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["many.mcap"]);

    let whole = SpillOptions { dir: None, buffer_rows: usize::MAX };
    let mut sink = CollectSink::default();
    import_file_into(&input, TraceFormat::Juelich, &ImportOptions::default(), &whole, &mut sink).unwrap();
    let expected = out_dir.join("expected.mcap");
    pedirl::store::mcap::write_trajectories(&expected, &sink.into_set(), None).unwrap();
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&expected).unwrap(), "the two files differ");
}
