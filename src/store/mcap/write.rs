//! Writing trajectory files: the streaming, atomic [`TrajectoryWriter`].

use super::foxglove::*;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use ::mcap::records::{self, MessageHeader};
use serde::Serialize;
use tempfile::NamedTempFile;

use super::{
    io_error, meta_key, InfoMsg, McapError, SampleMsg, Scene, AGENT_TOPIC, EPISODE_GAP_NS, FORMAT_VERSION, INFO_SCHEMA,
    INFO_SCHEMA_NAME, MESSAGE_ENCODING, METADATA_NAME, NS_PER_S, POSE_SCHEMA, POSE_SCHEMA_NAME, SAMPLE_SCHEMA,
    SAMPLE_SCHEMA_NAME, SCENE_SCHEMA, SCENE_SCHEMA_NAME, SCENE_TOPIC, SCHEMA_ENCODING, TRAJECTORY_INFO_TOPIC,
    TRAJECTORY_TOPIC,
};
use crate::trajectory::{Trajectory, TrajectorySample, TrajectorySet};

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
        Self { frame_rate: set.frame_rate, description: set.description.clone() }
    }
}

/// Writes `set` (and optionally the scene) to `path` as an MCAP file.
///
/// Atomic: on any error no file is left at `path` (an existing file there is
/// kept), and on success an existing file is replaced.
pub fn write_trajectories(path: &Path, set: &TrajectorySet, scene: Option<&Scene>) -> Result<(), McapError> {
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
    /// The output path as given (named in errors).
    path: PathBuf,
    /// The file the finished output replaces (`path` through its links).
    target: PathBuf,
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
pub(super) struct Channel {
    id: u16,
    topic: &'static str,
    sequence: u32,
}

impl TrajectoryWriter {
    /// Starts writing to a temporary file next to `path`. Writes the scene
    /// (if given) at the start of the time line.
    pub fn create(path: &Path, meta: TrajectorySetMeta, scene: Option<&Scene>) -> Result<Self, McapError> {
        // Validate everything up front so a rejected call creates no file.
        if let Some(rate) = meta.frame_rate {
            check_finite(path, rate, || "the frame rate".to_string())?;
        }
        if let Some(scene) = scene {
            validate_scene(path, scene)?;
        }
        let (target, temp) = create_temp_sibling(path)?;

        let options = ::mcap::WriteOptions::new()
            .library(format!("pedirl/{} ({})", env!("CARGO_PKG_VERSION"), ::mcap::LIBRARY_IDENTIFIER))
            // Chunks are small (1 MiB); extra zstd threads buy nothing here
            // and compete with the simulator for cores.
            .compression_threads(0);
        let mut mcap = options.create(BufWriter::new(temp)).map_err(|source| write_error(path, source))?;

        let mut add = |topic: &'static str, name: &str, schema: &str| -> Result<Channel, McapError> {
            let schema_id = mcap
                .add_schema(name, SCHEMA_ENCODING, schema.as_bytes())
                .map_err(|source| write_error(path, source))?;
            let id = mcap
                .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
                .map_err(|source| write_error(path, source))?;
            Ok(Channel { id, topic, sequence: 0 })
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
            target,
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
            self.write_json(&mut agent_channel, log_time, &pose_in_frame(sample, log_time))?;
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
        metadata.insert(meta_key::FORMAT_VERSION.to_string(), FORMAT_VERSION.to_string());
        if let Some(rate) = self.meta.frame_rate {
            // Display prints the shortest text that parses back to the same f64.
            metadata.insert(meta_key::FRAME_RATE.to_string(), rate.to_string());
        }
        metadata.insert(meta_key::DESCRIPTION.to_string(), std::mem::take(&mut self.meta.description));
        metadata.insert(meta_key::TRAJECTORY_COUNT.to_string(), self.trajectory_count.to_string());
        self.mcap
            .write_metadata(&records::Metadata { name: METADATA_NAME.to_string(), metadata })
            .map_err(|source| write_error(&path, source))?;
        self.mcap.finish().map_err(|source| write_error(&path, source))?;

        let temp = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| io_error(&path, "cannot flush the temporary file", e.into_error()))?;
        crate::store::atomic::pause_if_requested(&path, temp.as_file())
            .map_err(|e| io_error(&path, "cannot write the temporary file", e))?;
        // Make the data durable before the rename makes it visible.
        temp.as_file().sync_all().map_err(|e| io_error(&path, "cannot sync the temporary file", e))?;
        temp.persist(&self.target)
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
                check_finite(path, value, || format!("trajectory {id} sample {step} field `{field}`"))?;
            }
        }

        // Offsets from the earliest sample, so the trajectory starts exactly
        // at `next_start_ns` whatever its own clock says.
        let t0 = trajectory.samples.iter().map(|s| s.time).fold(f64::INFINITY, f64::min);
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
        end_ns.checked_add(EPISODE_GAP_NS).ok_or_else(|| McapError::InvalidInput {
            path: path.clone(),
            what: format!("trajectory {id}"),
            reason: "the file's nanosecond time line is full",
        })
    }

    /// Serialises `msg` as JSON and writes it on `channel` at `log_time`.
    fn write_json<T: Serialize>(&mut self, channel: &mut Channel, log_time: u64, msg: &T) -> Result<(), McapError> {
        self.json.clear();
        serde_json::to_writer(&mut self.json, msg).map_err(|source| McapError::Encode {
            path: self.path.clone(),
            topic: channel.topic,
            source,
        })?;
        let header =
            MessageHeader { channel_id: channel.id, sequence: channel.sequence, log_time, publish_time: log_time };
        self.mcap.write_to_known_channel(&header, &self.json).map_err(|source| write_error(&self.path, source))?;
        channel.sequence = channel.sequence.wrapping_add(1);
        Ok(())
    }
}

