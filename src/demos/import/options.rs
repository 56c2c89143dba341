//! Options of the importers: frame rate, transform, CSV columns, repairs.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::TraceFormat;
use crate::trajectory::transform::{DatasetTransform, TransformError};

/// Frames interpolated at most in one gap by default: half a second of a
/// 16 fps PeTrack recording, short enough that a straight line is a fair
/// guess of where the person walked.
pub const DEFAULT_MAX_GAP_FRAMES: u32 = 8;
/// Largest `max_gap_frames` accepted: 1,000 frames are a minute at 16 fps;
/// interpolating longer gaps invents walking nobody recorded, and a limit
/// of 4e9 frames let one gap allocate without bound.
pub const MAX_GAP_FRAMES_LIMIT: u32 = 1_000;

/// Speed above which consecutive samples are taken as a unit error rather
/// than a walker, metres per second (sprinters reach about 10 m/s).
pub const MAX_PLAUSIBLE_SPEED: f64 = 10.0;

/// How the importers read a file. All fields have defaults, so a file
/// (TOML, JSON) needs only the ones it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImportOptions {
    /// Recorded frames per second, i.e. per frame step, for frame-based
    /// input. Absent: the format's default (16 for Juelich, 2.5 for ETH;
    /// CSV files with a frame column need it set).
    pub frame_rate: Option<f64>,
    /// Difference between consecutive frame numbers of one recorded frame.
    /// Absent: 1 for Juelich and CSV; for ETH the most common difference
    /// between consecutive distinct frame numbers in the file (ETH/UCY
    /// number video frames but annotate every 6th or 10th).
    pub frame_step: Option<u32>,
    /// Unit scale, axis swaps and flips and offset into the scenario frame.
    pub transform: DatasetTransform,
    /// Column names and delimiter of CSV files.
    pub csv: CsvOptions,
    /// What the importer may repair, and how far.
    pub repair: RepairPolicy,
    /// Largest plausible speed between consecutive samples, m/s.
    pub max_speed: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            frame_rate: None,
            frame_step: None,
            transform: DatasetTransform::default(),
            csv: CsvOptions::default(),
            repair: RepairPolicy::default(),
            max_speed: MAX_PLAUSIBLE_SPEED,
        }
    }
}

impl ImportOptions {
    /// Sets the frame rate (recorded frames per second).
    pub fn with_frame_rate(mut self, frame_rate: f64) -> Self {
        self.frame_rate = Some(frame_rate);
        self
    }

    /// Sets the frame step (difference of frame numbers per recorded frame).
    pub fn with_frame_step(mut self, frame_step: u32) -> Self {
        self.frame_step = Some(frame_step);
        self
    }

    /// Sets the transform into the scenario frame.
    pub fn with_transform(mut self, transform: DatasetTransform) -> Self {
        self.transform = transform;
        self
    }

    /// Sets the unit scale (metres per file unit) of the transform.
    pub fn with_unit_scale(mut self, unit_scale: f64) -> Self {
        self.transform.unit_scale = Some(unit_scale);
        self
    }

    /// Sets the CSV column names and delimiter.
    pub fn with_csv(mut self, csv: CsvOptions) -> Self {
        self.csv = csv;
        self
    }

    /// Sets the repair policy.
    pub fn with_repair(mut self, repair: RepairPolicy) -> Self {
        self.repair = repair;
        self
    }

    /// Sets the speed limit between consecutive samples, m/s.
    pub fn with_max_speed(mut self, max_speed: f64) -> Self {
        self.max_speed = max_speed;
        self
    }

    /// The frame rate in use for `format`, if the format has frames.
    pub fn frame_rate_for(&self, format: TraceFormat) -> Option<f64> {
        self.frame_rate.or(format.default_frame_rate())
    }

    /// Checks the options that do not depend on the file's content.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.transform.validate()?;
        if let Some(rate) = self.frame_rate {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(OptionsError::FrameRate(rate));
            }
        }
        if self.frame_step == Some(0) {
            return Err(OptionsError::FrameStep);
        }
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err(OptionsError::MaxSpeed(self.max_speed));
        }
        if self.repair.max_gap_frames > MAX_GAP_FRAMES_LIMIT {
            return Err(OptionsError::MaxGapFrames(self.repair.max_gap_frames));
        }
        self.csv.delimiter_byte()?;
        Ok(())
    }
}

/// Column names and delimiter of CSV input. Names match case-insensitively
/// after trimming; the file needs `id`, `x`, `y` and `time` or `frame`
/// (`time` wins when both are present, since it needs no frame rate).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CsvOptions {
    /// Field delimiter, one ASCII character.
    pub delimiter: char,
    /// Pedestrian id column.
    pub id: String,
    /// Time column, seconds.
    pub time: String,
    /// Frame column (used when there is no time column).
    pub frame: String,
    /// x position column.
    pub x: String,
    /// y position column.
    pub y: String,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            delimiter: ',',
            id: "id".into(),
            time: "time".into(),
            frame: "frame".into(),
            x: "x".into(),
            y: "y".into(),
        }
    }
}

impl CsvOptions {
    /// The delimiter as the byte the CSV reader wants.
    pub fn delimiter_byte(&self) -> Result<u8, OptionsError> {
        u8::try_from(self.delimiter).ok().filter(u8::is_ascii).ok_or(OptionsError::Delimiter(self.delimiter))
    }
}

/// What happens to a repeated (pedestrian, frame) with identical values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DuplicatePolicy {
    /// Keep the first occurrence and count the removal.
    #[default]
    RemoveExact,
    /// Treat any repeat as an error.
    Error,
}

/// What the importer repairs. Repeats with different values and gaps above
/// the limit are always errors; every repair is counted in the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RepairPolicy {
    /// Exact repeats of a sample.
    pub duplicates: DuplicatePolicy,
    /// Missing frames per gap that are filled by linear interpolation;
    /// 0 makes every gap an error. Counted in recorded frames (frame steps).
    pub max_gap_frames: u32,
}

impl Default for RepairPolicy {
    fn default() -> Self {
        Self { duplicates: DuplicatePolicy::default(), max_gap_frames: DEFAULT_MAX_GAP_FRAMES }
    }
}

/// Why [`ImportOptions`] cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptionsError {
    /// The transform is invalid.
    #[error(transparent)]
    Transform(#[from] TransformError),
    /// Frame rate not finite and positive.
    #[error("frame_rate must be finite and positive, got {0}")]
    FrameRate(f64),
    /// Frame step of zero.
    #[error("frame_step must be at least 1")]
    FrameStep,
    /// `max_gap_frames` above [`MAX_GAP_FRAMES_LIMIT`].
    #[error("max_gap_frames (--max-gap-frames) must be at most {MAX_GAP_FRAMES_LIMIT} frames, got {0}")]
    MaxGapFrames(u32),
    /// Speed limit not finite and positive.
    #[error("max_speed must be finite and positive, got {0}")]
    MaxSpeed(f64),
    /// Delimiter is not a single ASCII character.
    #[error("csv delimiter must be one ASCII character, got {0:?}")]
    Delimiter(char),
    /// An option was given that means nothing for the file's format.
    #[error("{option} does not apply to {format} files")]
    NotForFormat {
        /// The option(s), as named in the options file.
        option: &'static str,
        /// The format's name.
        format: &'static str,
    },
    /// A CSV file numbers frames but no frame rate was given.
    #[error("the file has a frame column ({column:?}) but no time column; set frame_rate")]
    FrameRateRequired {
        /// The frame column found.
        column: String,
    },
}
