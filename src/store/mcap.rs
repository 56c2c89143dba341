//! MCAP trajectory files: a [`TrajectorySet`] written as JSON messages that
//! pedirl reads back bit-exactly and that Foxglove can play.
//!
//! Layout (see `docs/formats.md` for the full description):
//!
//! * [`TRAJECTORY_INFO_TOPIC`] (`pedirl.TrajectoryInfo`): one message per
//!   trajectory, before its samples, carrying its id, provenance and sample
//!   count.
//! * [`TRAJECTORY_TOPIC`] (`pedirl.TrajectorySample`): one message per sample.
//! * [`AGENT_TOPIC`] (`foxglove.PoseInFrame`): the same samples as poses, for
//!   Foxglove's 3D panel. Ignored when reading.
//! * [`SCENE_TOPIC`] (`foxglove.SceneUpdate`): walls and goal, once at the
//!   start, when a [`Scene`] is given. Ignored when reading.
//! * Metadata record [`METADATA_NAME`]: format version, frame rate,
//!   description and trajectory count.
//!
//! Trajectories are laid one after another on the file's time line, with a
//! gap of [`EPISODE_GAP_NS`] between them, so a viewer plays them in
//! sequence; each sample's own `time` field stays relative to its trajectory.
//!
//! Writing is atomic: data goes to a temporary file in the destination's
//! directory, which is renamed into place only by [`TrajectoryWriter::finish`].

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use ::mcap::records::{self, op, MessageHeader};
use ::mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::{Deserialize, Serialize};
use tempfile::NamedTempFile;
use thiserror::Error;

use crate::geometry::{Disc, Wall};
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};

/// Topic of the per-sample messages (`pedirl.TrajectorySample`).
pub const TRAJECTORY_TOPIC: &str = "/pedirl/trajectory";
/// Topic of the per-trajectory header messages (`pedirl.TrajectoryInfo`).
pub const TRAJECTORY_INFO_TOPIC: &str = "/pedirl/trajectory_info";
/// Topic of the agent poses for Foxglove (`foxglove.PoseInFrame`).
pub const AGENT_TOPIC: &str = "/pedirl/agent";
/// Topic of the static scene for Foxglove (`foxglove.SceneUpdate`).
pub const SCENE_TOPIC: &str = "/pedirl/scene";

/// Schema name of the messages on [`TRAJECTORY_TOPIC`].
pub const SAMPLE_SCHEMA_NAME: &str = "pedirl.TrajectorySample";
/// Schema name of the messages on [`TRAJECTORY_INFO_TOPIC`].
pub const INFO_SCHEMA_NAME: &str = "pedirl.TrajectoryInfo";
const POSE_SCHEMA_NAME: &str = "foxglove.PoseInFrame";
const SCENE_SCHEMA_NAME: &str = "foxglove.SceneUpdate";

/// Schema encoding of every schema in the file (MCAP well-known name).
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of every channel in the file (MCAP well-known name).
pub const MESSAGE_ENCODING: &str = "json";

const SAMPLE_SCHEMA: &str = include_str!("schemas/TrajectorySample.json");
const INFO_SCHEMA: &str = include_str!("schemas/TrajectoryInfo.json");
const POSE_SCHEMA: &str = include_str!("schemas/PoseInFrame.json");
const SCENE_SCHEMA: &str = include_str!("schemas/SceneUpdate.json");

/// Name of the MCAP metadata record describing the set.
pub const METADATA_NAME: &str = "pedirl.trajectory_set";
/// The only layout version this build writes and reads.
pub const FORMAT_VERSION: &str = "1";

/// Keys of the [`METADATA_NAME`] record.
mod meta_key {
    pub const FORMAT_VERSION: &str = "format_version";
    pub const FRAME_RATE: &str = "frame_rate";
    pub const DESCRIPTION: &str = "description";
    pub const TRAJECTORY_COUNT: &str = "trajectory_count";
}

const NS_PER_S: u64 = 1_000_000_000;
/// Gap on the time line between the end of one trajectory and the start of
/// the next, so a viewer shows a visible pause between episodes.
pub const EPISODE_GAP_NS: u64 = NS_PER_S;

/// Frame all Foxglove messages are expressed in.
const WORLD_FRAME: &str = "world";
/// Walls are 2D; Foxglove needs a height to draw them as boxes.
const WALL_HEIGHT_M: f64 = 1.0;
/// The goal is a flat disc; drawn as a thin cylinder on the floor.
const GOAL_HEIGHT_M: f64 = 0.02;
const WALL_COLOR: Color = Color {
    r: 0.55,
    g: 0.55,
    b: 0.6,
    a: 1.0,
};
const GOAL_COLOR: Color = Color {
    r: 0.2,
    g: 0.8,
    b: 0.3,
    a: 0.5,
};
const SCENE_ENTITY_ID: &str = "scene";

/// Upper bound on samples preallocated from a file's announced sample count,
/// so a damaged count cannot make the reader reserve absurd amounts of memory.
const PREALLOC_SAMPLES_LIMIT: usize = 1 << 16;

