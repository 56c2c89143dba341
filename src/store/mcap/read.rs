//! Reading trajectory files back, bit-exactly, with errors that name the
//! file and what is wrong.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{Read, Seek};
use std::path::Path;

use ::mcap::records::{self, op};
use ::mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::TrajectorySetMeta;
use super::{
    io_error, meta_key, InfoMsg, McapError, SampleMsg, FORMAT_VERSION, INFO_SCHEMA_NAME, MESSAGE_ENCODING,
    METADATA_NAME, PREALLOC_SAMPLES_LIMIT, SAMPLE_SCHEMA_NAME, SCHEMA_ENCODING, TRAJECTORY_INFO_TOPIC,
    TRAJECTORY_TOPIC,
};
use crate::trajectory::{Trajectory, TrajectorySet, TrajectorySource};

/// Reads a file written by [`write_trajectories`](super::write_trajectories) or [`TrajectoryWriter`](super::TrajectoryWriter)
/// and returns exactly the set that was written. The Foxglove topics and any
/// topics other than pedirl's are ignored.
///
/// The file is read a record at a time (see [`read_trajectories_with`]),
/// never whole.
pub fn read_trajectories(path: &Path) -> Result<TrajectorySet, McapError> {
    collect_set(path, Input::open(path)?)
}

/// [`read_trajectories`] for a file already in memory; `path` names it in
/// errors.
pub fn read_trajectories_from_bytes(path: &Path, bytes: &[u8]) -> Result<TrajectorySet, McapError> {
    collect_set(path, Input::bytes(bytes))
}

/// The whole set in `input`, collected from the stream.
fn collect_set(path: &Path, input: Input<'_>) -> Result<TrajectorySet, McapError> {
    let mut set = TrajectorySet::default();
    let mut trajectories = Vec::new();
    read_from(
        path,
        input,
        |meta: TrajectorySetMeta| {
            (set.frame_rate, set.description) = (meta.frame_rate, meta.description);
            Ok::<_, McapError>(())
        },
        |t| {
            trajectories.push(t);
            Ok(())
        },
    )?;
    set.trajectories = trajectories;
    Ok(set)
}

/// Streams the file: `begin` gets the set's frame rate and description
/// (checked first, with the file's structure and checksums), then `each`
/// gets every trajectory as soon as its last sample is read. The file is
/// read through a buffer of one record (pedirl writes chunks of about
/// 1 MiB), so its size does not matter; only the trajectory being read is
/// held. A count that does not match the metadata
/// ([`McapError::TrajectoryCountMismatch`]) is found after the last
/// trajectory was handed on.
pub fn read_trajectories_with<E: From<McapError>>(
    path: &Path,
    begin: impl FnOnce(TrajectorySetMeta) -> Result<(), E>,
    each: impl FnMut(Trajectory) -> Result<(), E>,
) -> Result<(), E> {
    read_from(path, Input::open(path)?, begin, each)
}

/// [`read_trajectories_with`] for a file already in memory, named `path`.
pub fn read_trajectories_from_bytes_with<E: From<McapError>>(
    path: &Path,
    bytes: &[u8],
    begin: impl FnOnce(TrajectorySetMeta) -> Result<(), E>,
    each: impl FnMut(Trajectory) -> Result<(), E>,
) -> Result<(), E> {
    read_from(path, Input::bytes(bytes), begin, each)
}

fn read_from<E: From<McapError>>(
    path: &Path,
    mut input: Input<'_>,
    begin: impl FnOnce(TrajectorySetMeta) -> Result<(), E>,
    each: impl FnMut(Trajectory) -> Result<(), E>,
) -> Result<(), E> {
    check_magic(path, &input.prefix(path)?)?;
    // Metadata first: it sits at the end of the data section, but the format
    // version must be known before any message is interpreted.
    let meta = read_set_metadata(path, &mut input)?;
    let expected = meta.trajectory_count;
    begin(TrajectorySetMeta { frame_rate: meta.frame_rate, description: meta.description })?;
    let found = read_messages(path, &mut input, each)?;
    if found != expected {
        return Err(McapError::TrajectoryCountMismatch { path: path.to_path_buf(), expected, found }.into());
    }
    Ok(())
}

