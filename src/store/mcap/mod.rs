//! MCAP trajectory files: a [`TrajectorySet`](crate::trajectory::TrajectorySet) written as JSON messages that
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

mod foxglove;
mod read;
mod write;

pub use read::{
    read_trajectories, read_trajectories_from_bytes, read_trajectories_from_bytes_with, read_trajectories_with,
};
pub use write::{write_trajectories, TrajectorySetMeta, TrajectoryWriter};

use std::borrow::Cow;
use std::io::{self};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{Disc, Wall};
use crate::trajectory::TrajectorySample;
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

/// Upper bound on samples preallocated from a file's announced sample count,
/// so a damaged count cannot make the reader reserve absurd amounts of memory.
const PREALLOC_SAMPLES_LIMIT: usize = 1 << 16;

/// Errors from writing or reading MCAP trajectory files. Every variant names
/// the file concerned.
#[derive(Debug, Error)]
pub enum McapError {
    /// The output path is not one pedirl may write
    /// ([`crate::store::output`]).
    #[error(transparent)]
    Output(#[from] crate::store::output::OutputPathError),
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

fn io_error(path: &Path, action: &'static str, source: io::Error) -> McapError {
    McapError::Io { path: path.to_path_buf(), action, source }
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

/// Wire form of `pedirl.TrajectoryInfo`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InfoMsg<'a> {
    trajectory_id: u64,
    origin: Cow<'a, str>,
    kind: Cow<'a, str>,
    sample_count: u64,
}

/// Wire form of `pedirl.TrajectorySample`: flat, with optional fields left
/// out when absent.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SampleMsg {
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
            _ => return Err(serde::de::Error::custom("`vx` and `vy` must be both present or both absent")),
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
        let required: Vec<&str> =
            value["required"].as_array().expect("array").iter().filter_map(|v| v.as_str()).collect();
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
            assert!(value["properties"].get(key).is_some(), "{key} not in schema");
        }
    }

    #[test]
    fn metadata_frame_rate_text_round_trips() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for _ in 0..10_000 {
            let x = f64::from_bits(rng.random::<u64>());
            if x.is_finite() {
                assert_eq!(x.to_string().parse::<f64>().map(f64::to_bits), Ok(x.to_bits()));
            }
        }
    }

    #[test]
    fn vx_without_vy_is_rejected() {
        let msg: SampleMsg =
            serde_json::from_str(r#"{"trajectory_id":1,"step":0,"time":0,"x":0,"y":0,"vx":1}"#).expect("parses");
        assert!(msg.into_sample().is_err());
    }
}