/// Errors from writing or reading MCAP trajectory files. Every variant names
/// the file concerned.
#[derive(Debug, Error)]
pub enum McapError {
    /// The file (or its temporary sibling) could not be created, read,
    /// written or renamed.
    #[error("{}: {action}: {source}", .path.display())]
    Io {
        /// File concerned.
        path: PathBuf,
        /// What was being attempted, e.g. "cannot open file".
        action: &'static str,
        /// Underlying error.
        #[source]
        source: io::Error,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{}: not an MCAP file (wrong magic bytes)", .path.display())]
    NotMcap {
        /// File concerned.
        path: PathBuf,
    },
    /// The MCAP structure is damaged: truncated, bad CRC, bad record.
    #[error("{}: truncated or corrupt MCAP file: {source}", .path.display())]
    Corrupt {
        /// File concerned.
        path: PathBuf,
        /// The mcap crate's diagnosis.
        #[source]
        source: ::mcap::McapError,
    },
    /// The mcap crate failed while writing.
    #[error("{}: writing MCAP data failed: {source}", .path.display())]
    Write {
        /// File concerned.
        path: PathBuf,
        /// The mcap crate's error.
        #[source]
        source: ::mcap::McapError,
    },
    /// A message could not be encoded as JSON.
    #[error("{}: cannot encode a message for {topic} as JSON: {source}", .path.display())]
    Encode {
        /// File concerned.
        path: PathBuf,
        /// Topic of the message.
        topic: &'static str,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// The data handed to the writer cannot be stored (e.g. a NaN, which
    /// JSON cannot represent). Nothing of the offending trajectory is written.
    #[error("{}: cannot write {what}: {reason}", .path.display())]
    InvalidInput {
        /// File concerned.
        path: PathBuf,
        /// Which value, e.g. "trajectory 3 sample 7 field `vx`".
        what: String,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A pedirl topic uses a schema or encoding this reader does not know.
    #[error(
        "{}: topic {topic} uses schema `{schema_name}` ({encodings}); expected `{expected}` \
         (schema encoding `{schema_encoding_expected}`, message encoding \
         `{message_encoding_expected}`)",
        .path.display(),
        schema_encoding_expected = SCHEMA_ENCODING,
        message_encoding_expected = MESSAGE_ENCODING
    )]
    UnsupportedSchema {
        /// File concerned.
        path: PathBuf,
        /// Topic of the channel.
        topic: String,
        /// Schema name found (empty when the channel has no schema).
        schema_name: String,
        /// Schema and message encodings found, as text.
        encodings: String,
        /// Schema name the reader expects on this topic.
        expected: &'static str,
    },
    /// A message on a pedirl topic does not parse against its schema.
    #[error(
        "{}: message {index} (sequence {sequence}) on {topic} does not match schema \
         {schema}: {source}",
        .path.display()
    )]
    BadMessage {
        /// File concerned.
        path: PathBuf,
        /// Topic of the message.
        topic: &'static str,
        /// Schema it was parsed against.
        schema: &'static str,
        /// Zero-based position of the message among those on its topic.
        index: u64,
        /// The message's MCAP sequence number.
        sequence: u32,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },
    /// Messages parse but do not fit together (a sample outside its
    /// trajectory, or steps out of order).
    #[error("{}: message {index} on {topic}: {reason}", .path.display())]
    Inconsistent {
        /// File concerned.
        path: PathBuf,
        /// Topic of the message.
        topic: &'static str,
        /// Zero-based position of the message among those on its topic.
        index: u64,
        /// What is wrong.
        reason: String,
    },
    /// A trajectory has fewer (or more) samples than its info message says.
    #[error(
        "{}: trajectory {trajectory_id} announces {expected} samples but the file holds {found}",
        .path.display()
    )]
    SampleCountMismatch {
        /// File concerned.
        path: PathBuf,
        /// Id of the trajectory.
        trajectory_id: u64,
        /// Count from the `pedirl.TrajectoryInfo` message.
        expected: u64,
        /// Samples actually found.
        found: u64,
    },
    /// The file holds fewer (or more) trajectories than its metadata says.
    #[error(
        "{}: metadata announces {expected} trajectories but the file holds {found}",
        .path.display()
    )]
    TrajectoryCountMismatch {
        /// File concerned.
        path: PathBuf,
        /// Count from the metadata record.
        expected: u64,
        /// Trajectories actually found.
        found: u64,
    },
    /// No [`METADATA_NAME`] record: an MCAP file, but not a pedirl one.
    #[error(
        "{}: no `{name}` metadata record; not a pedirl trajectory file",
        .path.display(),
        name = METADATA_NAME
    )]
    MissingMetadata {
        /// File concerned.
        path: PathBuf,
    },
    /// The [`METADATA_NAME`] record is missing a field or has a bad value.
    #[error(
        "{}: metadata `{name}` field `{field}`: {reason}",
        .path.display(),
        name = METADATA_NAME
    )]
    BadMetadata {
        /// File concerned.
        path: PathBuf,
        /// Key of the offending field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The file was written in a layout version this build cannot read.
    #[error(
        "{}: unsupported format_version `{found}` (this build reads version {supported})",
        .path.display(),
        supported = FORMAT_VERSION
    )]
    UnsupportedVersion {
        /// File concerned.
        path: PathBuf,
        /// Version found in the metadata.
        found: String,
    },
}

/// Static scene geometry, drawn under the trajectories in Foxglove.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene<'a> {
    /// Walls, drawn as boxes.
    pub walls: &'a [Wall],
    /// Goal region, drawn as a flat cylinder.
    pub goal: Option<Disc>,
    /// Radius of the walking agent, metres (recorded as entity metadata).
    pub agent_radius: f64,
}

/// Set-level fields of a [`TrajectorySet`], for the streaming writer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrajectorySetMeta {
    /// Sampling rate in Hz, when the set has a fixed one.
    pub frame_rate: Option<f64>,
    /// Free-form description.
    pub description: String,
}

impl TrajectorySetMeta {
    /// The set-level fields of `set`.
    pub fn of(set: &TrajectorySet) -> Self {
        Self {
            frame_rate: set.frame_rate,
            description: set.description.clone(),
        }
    }
}

