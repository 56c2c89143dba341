//! The format-independent half of an import: group rows by pedestrian,
//! check order, repair duplicates and short gaps, convert frames to
//! seconds, check speeds, and build the set and its report.

use std::collections::HashMap;
use std::path::Path;

use super::error::{ImportError, Stamp};
use super::options::{DuplicatePolicy, ImportOptions};
use super::report::{ImportReport, RepairKind, RepairLog, TransformReport};
use super::sink::TrajectorySink;
use super::spill::{Record, SpillOptions, Spiller};
use super::TraceFormat;
use crate::scenario::MAX_COORDINATE;
use crate::store::mcap::TrajectorySetMeta;
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySource};

/// Rows (and, after gap filling, samples) of one pedestrian at most. A
/// pedestrian's rows and samples are held in memory while its trajectory
/// is built (about 200 bytes a sample, so at most about 200 MB; measured:
/// 230 MB peak for one pedestrian of a million samples), and the
/// replay refuses longer trajectories anyway
/// ([`MAX_RESAMPLED_SAMPLES`](crate::demos::resample::MAX_RESAMPLED_SAMPLES):
/// 17 h at 16 fps); more is a wrong id column (every row one pedestrian)
/// rather than a walk.
pub const MAX_SAMPLES_PER_PEDESTRIAN: usize = crate::demos::resample::MAX_RESAMPLED_SAMPLES;

/// Distinct pedestrians in one file at most. The import holds a slot and a
/// row count per pedestrian while it reads (about 40 bytes with the id
/// map) and the report lists the ids of single-sample pedestrians, so a
/// million cost some 50 MB (measured: 140 MB peak for a file of a million
/// two-sample pedestrians, docs/robustness.md "Memory"); the shared
/// recordings have 61 to 360 pedestrians a file, the largest published
/// experiments a few thousand, and a million distinct ids is a wrong id
/// column or a file to split.
pub const MAX_PEDESTRIANS: usize = 1_000_000;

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

/// Checks and repairs the rows `grouper` collected, one pedestrian at a
/// time in order of first appearance, and hands each trajectory to `sink`
/// as soon as it is built; returns the report. Only one pedestrian's rows
/// and samples are held at once (besides the bounded sort buffer).
///
/// Errors within a pedestrian are found in its line order; across
/// pedestrians in order of first appearance, after the whole file was
/// read (so a format or range error anywhere comes first).
pub(crate) fn assemble(
    path: &Path,
    format: TraceFormat,
    parsed: Parsed,
    grouper: Grouper<'_>,
    options: &ImportOptions,
    sink: &mut dyn TrajectorySink,
) -> Result<ImportReport, ImportError> {
    let Grouper { slots, spill, rows: samples_read, .. } = grouper;
    let pedestrians_read = slots.len();
    // The id map is not needed any more: rows carry their id and slot.
    drop(slots);
    let dir = spill.dir().to_path_buf();
    let spill_error = |source| ImportError::Spill { path: path.to_path_buf(), dir: dir.clone(), source };
    let mut merged = spill.into_sorted().map_err(spill_error)?;

    let (frame_rate, frame_step) = match parsed.timing {
        Timing::Frames { rate, step } => (Some(rate), Some(step)),
        Timing::Seconds => (None, None),
    };
    sink.begin(TrajectorySetMeta {
        frame_rate,
        description: format!("{} recording {}", format.name(), path.display()),
    })?;

    let source = TrajectorySource { origin: path.display().to_string(), kind: format.name().to_string() };
    let mut log = RepairLog::default();
    let (mut pedestrians_kept, mut samples_kept) = (0, 0);
    let mut track = Track { id: 0, rows: Vec::new() };
    let mut slot = None;
    let mut finish = |track: &mut Track, log: &mut RepairLog| -> Result<(), ImportError> {
        if track.rows.len() < 2 {
            log.record(RepairKind::SingleSampleDropped, track.id, track.rows.len());
        } else {
            let samples = samples_of(path, track, parsed.timing, options, log)?;
            pedestrians_kept += 1;
            samples_kept += samples.len();
            sink.trajectory(Trajectory { id: track.id, samples, source: source.clone() })?;
        }
        track.rows.clear();
        Ok(())
    };
    while let Some(record) = merged.next_record().map_err(spill_error)? {
        if slot != Some(record.slot) {
            if slot.is_some() {
                finish(&mut track, &mut log)?;
            }
            slot = Some(record.slot);
            track.id = record.row.id;
        }
        track.push(path, record.row, options.repair.duplicates, &mut log)?;
    }
    if slot.is_some() {
        finish(&mut track, &mut log)?;
    }

    if pedestrians_kept == 0 {
        return Err(ImportError::NoTrajectories { path: path.to_path_buf(), pedestrians: pedestrians_read });
    }
    Ok(ImportReport {
        file: path.to_path_buf(),
        format,
        layout: parsed.layout,
        lines_ignored: parsed.lines_ignored,
        pedestrians_read,
        samples_read,
        pedestrians_kept,
        samples_kept,
        frame_rate,
        frame_step,
        unit_scale: parsed.unit_scale,
        transform: TransformReport::of(&options.transform, format.native_unit_scale()),
        repairs: log.finish(),
    })
}