/// Where the reader takes the bytes from: a file, read in pieces as the
/// mcap reader asks for them (twice: metadata, then messages), or bytes in
/// memory.
pub(super) struct Input<'a> {
    source: Source<'a>,
    /// Bytes in the input (the file's size from its metadata).
    len: usize,
}

enum Source<'a> {
    File(File),
    Bytes(&'a [u8]),
}

impl<'a> Input<'a> {
    /// The file at `path`.
    pub(super) fn open(path: &Path) -> Result<Self, McapError> {
        let file = File::open(path).map_err(|e| io_error(path, "cannot read file", e))?;
        let len = file.metadata().map_err(|e| io_error(path, "cannot read file", e))?.len();
        // A file past the address space cannot be held whole either; the
        // length only caps record sizes and reads.
        let len = usize::try_from(len).unwrap_or(usize::MAX);
        Ok(Self { source: Source::File(file), len })
    }

    /// Bytes in memory.
    pub(super) fn bytes(bytes: &'a [u8]) -> Self {
        Self { len: bytes.len(), source: Source::Bytes(bytes) }
    }

    /// The first bytes, as many as the magic has (fewer when the input is
    /// shorter).
    fn prefix(&mut self, path: &Path) -> Result<Vec<u8>, McapError> {
        let mut prefix = Vec::with_capacity(::mcap::MAGIC.len());
        self.reader(path)?
            .take(::mcap::MAGIC.len() as u64)
            .read_to_end(&mut prefix)
            .map_err(|e| io_error(path, "cannot read file", e))?;
        Ok(prefix)
    }

    /// A reader from the start of the input.
    fn reader(&mut self, path: &Path) -> Result<Box<dyn Read + '_>, McapError> {
        match &mut self.source {
            Source::File(file) => {
                file.rewind().map_err(|e| io_error(path, "cannot read file", e))?;
                Ok(Box::new(file))
            }
            Source::Bytes(bytes) => Ok(Box::new(*bytes)),
        }
    }
}

/// Tells "not MCAP at all" apart from "MCAP cut short", from the input's
/// first bytes.
pub(super) fn check_magic(path: &Path, bytes: &[u8]) -> Result<(), McapError> {
    if bytes.starts_with(::mcap::MAGIC) {
        Ok(())
    } else if ::mcap::MAGIC.starts_with(bytes) {
        // Empty, or a prefix of the magic: a write that stopped early.
        Err(McapError::Corrupt { path: path.to_path_buf(), source: ::mcap::McapError::UnexpectedEof })
    } else {
        Err(McapError::NotMcap { path: path.to_path_buf() })
    }
}

/// Feeds the input from its start through the mcap crate's linear reader,
/// as much as it asks for at a time, and calls `f` with each record's
/// opcode and body.
pub(super) fn for_each_record<E: From<McapError>>(
    path: &Path,
    input: &mut Input<'_>,
    options: LinearReaderOptions,
    mut f: impl FnMut(u8, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    let corrupt = |source| McapError::Corrupt { path: path.to_path_buf(), source };
    let mut reader = LinearReader::new_with_options(options.with_record_length_limit(input.len));
    let mut left = input.len;
    let mut from = input.reader(path)?;
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(need) => {
                // Never more than the input still holds, so a damaged
                // length cannot make the reader reserve past the file.
                let buf = reader.insert(need.min(left));
                let n = read_some(&mut from, buf).map_err(|e| io_error(path, "cannot read file", e))?;
                // n == 0 tells the reader the file has ended.
                reader.notify_read(n);
                left -= n;
            }
            LinearReadEvent::Record { opcode, data } => f(opcode, data)?,
        }
    }
    Ok(())
}