/// Writes `set` (and optionally the scene) to `path` as an MCAP file.
///
/// Atomic: on any error no file is left at `path` (an existing file there is
/// kept), and on success an existing file is replaced.
pub fn write_trajectories(
    path: &Path,
    set: &TrajectorySet,
    scene: Option<&Scene>,
) -> Result<(), McapError> {
    let mut writer = TrajectoryWriter::create(path, TrajectorySetMeta::of(set), scene)?;
    for trajectory in &set.trajectories {
        writer.write_trajectory(trajectory)?;
    }
    writer.finish()
}

/// Streaming writer: trajectories are written one at a time, so long rollouts
/// need not be held in memory.
///
/// The data goes to a temporary file next to the destination; [`finish`]
/// renames it into place. Dropping the writer without calling [`finish`]
/// deletes the temporary file and leaves nothing behind.
///
/// [`finish`]: TrajectoryWriter::finish
pub struct TrajectoryWriter {
    path: PathBuf,
    mcap: ::mcap::Writer<BufWriter<NamedTempFile>>,
    meta: TrajectorySetMeta,
    info: Channel,
    sample: Channel,
    agent: Channel,
    /// Log time at which the next trajectory starts, ns.
    next_start_ns: u64,
    trajectory_count: u64,
    /// Scratch buffers reused across messages.
    log_times: Vec<u64>,
    json: Vec<u8>,
}

/// A channel and the sequence number of its next message.
#[derive(Debug, Clone, Copy)]
struct Channel {
    id: u16,
    topic: &'static str,
    sequence: u32,
}

impl TrajectoryWriter {
    /// Starts writing to a temporary file next to `path`. Writes the scene
    /// (if given) at the start of the time line.
    pub fn create(
        path: &Path,
        meta: TrajectorySetMeta,
        scene: Option<&Scene>,
    ) -> Result<Self, McapError> {
        // Validate everything up front so a rejected call creates no file.
        if let Some(rate) = meta.frame_rate {
            check_finite(path, rate, || "the frame rate".to_string())?;
        }
        if let Some(scene) = scene {
            validate_scene(path, scene)?;
        }
        let temp = create_temp_sibling(path)?;

        let options = ::mcap::WriteOptions::new()
            .library(format!(
                "pedirl/{} ({})",
                env!("CARGO_PKG_VERSION"),
                ::mcap::LIBRARY_IDENTIFIER
            ))
            // Chunks are small (1 MiB); extra zstd threads buy nothing here
            // and compete with the simulator for cores.
            .compression_threads(0);
        let mut mcap = options
            .create(BufWriter::new(temp))
            .map_err(|source| write_error(path, source))?;

        let mut add =
            |topic: &'static str, name: &str, schema: &str| -> Result<Channel, McapError> {
                let schema_id = mcap
                    .add_schema(name, SCHEMA_ENCODING, schema.as_bytes())
                    .map_err(|source| write_error(path, source))?;
                let id = mcap
                    .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
                    .map_err(|source| write_error(path, source))?;
                Ok(Channel {
                    id,
                    topic,
                    sequence: 0,
                })
            };
        let info = add(TRAJECTORY_INFO_TOPIC, INFO_SCHEMA_NAME, INFO_SCHEMA)?;
        let sample = add(TRAJECTORY_TOPIC, SAMPLE_SCHEMA_NAME, SAMPLE_SCHEMA)?;
        let agent = add(AGENT_TOPIC, POSE_SCHEMA_NAME, POSE_SCHEMA)?;
        let scene_channel = match scene {
            Some(_) => Some(add(SCENE_TOPIC, SCENE_SCHEMA_NAME, SCENE_SCHEMA)?),
            None => None,
        };