/// Creates the temporary file beside the destination (the one rule of
/// [`crate::store::atomic::temp_file_beside`]: same directory, so the final
/// rename is atomic; through a symbolic link; never over a special file).
/// Returns the file to replace and the temporary file.
pub(super) fn create_temp_sibling(path: &Path) -> Result<(PathBuf, NamedTempFile), McapError> {
    if path.file_name().is_none() {
        return Err(McapError::InvalidInput {
            path: path.to_path_buf(),
            what: "the output path".to_string(),
            reason: "it has no file name",
        });
    }
    crate::store::output::resolve_output(path)?;
    crate::store::atomic::temp_file_beside(path)
        .map_err(|e| io_error(path, "cannot create a temporary file next to it", e))
}

pub(super) fn write_error(path: &Path, source: ::mcap::McapError) -> McapError {
    McapError::Write { path: path.to_path_buf(), source }
}

/// JSON has no NaN or infinity (serde_json would write `null`), so such
/// values cannot be stored.
pub(super) fn check_finite(path: &Path, value: f64, what: impl FnOnce() -> String) -> Result<(), McapError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(McapError::InvalidInput { path: path.to_path_buf(), what: what(), reason: "it is not a finite number" })
    }
}

/// Every floating-point field of a sample, by its JSON name.
pub(super) fn sample_floats(s: &TrajectorySample) -> impl Iterator<Item = (&'static str, f64)> {
    let [x, y] = s.position;
    let velocity = s.velocity.map(|[vx, vy]| [("vx", vx), ("vy", vy)]).into_iter().flatten();
    [("time", s.time), ("x", x), ("y", y)]
        .into_iter()
        .chain(velocity)
        .chain(s.heading.map(|h| ("heading", h)))
        .chain(s.reward.map(|r| ("reward", r)))
}

pub(super) fn validate_scene(path: &Path, scene: &Scene) -> Result<(), McapError> {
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
    check_finite(path, scene.agent_radius, || "the scene agent radius".to_string())
}

// ---------------------------------------------------------------------------
// pedirl messages