/// One read into `buf`, retried when a signal interrupts it; 0 only at the
/// end of the input.
fn read_some(from: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match from.read(buf) {
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            result => return result,
        }
    }
}

/// Contents of the [`METADATA_NAME`] record.
pub(super) struct SetMetadata {
    frame_rate: Option<f64>,
    description: String,
    trajectory_count: u64,
}

/// First pass: checks the file's structure and CRCs without decompressing
/// chunks, and finds the set metadata.
pub(super) fn read_set_metadata(path: &Path, input: &mut Input<'_>) -> Result<SetMetadata, McapError> {
    let options = LinearReaderOptions::default()
        .with_emit_chunks(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true);
    let mut found: Option<BTreeMap<String, String>> = None;
    for_each_record(path, input, options, |opcode, data| {
        if opcode != op::METADATA {
            return Ok(());
        }
        let record = ::mcap::parse_record(opcode, data)
            .map_err(|source| McapError::Corrupt { path: path.to_path_buf(), source })?;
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
    let map = found.ok_or_else(|| McapError::MissingMetadata { path: path.to_path_buf() })?;
    parse_set_metadata(path, &map)
}

pub(super) fn parse_set_metadata(path: &Path, map: &BTreeMap<String, String>) -> Result<SetMetadata, McapError> {
    let bad = |field: &'static str, reason: String| McapError::BadMetadata { path: path.to_path_buf(), field, reason };
    let required = |field: &'static str| map.get(field).ok_or_else(|| bad(field, "missing".to_string()));

    let version = required(meta_key::FORMAT_VERSION)?;
    if version != FORMAT_VERSION {
        return Err(McapError::UnsupportedVersion { path: path.to_path_buf(), found: version.clone() });
    }
    let frame_rate = match map.get(meta_key::FRAME_RATE) {
        None => None,
        Some(text) => match text.parse::<f64>() {
            Ok(rate) if rate.is_finite() => Some(rate),
            _ => return Err(bad(meta_key::FRAME_RATE, format!("`{text}` is not a finite number"))),
        },
    };
    let description = required(meta_key::DESCRIPTION)?.clone();
    let count_text = required(meta_key::TRAJECTORY_COUNT)?;
    let trajectory_count = count_text
        .parse::<u64>()
        .map_err(|e| bad(meta_key::TRAJECTORY_COUNT, format!("`{count_text}` is not a count: {e}")))?;
    Ok(SetMetadata { frame_rate, description, trajectory_count })
}

/// What a channel carries, as far as the reader is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ChannelKind {
    Info,
    Sample,
    /// Foxglove or foreign topics.
    Ignored,
}

/// The trajectory being assembled, with the sample count its info announced.
pub(super) struct Pending {
    trajectory: Trajectory,
    expected: u64,
}

/// Second pass: decodes the pedirl messages in file order. Each info message
/// opens a trajectory; the samples that follow belong to it. Each finished
/// trajectory goes to `each`; returns how many there were.
pub(super) fn read_messages<E: From<McapError>>(
    path: &Path,
    input: &mut Input<'_>,
    mut each: impl FnMut(Trajectory) -> Result<(), E>,
) -> Result<u64, E> {
    let corrupt = |source| McapError::Corrupt { path: path.to_path_buf(), source };
    let mut channels = ::mcap::read::ChannelAccumulator::default();
    let mut kinds: HashMap<u16, ChannelKind> = HashMap::new();
    let mut past_data_end = false;
    let mut info_index: u64 = 0;
    let mut sample_index: u64 = 0;
    let mut current: Option<Pending> = None;
    let mut done: u64 = 0;

    let options = LinearReaderOptions::default().with_validate_chunk_crcs(true);
    for_each_record(path, input, options, |opcode, data| -> Result<(), E> {
        // The summary section repeats schemas and channels and holds no
        // messages; the first pass has already checked it.
        if past_data_end {
            return Ok(());
        }
        match opcode {
            op::SCHEMA => {
                if let records::Record::Schema { header, data } = ::mcap::parse_record(opcode, data).map_err(corrupt)? {
                    channels.add_schema_from_slice(header, &data).map_err(corrupt)?;
                }
            }
            op::CHANNEL => {
                if let records::Record::Channel(channel) = ::mcap::parse_record(opcode, data).map_err(corrupt)? {
                    channels.add_channel(channel).map_err(corrupt)?;
                }
            }
            op::DATA_END => past_data_end = true,
            op::MESSAGE => {
                let records::Record::Message { header, data } = ::mcap::parse_record(opcode, data).map_err(corrupt)?
                else {
                    return Ok(());
                };
                let kind = match kinds.get(&header.channel_id) {
                    Some(&kind) => kind,
                    None => {
                        let channel = channels.get(header.channel_id).ok_or_else(|| {
                            corrupt(::mcap::McapError::UnknownChannel(header.sequence, header.channel_id))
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
                        let info: InfoMsg = serde_json::from_slice(&data).map_err(|source| McapError::BadMessage {
                            path: path.to_path_buf(),
                            topic: TRAJECTORY_INFO_TOPIC,
                            schema: INFO_SCHEMA_NAME,
                            index,
                            sequence: header.sequence,
                            source,
                        })?;
                        if let Some(pending) = current.take() {
                            each(close(path, pending)?)?;
                            done += 1;
                        }
                        let capacity =
                            usize::try_from(info.sample_count).unwrap_or(usize::MAX).min(PREALLOC_SAMPLES_LIMIT);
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
                            ))
                            .into());
                        };
                        let trajectory = &mut pending.trajectory;
                        if msg.trajectory_id != trajectory.id {
                            return Err(inconsistent(format!(
                                "sample of trajectory {} among the samples of trajectory {}",
                                msg.trajectory_id, trajectory.id
                            ))
                            .into());
                        }
                        let expected_step = trajectory.samples.len() as u64;
                        if msg.step != expected_step {
                            return Err(inconsistent(format!(
                                "trajectory {} has step {} where step {} should be \
                                 (samples missing or out of order)",
                                trajectory.id, msg.step, expected_step
                            ))
                            .into());
                        }
                        trajectory.samples.push(msg.into_sample().map_err(bad_message)?);
                    }
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    if let Some(pending) = current.take() {
        each(close(path, pending)?)?;
        done += 1;
    }
    Ok(done)
}

/// Finishes a trajectory, checking that no samples are missing.
pub(super) fn close(path: &Path, pending: Pending) -> Result<Trajectory, McapError> {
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
pub(super) fn classify(path: &Path, channel: &::mcap::Channel) -> Result<ChannelKind, McapError> {
    let (kind, expected) = match channel.topic.as_str() {
        TRAJECTORY_TOPIC => (ChannelKind::Sample, SAMPLE_SCHEMA_NAME),
        TRAJECTORY_INFO_TOPIC => (ChannelKind::Info, INFO_SCHEMA_NAME),
        _ => return Ok(ChannelKind::Ignored),
    };
    let (schema_name, schema_encoding) =
        channel.schema.as_ref().map(|s| (s.name.as_str(), s.encoding.as_str())).unwrap_or_default();
    if schema_name == expected && schema_encoding == SCHEMA_ENCODING && channel.message_encoding == MESSAGE_ENCODING {
        Ok(kind)
    } else {
        Err(McapError::UnsupportedSchema {
            path: path.to_path_buf(),
            topic: channel.topic.clone(),
            schema_name: schema_name.to_string(),
            encodings: format!("schema encoding `{schema_encoding}`, message encoding `{}`", channel.message_encoding),
            expected,
        })
    }
}
