//! What an import read, kept and repaired.

use std::collections::BTreeSet;
use std::path::PathBuf;

use serde::Serialize;

use super::TraceFormat;
use crate::trajectory::DatasetTransform;

/// Kind of repair or drop the importer made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RepairKind {
    /// An exact repeat of a (pedestrian, frame) row was removed.
    DuplicateRemoved,
    /// Missing frames inside a pedestrian's track were filled linearly.
    GapInterpolated,
    /// A pedestrian with a single sample was dropped: one sample has no
    /// direction or speed, so it cannot serve as a demonstration.
    SingleSampleDropped,
}

impl RepairKind {
    /// A sentence saying why this repair is made.
    pub fn reason(self) -> &'static str {
        match self {
            RepairKind::DuplicateRemoved => "exact repeat of a pedestrian's frame; the first occurrence is kept",
            RepairKind::GapInterpolated => "missing frames within the gap limit, filled by linear interpolation",
            RepairKind::SingleSampleDropped => "pedestrian with one sample has no direction or speed to imitate",
        }
    }
}

/// One kind of repair, counted over the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Repair {
    /// What was done.
    pub kind: RepairKind,
    /// Why it was done.
    pub reason: &'static str,
    /// How often: rows removed, gaps filled or pedestrians dropped.
    pub count: usize,
    /// Samples removed (duplicates, dropped pedestrians) or inserted (gaps).
    pub samples: usize,
    /// The pedestrians affected, ascending.
    pub pedestrians: Vec<u64>,
}

/// What [`import_file`](super::import_file) read and did.
///
/// The counts add up: `samples_kept = samples_read - removed + inserted`,
/// where removed and inserted are the `samples` of the repairs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    /// The file read.
    pub file: PathBuf,
    /// Its format.
    pub format: TraceFormat,
    /// The column layout found, e.g. "ID FRAME X Y Z".
    pub layout: String,
    /// Comment and blank lines skipped.
    pub lines_ignored: usize,
    /// Distinct pedestrian ids in the file.
    pub pedestrians_read: usize,
    /// Data rows in the file.
    pub samples_read: usize,
    /// Trajectories in the imported set.
    pub pedestrians_kept: usize,
    /// Samples in the imported set.
    pub samples_kept: usize,
    /// Recorded frames per second, for frame-based input.
    pub frame_rate: Option<f64>,
    /// Frame numbers per recorded frame, for frame-based input.
    pub frame_step: Option<i64>,
    /// Metres per file unit that were applied.
    pub unit_scale: f64,
    /// The whole coordinate transform applied, step by step.
    pub transform: TransformReport,
    /// Every repair and drop, one entry per kind that occurred.
    pub repairs: Vec<Repair>,
}

impl ImportReport {
    /// The entry for `kind`, if that repair occurred.
    pub fn repair(&self, kind: RepairKind) -> Option<&Repair> {
        self.repairs.iter().find(|r| r.kind == kind)
    }

    /// How often `kind` occurred (0 when it did not).
    pub fn count(&self, kind: RepairKind) -> usize {
        self.repair(kind).map_or(0, |r| r.count)
    }
}

/// Collects repairs while a file is assembled.
#[derive(Debug, Default)]
pub(crate) struct RepairLog {
    entries: Vec<(Repair, BTreeSet<u64>)>,
}

impl RepairLog {
    /// Counts one occurrence of `kind` for `pedestrian`, touching `samples`.
    pub(crate) fn record(&mut self, kind: RepairKind, pedestrian: u64, samples: usize) {
        let index = match self.entries.iter().position(|(r, _)| r.kind == kind) {
            Some(i) => i,
            None => {
                let repair = Repair { kind, reason: kind.reason(), count: 0, samples: 0, pedestrians: Vec::new() };
                self.entries.push((repair, BTreeSet::new()));
                self.entries.len() - 1
            }
        };
        let (entry, pedestrians) = &mut self.entries[index];
        entry.count += 1;
        entry.samples += samples;
        // A set, not a sorted vector: inserting a million ids in file
        // order into a vector moved its tail each time (quadratic).
        pedestrians.insert(pedestrian);
    }

    /// The entries, ordered by kind, each with its pedestrians ascending.
    pub(crate) fn finish(self) -> Vec<Repair> {
        let mut entries: Vec<Repair> = self
            .entries
            .into_iter()
            .map(|(mut r, pedestrians)| {
                r.pedestrians = pedestrians.into_iter().collect();
                r
            })
            .collect();
        entries.sort_by_key(|r| r.kind);
        entries
    }
}

/// The coordinate transform an import applied to every position (and, but
/// for the offset, to every velocity), in the order of
/// [`DatasetTransform`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransformReport {
    /// Metres per file unit.
    pub unit_scale: f64,
    /// x and y exchanged.
    pub swap_xy: bool,
    /// x mirrored.
    pub flip_x: bool,
    /// y mirrored.
    pub flip_y: bool,
    /// Translation added last, metres.
    pub offset: [f64; 2],
    /// The steps in words, in the order applied; empty for the identity.
    pub steps: Vec<String>,
}

impl TransformReport {
    /// The report of `transform` for a format whose native unit is
    /// `native_unit` metres.
    pub fn of(transform: &DatasetTransform, native_unit: f64) -> Self {
        let unit_scale = transform.scale_for(native_unit);
        let mut steps = Vec::new();
        if unit_scale != 1.0 {
            steps.push(format!("scale by {unit_scale} m per file unit"));
        }
        if transform.swap_xy {
            steps.push("swap x and y".to_string());
        }
        if transform.flip_x {
            steps.push("mirror x (x -> -x)".to_string());
        }
        if transform.flip_y {
            steps.push("mirror y (y -> -y)".to_string());
        }
        if transform.offset != [0.0, 0.0] {
            steps.push(format!("add offset ({}, {}) m", transform.offset[0], transform.offset[1]));
        }
        Self {
            unit_scale,
            swap_xy: transform.swap_xy,
            flip_x: transform.flip_x,
            flip_y: transform.flip_y,
            offset: transform.offset,
            steps,
        }
    }

    /// True when no step changed a coordinate.
    pub fn is_identity(&self) -> bool {
        self.steps.is_empty()
    }
}