        let mut writer = Self {
            path: path.to_path_buf(),
            mcap,
            meta,
            info,
            sample,
            agent,
            next_start_ns: 0,
            trajectory_count: 0,
            log_times: Vec::new(),
            json: Vec::new(),
        };
        if let (Some(scene), Some(mut channel)) = (scene, scene_channel) {
            let update = scene_update(scene);
            writer.write_json(&mut channel, 0, &update)?;
        }
        Ok(writer)
    }

    /// Appends one trajectory: its info message, then one sample message and
    /// one pose per sample.
    ///
    /// The trajectory is checked before anything is written, so on
    /// [`McapError::InvalidInput`] the writer is unchanged and may go on.
    pub fn write_trajectory(&mut self, trajectory: &Trajectory) -> Result<(), McapError> {
        let next_start_ns = self.plan_log_times(trajectory)?;
        let start_ns = self.next_start_ns;

        let info = InfoMsg {
            trajectory_id: trajectory.id,
            origin: Cow::Borrowed(&trajectory.source.origin),
            kind: Cow::Borrowed(&trajectory.source.kind),
            sample_count: trajectory.samples.len() as u64,
        };
        let mut info_channel = self.info;
        self.write_json(&mut info_channel, start_ns, &info)?;
        self.info = info_channel;

        // Channels are copied out and back because `write_json` borrows
        // `self`; after a failed write the mcap writer refuses further
        // writes, so nothing is lost by not restoring them on error.
        let (mut sample_channel, mut agent_channel) = (self.sample, self.agent);
        let log_times = std::mem::take(&mut self.log_times);
        for (step, (sample, &log_time)) in trajectory.samples.iter().zip(&log_times).enumerate() {
            let msg = SampleMsg::new(trajectory.id, step as u64, sample);
            self.write_json(&mut sample_channel, log_time, &msg)?;
            self.write_json(
                &mut agent_channel,
                log_time,
                &pose_in_frame(sample, log_time),
            )?;
        }
        self.log_times = log_times;
        self.sample = sample_channel;
        self.agent = agent_channel;

        self.next_start_ns = next_start_ns;
        self.trajectory_count += 1;
        Ok(())
    }

    /// Writes the metadata record and the summary, then renames the
    /// temporary file to the destination path.
    pub fn finish(mut self) -> Result<(), McapError> {
        let path = self.path.clone();
        let mut metadata = BTreeMap::new();
        metadata.insert(
            meta_key::FORMAT_VERSION.to_string(),
            FORMAT_VERSION.to_string(),
        );
        if let Some(rate) = self.meta.frame_rate {
            // Display prints the shortest text that parses back to the same f64.
            metadata.insert(meta_key::FRAME_RATE.to_string(), rate.to_string());
        }
        metadata.insert(
            meta_key::DESCRIPTION.to_string(),
            std::mem::take(&mut self.meta.description),
        );
        metadata.insert(
            meta_key::TRAJECTORY_COUNT.to_string(),
            self.trajectory_count.to_string(),
        );
        self.mcap
            .write_metadata(&records::Metadata {
                name: METADATA_NAME.to_string(),
                metadata,
            })
            .map_err(|source| write_error(&path, source))?;
        self.mcap
            .finish()
            .map_err(|source| write_error(&path, source))?;

        let temp = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| io_error(&path, "cannot flush the temporary file", e.into_error()))?;
        // Make the data durable before the rename makes it visible.
        temp.as_file()
            .sync_all()
            .map_err(|e| io_error(&path, "cannot sync the temporary file", e))?;
        temp.persist(&path)
            .map_err(|e| io_error(&path, "cannot move the temporary file into place", e.error))?;
        Ok(())
    }

    /// Checks every sample of `trajectory` and fills `self.log_times`.
    /// Returns where the following trajectory starts on the time line.
    fn plan_log_times(&mut self, trajectory: &Trajectory) -> Result<u64, McapError> {
        let path = &self.path;
        let id = trajectory.id;
        for (step, sample) in trajectory.samples.iter().enumerate() {
            for (field, value) in sample_floats(sample) {
                check_finite(path, value, || {
                    format!("trajectory {id} sample {step} field `{field}`")
                })?;
            }
        }

        // Offsets from the earliest sample, so the trajectory starts exactly
        // at `next_start_ns` whatever its own clock says.
        let t0 = trajectory
            .samples
            .iter()
            .map(|s| s.time)
            .fold(f64::INFINITY, f64::min);
        let start_ns = self.next_start_ns;
        let mut end_ns = start_ns;
        self.log_times.clear();
        for (step, sample) in trajectory.samples.iter().enumerate() {
            let offset_s = sample.time - t0;
            let offset_ns = (offset_s * NS_PER_S as f64).round();
            // `as u64` would saturate silently; reject instead.
            let log_time = (offset_ns.is_finite() && offset_ns < u64::MAX as f64)
                .then(|| start_ns.checked_add(offset_ns as u64))
                .flatten()
                .ok_or_else(|| McapError::InvalidInput {
                    path: path.clone(),
                    what: format!("trajectory {id} sample {step}"),
                    reason: "its time does not fit on the file's nanosecond time line",
                })?;
            end_ns = end_ns.max(log_time);
            self.log_times.push(log_time);
        }
        end_ns
            .checked_add(EPISODE_GAP_NS)
            .ok_or_else(|| McapError::InvalidInput {
                path: path.clone(),
                what: format!("trajectory {id}"),
                reason: "the file's nanosecond time line is full",
            })
    }

    /// Serialises `msg` as JSON and writes it on `channel` at `log_time`.
    fn write_json<T: Serialize>(
        &mut self,
        channel: &mut Channel,
        log_time: u64,
        msg: &T,
    ) -> Result<(), McapError> {
        self.json.clear();
        serde_json::to_writer(&mut self.json, msg).map_err(|source| McapError::Encode {
            path: self.path.clone(),
            topic: channel.topic,
            source,
        })?;
        let header = MessageHeader {
            channel_id: channel.id,
            sequence: channel.sequence,
            log_time,
            publish_time: log_time,
        };
        self.mcap
            .write_to_known_channel(&header, &self.json)
            .map_err(|source| write_error(&self.path, source))?;
        channel.sequence = channel.sequence.wrapping_add(1);
        Ok(())
    }
}

/// Creates the temporary file in the destination's directory, so the final
/// rename stays on one file system and is atomic.
fn create_temp_sibling(path: &Path) -> Result<NamedTempFile, McapError> {
    let file_name = path.file_name().ok_or_else(|| McapError::InvalidInput {
        path: path.to_path_buf(),
        what: "the output path".to_string(),
        reason: "it has no file name",
    })?;
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(file_name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // Temporary files default to mode 0600; the output should get the usual
    // permissions (0666 less the umask) like any other created file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    builder
        .tempfile_in(dir)
        .map_err(|e| io_error(path, "cannot create a temporary file next to it", e))
}

fn io_error(path: &Path, action: &'static str, source: io::Error) -> McapError {
    McapError::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

fn write_error(path: &Path, source: ::mcap::McapError) -> McapError {
    McapError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// JSON has no NaN or infinity (serde_json would write `null`), so such
/// values cannot be stored.
fn check_finite(path: &Path, value: f64, what: impl FnOnce() -> String) -> Result<(), McapError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(McapError::InvalidInput {
            path: path.to_path_buf(),
            what: what(),
            reason: "it is not a finite number",
        })
    }
}

/// Every floating-point field of a sample, by its JSON name.
fn sample_floats(s: &TrajectorySample) -> impl Iterator<Item = (&'static str, f64)> {
    let [x, y] = s.position;
    let velocity = s
        .velocity
        .map(|[vx, vy]| [("vx", vx), ("vy", vy)])
        .into_iter()
        .flatten();
    [("time", s.time), ("x", x), ("y", y)]
        .into_iter()
        .chain(velocity)
        .chain(s.heading.map(|h| ("heading", h)))
        .chain(s.reward.map(|r| ("reward", r)))
}

fn validate_scene(path: &Path, scene: &Scene) -> Result<(), McapError> {
    for (i, wall) in scene.walls.iter().enumerate() {
        for value in [wall.a[0], wall.a[1], wall.b[0], wall.b[1], wall.thickness] {
            check_finite(path, value, || format!("scene wall {i}"))?;
        }
    }
    if let Some(goal) = scene.goal {
        for value in [goal.center[0], goal.center[1], goal.radius] {
            check_finite(path, value, || "the scene goal".to_string())?;
        }
    }
    check_finite(path, scene.agent_radius, || {
        "the scene agent radius".to_string()
    })
}

// ---------------------------------------------------------------------------
// pedirl messages

/// Wire form of `pedirl.TrajectoryInfo`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InfoMsg<'a> {
    trajectory_id: u64,
    origin: Cow<'a, str>,
    kind: Cow<'a, str>,
    sample_count: u64,
}