/// Takes the rows of a file in file order: checks each position's range,
/// gives each pedestrian a slot (order of first appearance) and hands the
/// rows to the bounded [`Spiller`], which gives them back by pedestrian.
/// Holds per pedestrian only its slot and row count, and refuses files
/// beyond [`MAX_PEDESTRIANS`] pedestrians or [`MAX_SAMPLES_PER_PEDESTRIAN`]
/// rows of one pedestrian.
pub(crate) struct Grouper<'p> {
    path: &'p Path,
    /// Pedestrian id to slot.
    slots: HashMap<u64, u32>,
    /// Rows read per slot.
    counts: Vec<u32>,
    spill: Spiller,
    /// Rows pushed.
    rows: usize,
}

impl<'p> Grouper<'p> {
    /// An empty grouping for the rows of `path`, spilling as `spill` says.
    pub(crate) fn new(path: &'p Path, spill: &SpillOptions) -> Self {
        Self { path, slots: HashMap::new(), counts: Vec::new(), spill: Spiller::new(spill), rows: 0 }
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
        let slot = match self.slots.get(&row.id) {
            Some(&slot) => slot,
            None => {
                // MAX_PEDESTRIANS is below u32::MAX, so every slot fits.
                let slot = u32::try_from(self.counts.len())
                    .ok()
                    .filter(|&n| (n as usize) < MAX_PEDESTRIANS)
                    .ok_or_else(|| ImportError::TooManyPedestrians {
                        path: path.to_path_buf(),
                        line: row.line,
                        pedestrian: row.id,
                        limit: MAX_PEDESTRIANS,
                    })?;
                self.slots.insert(row.id, slot);
                self.counts.push(0);
                slot
            }
        };
        let count = &mut self.counts[slot as usize];
        *count += 1;
        if *count as usize > MAX_SAMPLES_PER_PEDESTRIAN {
            return Err(ImportError::TooManySamples {
                path: path.to_path_buf(),
                line: row.line,
                pedestrian: row.id,
                limit: MAX_SAMPLES_PER_PEDESTRIAN,
            });
        }
        self.spill.push(Record { slot, row }).map_err(|source| ImportError::Spill {
            path: path.to_path_buf(),
            dir: self.spill.dir().to_path_buf(),
            source,
        })
    }
}

impl Track {
    /// Adds the pedestrian's next row (in line order), removing an exact
    /// repeat and rejecting a conflicting repeat or a backward step.
    fn push(
        &mut self,
        path: &Path,
        row: Row,
        duplicates: DuplicatePolicy,
        log: &mut RepairLog,
    ) -> Result<(), ImportError> {
        if let Ok(first) = self.rows.binary_search_by(|r| stamp_order(r.stamp, row.stamp)) {
            let first = self.rows[first];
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
            return match duplicates {
                DuplicatePolicy::RemoveExact => {
                    log.record(RepairKind::DuplicateRemoved, row.id, 1);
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
        if let Some(last) = self.rows.last() {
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
        self.rows.push(row);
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
            // The gap's samples and `b` must fit in the pedestrian's limit;
            // `missing` is at most the gap limit, so the sum cannot overflow.
            if samples.len() + missing as usize + 1 > MAX_SAMPLES_PER_PEDESTRIAN {
                return Err(ImportError::TooManySamples {
                    path: path.to_path_buf(),
                    line: b.line,
                    pedestrian: track.id,
                    limit: MAX_SAMPLES_PER_PEDESTRIAN,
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
