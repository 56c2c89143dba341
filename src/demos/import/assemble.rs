//! The format-independent half of an import: group rows by pedestrian,
//! check order, repair duplicates and short gaps, convert frames to
//! seconds, check speeds, and build the set and its report.

use std::collections::HashMap;
use std::path::Path;

use super::error::{ImportError, Stamp};
use super::options::{DuplicatePolicy, ImportOptions};
use super::report::{ImportReport, RepairKind, RepairLog, TransformReport};
use super::TraceFormat;
use crate::scenario::MAX_COORDINATE;
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};

/// One data row, already in scenario metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    /// Pedestrian id.
    pub id: u64,
    /// Frame or time as written.
    pub stamp: Stamp,
    /// Position, metres, transformed.
    pub position: [f64; 2],
    /// Velocity, metres per second, transformed, when the file has one.
    pub velocity: Option<[f64; 2]>,
    /// The row's other numeric fields (height, vertical speed; 0 when
    /// absent), so that "exact duplicate" covers the whole row.
    pub extra: [f64; 2],
    /// Line number, 1-based.
    pub line: usize,
}

/// Where a parser hands each row, in file order (the [`Grouper`]).
pub(crate) type RowSink<'a> = dyn FnMut(Row) -> Result<(), ImportError> + 'a;

/// How stamps become seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Timing {
    /// Frame numbers; `rate` recorded frames per second, `step` frame
    /// numbers per recorded frame.
    Frames { rate: f64, step: i64 },
    /// Times in seconds.
    Seconds,
}

/// What a format parser hands to [`assemble`] besides the rows it fed to
/// the [`Grouper`].
#[derive(Debug)]
pub(crate) struct Parsed {
    /// Column layout found, for the report.
    pub layout: String,
    /// Blank and comment lines skipped.
    pub lines_ignored: usize,
    /// How to turn stamps into seconds.
    pub timing: Timing,
    /// Metres per file unit applied.
    pub unit_scale: f64,
}

/// Rows of one pedestrian, in file order, without duplicates: their
/// stamps strictly increase (a backward step is an error), so a repeat is
/// found by binary search, without an index beside the rows.
struct Track {
    id: u64,
    rows: Vec<Row>,
}

/// Order of two stamps (all stamps of a file are of one kind, and finite;
/// -0.0 and 0.0 are the same time).
fn stamp_order(a: Stamp, b: Stamp) -> std::cmp::Ordering {
    if is_before(a, b) {
        std::cmp::Ordering::Less
    } else if is_before(b, a) {
        std::cmp::Ordering::Greater
    } else {
        std::cmp::Ordering::Equal
    }
}

fn is_before(a: Stamp, b: Stamp) -> bool {
    match (a, b) {
        (Stamp::Frame(a), Stamp::Frame(b)) => a < b,
        (Stamp::Time(a), Stamp::Time(b)) => a < b,
        (Stamp::Frame(a), Stamp::Time(b)) => (a as f64) < b,
        (Stamp::Time(a), Stamp::Frame(b)) => a < b as f64,
    }
}

fn seconds(stamp: Stamp, timing: Timing) -> f64 {
    match (stamp, timing) {
        (Stamp::Frame(frame), Timing::Frames { rate, step }) => frame as f64 / (rate * step as f64),
        (Stamp::Frame(frame), Timing::Seconds) => frame as f64,
        (Stamp::Time(time), _) => time,
    }
}

fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s]
}

/// Checks and repairs the rows `grouper` collected and builds the set and
/// report. Each pedestrian's rows are freed as its samples are built, so
/// the rows and the samples are never both held whole.
pub(crate) fn assemble(
    path: &Path,
    format: TraceFormat,
    parsed: Parsed,
    grouper: Grouper<'_>,
    options: &ImportOptions,
) -> Result<(TrajectorySet, ImportReport), ImportError> {
    let Grouper { tracks, rows: samples_read, mut log, .. } = grouper;
    let pedestrians_read = tracks.len();

    let source = TrajectorySource { origin: path.display().to_string(), kind: format.name().to_string() };
    let mut trajectories = Vec::with_capacity(tracks.len());
    for track in tracks {
        if track.rows.len() < 2 {
            log.record(RepairKind::SingleSampleDropped, track.id, track.rows.len());
            continue;
        }
        let samples = samples_of(path, &track, parsed.timing, options, &mut log)?;
        trajectories.push(Trajectory { id: track.id, samples, source: source.clone() });
    }

    if trajectories.is_empty() {
        return Err(ImportError::NoTrajectories { path: path.to_path_buf(), pedestrians: pedestrians_read });
    }

    let (frame_rate, frame_step) = match parsed.timing {
        Timing::Frames { rate, step } => (Some(rate), Some(step)),
        Timing::Seconds => (None, None),
    };
    let set = TrajectorySet {
        trajectories,
        frame_rate,
        description: format!("{} recording {}", format.name(), path.display()),
    };
    let report = ImportReport {
        file: path.to_path_buf(),
        format,
        layout: parsed.layout,
        lines_ignored: parsed.lines_ignored,
        pedestrians_read,
        samples_read,
        pedestrians_kept: set.trajectories.len(),
        samples_kept: set.sample_count(),
        frame_rate,
        frame_step,
        unit_scale: parsed.unit_scale,
        transform: TransformReport::of(&options.transform, format.native_unit_scale()),
        repairs: log.finish(),
    };
    Ok((set, report))
}