/// Wire form of `pedirl.TrajectorySample`: flat, with optional fields left
/// out when absent.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SampleMsg {
    trajectory_id: u64,
    step: u64,
    time: f64,
    x: f64,
    y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vx: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vy: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    heading: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    action: Option<u8>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reward: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wall_contacts: Option<u32>,
}

impl SampleMsg {
    fn new(trajectory_id: u64, step: u64, s: &TrajectorySample) -> Self {
        Self {
            trajectory_id,
            step,
            time: s.time,
            x: s.position[0],
            y: s.position[1],
            vx: s.velocity.map(|v| v[0]),
            vy: s.velocity.map(|v| v[1]),
            heading: s.heading,
            action: s.action,
            reward: s.reward,
            wall_contacts: s.wall_contacts,
        }
    }

    fn into_sample(self) -> Result<TrajectorySample, serde_json::Error> {
        let velocity = match (self.vx, self.vy) {
            (Some(vx), Some(vy)) => Some([vx, vy]),
            (None, None) => None,
            // The schema's dependentRequired: vx and vy come together.
            _ => {
                return Err(serde::de::Error::custom(
                    "`vx` and `vy` must be both present or both absent",
                ))
            }
        };
        Ok(TrajectorySample {
            time: self.time,
            position: [self.x, self.y],
            velocity,
            heading: self.heading,
            action: self.action,
            reward: self.reward,
            wall_contacts: self.wall_contacts,
        })
    }
}

// ---------------------------------------------------------------------------
// Foxglove messages (write-only)

#[derive(Debug, Clone, Copy, Serialize)]
struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / NS_PER_S,
            // The remainder is below 10^9 and so fits in u32.
            nsec: (ns % NS_PER_S) as u32,
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Duration {
    sec: i64,
    nsec: u32,
}

/// Foxglove's "forever" lifetime.
const FOREVER: Duration = Duration { sec: 0, nsec: 0 };

#[derive(Debug, Clone, Copy, Serialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl Quaternion {
    const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// Rotation by `yaw` radians about +z.
    fn from_yaw(yaw: f64) -> Self {
        let half = yaw / 2.0;
        Self {
            x: 0.0,
            y: 0.0,
            z: half.sin(),
            w: half.cos(),
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Pose {
    position: Vector3,
    orientation: Quaternion,
}

#[derive(Debug, Serialize)]
struct PoseInFrame {
    timestamp: Time,
    frame_id: &'static str,
    pose: Pose,
}

#[derive(Debug, Clone, Copy, Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(Debug, Serialize)]
struct CubePrimitive {
    pose: Pose,
    size: Vector3,
    color: Color,
}

#[derive(Debug, Serialize)]
struct CylinderPrimitive {
    pose: Pose,
    size: Vector3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(Debug, Serialize)]
struct KeyValuePair {
    key: &'static str,
    value: String,
}

/// Primitive kinds pedirl never draws are still required by the schema;
/// they serialise as empty arrays.
type Unused = &'static [()];

#[derive(Debug, Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    lifetime: Duration,
    frame_locked: bool,
    metadata: Vec<KeyValuePair>,
    arrows: Unused,
    cubes: Vec<CubePrimitive>,
    spheres: Unused,
    cylinders: Vec<CylinderPrimitive>,
    lines: Unused,
    triangles: Unused,
    texts: Unused,
    models: Unused,
}

#[derive(Debug, Serialize)]
struct SceneUpdate {
    deletions: Unused,
    entities: Vec<SceneEntity>,
}

/// The agent's pose: position on the floor, facing its heading or, failing
/// that, its direction of motion.
fn pose_in_frame(s: &TrajectorySample, log_time: u64) -> PoseInFrame {
    let yaw = s.heading.or_else(|| {
        s.velocity
            .filter(|v| v[0] != 0.0 || v[1] != 0.0)
            .map(|v| v[1].atan2(v[0]))
    });
    PoseInFrame {
        timestamp: Time::from_ns(log_time),
        frame_id: WORLD_FRAME,
        pose: Pose {
            position: Vector3 {
                x: s.position[0],
                y: s.position[1],
                z: 0.0,
            },
            orientation: yaw.map_or(Quaternion::IDENTITY, Quaternion::from_yaw),
        },
    }
}

fn scene_update(scene: &Scene) -> SceneUpdate {
    let cubes = scene
        .walls
        .iter()
        .map(|wall| {
            let (dx, dy) = (wall.b[0] - wall.a[0], wall.b[1] - wall.a[1]);
            CubePrimitive {
                pose: Pose {
                    position: Vector3 {
                        x: (wall.a[0] + wall.b[0]) / 2.0,
                        y: (wall.a[1] + wall.b[1]) / 2.0,
                        z: WALL_HEIGHT_M / 2.0,
                    },
                    orientation: Quaternion::from_yaw(dy.atan2(dx)),
                },
                // The wall is a capsule; the box covers its rounded ends too.
                size: Vector3 {
                    x: wall.length() + wall.thickness,
                    y: wall.thickness,
                    z: WALL_HEIGHT_M,
                },
                color: WALL_COLOR,
            }
        })
        .collect();
    let cylinders = scene
        .goal
        .map(|goal| CylinderPrimitive {
            pose: Pose {
                position: Vector3 {
                    x: goal.center[0],
                    y: goal.center[1],
                    z: GOAL_HEIGHT_M / 2.0,
                },
                orientation: Quaternion::IDENTITY,
            },
            size: Vector3 {
                x: 2.0 * goal.radius,
                y: 2.0 * goal.radius,
                z: GOAL_HEIGHT_M,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: GOAL_COLOR,
        })
        .into_iter()
        .collect();
    SceneUpdate {
        deletions: &[],
        entities: vec![SceneEntity {
            timestamp: Time::from_ns(0),
            frame_id: WORLD_FRAME,
            id: SCENE_ENTITY_ID,
            lifetime: FOREVER,
            frame_locked: false,
            metadata: vec![KeyValuePair {
                key: "agent_radius",
                value: scene.agent_radius.to_string(),
            }],
            arrows: &[],
            cubes,
            spheres: &[],
            cylinders,
            lines: &[],
            triangles: &[],
            texts: &[],
            models: &[],
        }],
    }
}

// ---------------------------------------------------------------------------
// Reading

/// Reads a file written by [`write_trajectories`] or [`TrajectoryWriter`]
/// and returns exactly the set that was written. The Foxglove topics and any
/// topics other than pedirl's are ignored.
pub fn read_trajectories(path: &Path) -> Result<TrajectorySet, McapError> {
    let bytes = fs::read(path).map_err(|e| io_error(path, "cannot read file", e))?;
    read_trajectories_from_bytes(path, &bytes)
}

/// [`read_trajectories`] for a file already in memory; `path` names it in
/// errors.
pub fn read_trajectories_from_bytes(path: &Path, bytes: &[u8]) -> Result<TrajectorySet, McapError> {
    check_magic(path, bytes)?;
    // Metadata first: it sits at the end of the data section, but the format
    // version must be known before any message is interpreted.
    let meta = read_set_metadata(path, bytes)?;
    let trajectories = read_messages(path, bytes)?;
    let found = trajectories.len() as u64;
    if found != meta.trajectory_count {
        return Err(McapError::TrajectoryCountMismatch {
            path: path.to_path_buf(),
            expected: meta.trajectory_count,
            found,
        });
    }
    Ok(TrajectorySet {
        trajectories,
        frame_rate: meta.frame_rate,
        description: meta.description,
    })
}

/// Tells "not MCAP at all" apart from "MCAP cut short".
fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), McapError> {
    if bytes.starts_with(::mcap::MAGIC) {
        Ok(())
    } else if ::mcap::MAGIC.starts_with(bytes) {
        // Empty, or a prefix of the magic: a write that stopped early.
        Err(McapError::Corrupt {
            path: path.to_path_buf(),
            source: ::mcap::McapError::UnexpectedEof,
        })
    } else {
        Err(McapError::NotMcap {
            path: path.to_path_buf(),
        })
    }
}

/// Feeds all of `bytes` through the mcap crate's linear reader and calls `f`
/// with each record's opcode and body.
fn for_each_record(
    path: &Path,
    bytes: &[u8],
    options: LinearReaderOptions,
    mut f: impl FnMut(u8, &[u8]) -> Result<(), McapError>,
) -> Result<(), McapError> {
    let corrupt = |source| McapError::Corrupt {
        path: path.to_path_buf(),
        source,
    };
    let mut reader = LinearReader::new_with_options(options.with_record_length_limit(bytes.len()));
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                // n == 0 tells the reader the file has ended.
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => f(opcode, data)?,
        }
    }
    Ok(())
}

/// Contents of the [`METADATA_NAME`] record.
struct SetMetadata {
    frame_rate: Option<f64>,
    description: String,
    trajectory_count: u64,
}

/// First pass: checks the file's structure and CRCs without decompressing
/// chunks, and finds the set metadata.
fn read_set_metadata(path: &Path, bytes: &[u8]) -> Result<SetMetadata, McapError> {
    let options = LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true);
    let mut found: Option<BTreeMap<String, String>> = None;
    for_each_record(path, bytes, options, |opcode, data| {
        if opcode != op::METADATA {
            return Ok(());
        }
        let record = ::mcap::parse_record(opcode, data).map_err(|source| McapError::Corrupt {
            path: path.to_path_buf(),
            source,
        })?;
        if let records::Record::Metadata(m) = record {
            if m.name == METADATA_NAME {
                if found.is_some() {
                    return Err(McapError::BadMetadata {
                        path: path.to_path_buf(),
                        field: meta_key::FORMAT_VERSION,
                        reason: format!("the file holds more than one `{METADATA_NAME}` record"),
                    });
                }
                found = Some(m.metadata);
            }
        }
        Ok(())
    })?;
    let map = found.ok_or_else(|| McapError::MissingMetadata {
        path: path.to_path_buf(),
    })?;
    parse_set_metadata(path, &map)
}