/// Groups rows by id (first appearance order) as the parser reads them,
/// removing exact repeats and rejecting conflicting repeats, backward steps
/// within a pedestrian and positions out of range.
pub(crate) struct Grouper<'p> {
    path: &'p Path,
    duplicates: DuplicatePolicy,
    tracks: Vec<Track>,
    index: HashMap<u64, usize>,
    log: RepairLog,
    /// Rows pushed.
    rows: usize,
}

impl<'p> Grouper<'p> {
    /// An empty grouping for the rows of `path`.
    pub(crate) fn new(path: &'p Path, duplicates: DuplicatePolicy) -> Self {
        Self { path, duplicates, tracks: Vec::new(), index: HashMap::new(), log: RepairLog::default(), rows: 0 }
    }

    /// Adds the next row of the file.
    pub(crate) fn push(&mut self, row: Row) -> Result<(), ImportError> {
        let path = self.path;
        self.rows += 1;
        let [x, y] = row.position;
        if !(x.abs() <= MAX_COORDINATE && y.abs() <= MAX_COORDINATE) {
            return Err(ImportError::CoordinateOutOfRange {
                path: path.to_path_buf(),
                line: row.line,
                x,
                y,
                limit: MAX_COORDINATE,
            });
        }
        let tracks = &mut self.tracks;
        let slot = *self.index.entry(row.id).or_insert_with(|| {
            tracks.push(Track { id: row.id, rows: Vec::new() });
            tracks.len() - 1
        });
        let track = &mut tracks[slot];
        if let Ok(first) = track.rows.binary_search_by(|r| stamp_order(r.stamp, row.stamp)) {
            let first = track.rows[first];
            let same = first.position == row.position && first.velocity == row.velocity && first.extra == row.extra;
            if !same {
                return Err(ImportError::ConflictingDuplicate {
                    path: path.to_path_buf(),
                    line: row.line,
                    first_line: first.line,
                    pedestrian: row.id,
                    stamp: row.stamp,
                });
            }
            return match self.duplicates {
                DuplicatePolicy::RemoveExact => {
                    self.log.record(RepairKind::DuplicateRemoved, row.id, 1);
                    Ok(())
                }
                DuplicatePolicy::Error => Err(ImportError::DuplicateSample {
                    path: path.to_path_buf(),
                    line: row.line,
                    first_line: first.line,
                    pedestrian: row.id,
                    stamp: row.stamp,
                }),
            };
        }
        if let Some(last) = track.rows.last() {
            if is_before(row.stamp, last.stamp) {
                return Err(ImportError::FramesBackwards {
                    path: path.to_path_buf(),
                    line: row.line,
                    pedestrian: row.id,
                    previous: last.stamp,
                    previous_line: last.line,
                    current: row.stamp,
                });
            }
        }
        track.rows.push(row);
        Ok(())
    }
}

/// The samples of one track (at least two rows): gaps filled, stamps in
/// seconds, speeds checked.
fn samples_of(
    path: &Path,
    track: &Track,
    timing: Timing,
    options: &ImportOptions,
    log: &mut RepairLog,
) -> Result<Vec<TrajectorySample>, ImportError> {
    let sample = |row: &Row| TrajectorySample {
        velocity: row.velocity,
        ..TrajectorySample::at(seconds(row.stamp, timing), row.position)
    };
    let mut samples = Vec::with_capacity(track.rows.len());
    samples.push(sample(&track.rows[0]));
    for pair in track.rows.windows(2) {
        let [a, b] = [pair[0], pair[1]];
        let [ta, tb] = [seconds(a.stamp, timing), seconds(b.stamp, timing)];
        let distance = (b.position[0] - a.position[0]).hypot(b.position[1] - a.position[1]);
        let speed = distance / (tb - ta);
        if speed > options.max_speed {
            return Err(ImportError::ImplausibleSpeed {
                path: path.to_path_buf(),
                line: b.line,
                pedestrian: track.id,
                speed,
                limit: options.max_speed,
            });
        }
        if let (Stamp::Frame(fa), Stamp::Frame(fb), Timing::Frames { step, .. }) = (a.stamp, b.stamp, timing) {
            let diff = fb - fa;
            if diff % step != 0 {
                return Err(ImportError::OffGrid {
                    path: path.to_path_buf(),
                    line: b.line,
                    pedestrian: track.id,
                    previous: fa,
                    frame: fb,
                    step,
                });
            }
            let missing = diff / step - 1;
            if missing > i64::from(options.repair.max_gap_frames) {
                return Err(ImportError::GapTooLarge {
                    path: path.to_path_buf(),
                    line: b.line,
                    pedestrian: track.id,
                    from_frame: fa,
                    to_frame: fb,
                    missing,
                    limit: options.repair.max_gap_frames,
                });
            }
            if missing > 0 {
                for k in 1..=missing {
                    let s = k as f64 / (missing + 1) as f64;
                    let frame = fa + k * step;
                    let velocity = match (a.velocity, b.velocity) {
                        (Some(va), Some(vb)) => Some(lerp(va, vb, s)),
                        _ => None,
                    };
                    samples.push(TrajectorySample {
                        velocity,
                        ..TrajectorySample::at(seconds(Stamp::Frame(frame), timing), lerp(a.position, b.position, s))
                    });
                }
                // `missing` is at most the u32 gap limit, so it fits.
                log.record(RepairKind::GapInterpolated, track.id, missing as usize);
            }
        }
        samples.push(sample(&b));
    }
    Ok(samples)
}