fn parse_set_metadata(
    path: &Path,
    map: &BTreeMap<String, String>,
) -> Result<SetMetadata, McapError> {
    let bad = |field: &'static str, reason: String| McapError::BadMetadata {
        path: path.to_path_buf(),
        field,
        reason,
    };
    let required = |field: &'static str| {
        map.get(field)
            .ok_or_else(|| bad(field, "missing".to_string()))
    };

    let version = required(meta_key::FORMAT_VERSION)?;
    if version != FORMAT_VERSION {
        return Err(McapError::UnsupportedVersion {
            path: path.to_path_buf(),
            found: version.clone(),
        });
    }
    let frame_rate = match map.get(meta_key::FRAME_RATE) {
        None => None,
        Some(text) => match text.parse::<f64>() {
            Ok(rate) if rate.is_finite() => Some(rate),
            _ => {
                return Err(bad(
                    meta_key::FRAME_RATE,
                    format!("`{text}` is not a finite number"),
                ))
            }
        },
    };
    let description = required(meta_key::DESCRIPTION)?.clone();
    let count_text = required(meta_key::TRAJECTORY_COUNT)?;
    let trajectory_count = count_text.parse::<u64>().map_err(|e| {
        bad(
            meta_key::TRAJECTORY_COUNT,
            format!("`{count_text}` is not a count: {e}"),
        )
    })?;
    Ok(SetMetadata {
        frame_rate,
        description,
        trajectory_count,
    })
}

/// What a channel carries, as far as the reader is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ChannelKind {
    Info,
    Sample,
    /// Foxglove or foreign topics.
    Ignored,
}

/// The trajectory being assembled, with the sample count its info announced.
struct Pending {
    trajectory: Trajectory,
    expected: u64,
}

/// Second pass: decodes the pedirl messages in file order. Each info message
/// opens a trajectory; the samples that follow belong to it.
fn read_messages(path: &Path, bytes: &[u8]) -> Result<Vec<Trajectory>, McapError> {
    let corrupt = |source| McapError::Corrupt {
        path: path.to_path_buf(),
        source,
    };
    let mut channels = ::mcap::read::ChannelAccumulator::default();
    let mut kinds: HashMap<u16, ChannelKind> = HashMap::new();
    let mut past_data_end = false;
    let mut info_index: u64 = 0;
    let mut sample_index: u64 = 0;
    let mut current: Option<Pending> = None;
    let mut done: Vec<Trajectory> = Vec::new();

    let options = LinearReaderOptions::default().with_validate_chunk_crcs(true);
    for_each_record(path, bytes, options, |opcode, data| {
        // The summary section repeats schemas and channels and holds no
        // messages; the first pass has already checked it.
        if past_data_end {
            return Ok(());
        }
        match opcode {
            op::SCHEMA => {
                if let records::Record::Schema { header, data } =
                    ::mcap::parse_record(opcode, data).map_err(corrupt)?
                {
                    channels
                        .add_schema_from_slice(header, &data)
                        .map_err(corrupt)?;
                }
            }
            op::CHANNEL => {
                if let records::Record::Channel(channel) =
                    ::mcap::parse_record(opcode, data).map_err(corrupt)?
                {
                    channels.add_channel(channel).map_err(corrupt)?;
                }
            }
            op::DATA_END => past_data_end = true,
            op::MESSAGE => {
                let records::Record::Message { header, data } =
                    ::mcap::parse_record(opcode, data).map_err(corrupt)?
                else {
                    return Ok(());
                };
                let kind = match kinds.get(&header.channel_id) {
                    Some(&kind) => kind,
                    None => {
                        let channel = channels.get(header.channel_id).ok_or_else(|| {
                            corrupt(::mcap::McapError::UnknownChannel(
                                header.sequence,
                                header.channel_id,
                            ))
                        })?;
                        let kind = classify(path, &channel)?;
                        kinds.insert(header.channel_id, kind);
                        kind
                    }
                };
                match kind {
                    ChannelKind::Ignored => {}
                    ChannelKind::Info => {
                        let index = info_index;
                        info_index += 1;
                        let info: InfoMsg = serde_json::from_slice(&data).map_err(|source| {
                            McapError::BadMessage {
                                path: path.to_path_buf(),
                                topic: TRAJECTORY_INFO_TOPIC,
                                schema: INFO_SCHEMA_NAME,
                                index,
                                sequence: header.sequence,
                                source,
                            }
                        })?;
                        if let Some(pending) = current.take() {
                            done.push(close(path, pending)?);
                        }
                        let capacity = usize::try_from(info.sample_count)
                            .unwrap_or(usize::MAX)
                            .min(PREALLOC_SAMPLES_LIMIT);
                        current = Some(Pending {
                            trajectory: Trajectory {
                                id: info.trajectory_id,
                                samples: Vec::with_capacity(capacity),
                                source: TrajectorySource {
                                    origin: info.origin.into_owned(),
                                    kind: info.kind.into_owned(),
                                },
                            },
                            expected: info.sample_count,
                        });
                    }
                    ChannelKind::Sample => {
                        let index = sample_index;
                        sample_index += 1;
                        let bad_message = |source| McapError::BadMessage {
                            path: path.to_path_buf(),
                            topic: TRAJECTORY_TOPIC,
                            schema: SAMPLE_SCHEMA_NAME,
                            index,
                            sequence: header.sequence,
                            source,
                        };
                        let msg: SampleMsg = serde_json::from_slice(&data).map_err(bad_message)?;
                        let inconsistent = |reason: String| McapError::Inconsistent {
                            path: path.to_path_buf(),
                            topic: TRAJECTORY_TOPIC,
                            index,
                            reason,
                        };
                        let Some(pending) = current.as_mut() else {
                            return Err(inconsistent(format!(
                                "sample of trajectory {} comes before any message on {}",
                                msg.trajectory_id, TRAJECTORY_INFO_TOPIC
                            )));
                        };
                        let trajectory = &mut pending.trajectory;
                        if msg.trajectory_id != trajectory.id {
                            return Err(inconsistent(format!(
                                "sample of trajectory {} among the samples of trajectory {}",
                                msg.trajectory_id, trajectory.id
                            )));
                        }
                        let expected_step = trajectory.samples.len() as u64;
                        if msg.step != expected_step {
                            return Err(inconsistent(format!(
                                "trajectory {} has step {} where step {} should be \
                                 (samples missing or out of order)",
                                trajectory.id, msg.step, expected_step
                            )));
                        }
                        trajectory
                            .samples
                            .push(msg.into_sample().map_err(bad_message)?);
                    }
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    if let Some(pending) = current.take() {
        done.push(close(path, pending)?);
    }
    Ok(done)
}

/// Finishes a trajectory, checking that no samples are missing.
fn close(path: &Path, pending: Pending) -> Result<Trajectory, McapError> {
    let found = pending.trajectory.samples.len() as u64;
    if found == pending.expected {
        Ok(pending.trajectory)
    } else {
        Err(McapError::SampleCountMismatch {
            path: path.to_path_buf(),
            trajectory_id: pending.trajectory.id,
            expected: pending.expected,
            found,
        })
    }
}

/// Decides whether a channel carries pedirl data, and if so checks that its
/// schema and encodings are the ones this reader understands.
fn classify(path: &Path, channel: &::mcap::Channel) -> Result<ChannelKind, McapError> {
    let (kind, expected) = match channel.topic.as_str() {
        TRAJECTORY_TOPIC => (ChannelKind::Sample, SAMPLE_SCHEMA_NAME),
        TRAJECTORY_INFO_TOPIC => (ChannelKind::Info, INFO_SCHEMA_NAME),
        _ => return Ok(ChannelKind::Ignored),
    };
    let (schema_name, schema_encoding) = channel
        .schema
        .as_ref()
        .map(|s| (s.name.as_str(), s.encoding.as_str()))
        .unwrap_or_default();
    if schema_name == expected
        && schema_encoding == SCHEMA_ENCODING
        && channel.message_encoding == MESSAGE_ENCODING
    {
        Ok(kind)
    } else {
        Err(McapError::UnsupportedSchema {
            path: path.to_path_buf(),
            topic: channel.topic.clone(),
            schema_name: schema_name.to_string(),
            encodings: format!(
                "schema encoding `{schema_encoding}`, message encoding `{}`",
                channel.message_encoding
            ),
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_schemas_are_json_with_the_right_titles() {
        for (text, title) in [
            (SAMPLE_SCHEMA, SAMPLE_SCHEMA_NAME),
            (INFO_SCHEMA, INFO_SCHEMA_NAME),
            (POSE_SCHEMA, POSE_SCHEMA_NAME),
            (SCENE_SCHEMA, SCENE_SCHEMA_NAME),
        ] {
            let value: serde_json::Value = serde_json::from_str(text).expect("schema parses");
            assert_eq!(value["title"], title);
        }
    }

    #[test]
    fn sample_schema_required_fields_match_the_wire_type() {
        let value: serde_json::Value = serde_json::from_str(SAMPLE_SCHEMA).expect("parses");
        let required: Vec<&str> = value["required"]
            .as_array()
            .expect("array")
            .iter()
            .filter_map(|v| v.as_str())
            .collect();
        assert_eq!(required, ["trajectory_id", "step", "time", "x", "y"]);
        // Every field the writer can emit is declared.
        let mut full = TrajectorySample::at(1.0, [2.0, 3.0]);
        full.velocity = Some([0.5, 0.5]);
        full.heading = Some(0.1);
        full.action = Some(7);
        full.reward = Some(-1.0);
        full.wall_contacts = Some(2);
        let msg = serde_json::to_value(SampleMsg::new(4, 5, &full)).expect("serialises");
        for key in msg.as_object().expect("object").keys() {
            assert!(
                value["properties"].get(key).is_some(),
                "{key} not in schema"
            );
        }
    }

    #[test]
    fn yaw_quaternion() {
        let q = Quaternion::from_yaw(std::f64::consts::FRAC_PI_2);
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert!((q.w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert_eq!(Quaternion::from_yaw(0.0), Quaternion::IDENTITY);
    }

    #[test]
    fn pose_falls_back_to_velocity_then_identity() {
        let mut s = TrajectorySample::at(0.0, [1.0, 2.0]);
        assert_eq!(pose_in_frame(&s, 0).pose.orientation, Quaternion::IDENTITY);
        s.velocity = Some([0.0, 0.0]);
        assert_eq!(pose_in_frame(&s, 0).pose.orientation, Quaternion::IDENTITY);
        s.velocity = Some([0.0, 2.0]);
        let q = pose_in_frame(&s, 0).pose.orientation;
        assert_eq!(q, Quaternion::from_yaw(std::f64::consts::FRAC_PI_2));
        s.heading = Some(1.0);
        assert_eq!(
            pose_in_frame(&s, 0).pose.orientation,
            Quaternion::from_yaw(1.0)
        );
    }

    #[test]
    fn time_splits_into_seconds_and_nanoseconds() {
        let t = Time::from_ns(3 * NS_PER_S + 25);
        assert_eq!((t.sec, t.nsec), (3, 25));
    }

    #[test]
    fn metadata_frame_rate_text_round_trips() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for _ in 0..10_000 {
            let x = f64::from_bits(rng.random::<u64>());
            if x.is_finite() {
                assert_eq!(
                    x.to_string().parse::<f64>().map(f64::to_bits),
                    Ok(x.to_bits())
                );
            }
        }
    }

    #[test]
    fn vx_without_vy_is_rejected() {
        let msg: SampleMsg =
            serde_json::from_str(r#"{"trajectory_id":1,"step":0,"time":0,"x":0,"y":0,"vx":1}"#)
                .expect("parses");
        assert!(msg.into_sample().is_err());
    }
}
