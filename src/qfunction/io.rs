//! The Q-function file format (`q.bin`), little-endian, version 1:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PEDIRLQ\0` |
//! | 4 | format version (u32) |
//! | 4 | actions (u32, 81) |
//! | 4 | tilings (u32) |
//! | 4 | state dimensions `d` (u32) |
//! | 4 | table rows `n` (u32) |
//! | 8 | scenario fingerprint (u64) |
//! | 4 d | tile widths (f32) |
//! | 4 n 81 | weights, row-major (f32) |
//! | 8 | CRC-32 (IEEE) of every byte before it, as a u64 |
//!
//! Files are written to a temporary file and renamed into place, so a
//! reader never sees a half-written one.

use std::io::{BufWriter, Write};
use std::path::Path;

use super::{QFunction, QFunctionSpec, QTable, TileCoder};
use crate::actions::NUM_ACTIONS;
use crate::world::state::MAX_STATE_LEN;

const MAGIC: &[u8; 8] = b"PEDIRLQ\0";
const VERSION: u32 = 1;
const HEADER_LEN: usize = 8 + 4 * 5 + 8;
const CHECKSUM_LEN: usize = 8;
/// Weights converted to bytes per write call.
const WRITE_CHUNK: usize = 16 * 1024;
/// Largest Q file read, bytes: the 4 GiB table a scenario may ask for at
/// most (`tile_coding.table_rows`), its header and checksum. A larger file
/// is no pedirl Q-function and is refused before it is read into memory.
pub const MAX_Q_FILE_BYTES: u64 = (4 << 30) + (HEADER_LEN + CHECKSUM_LEN) as u64;

/// Feeds every byte written through a CRC-32 on its way to the file.
struct ChecksummedWriter<W: Write> {
    inner: W,
    crc: crc32fast::Hasher,
}

impl<W: Write> ChecksummedWriter<W> {
    fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.crc.update(bytes);
        self.inner.write_all(bytes)
    }
}

/// Errors reading or writing a Q-function file.
#[derive(Debug, thiserror::Error)]
pub enum QFunctionError {
    /// I/O failure.
    #[error("Q-function file {file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The file is not a pedirl Q-function or is damaged.
    #[error("Q-function file {file}: {reason}")]
    Format {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// The file belongs to another scenario or tile coding.
    #[error("Q-function file {file} does not fit this scenario: {reason}")]
    Mismatch {
        /// The file.
        file: String,
        /// What differs.
        reason: String,
    },
}

impl QFunction {
    /// Writes the Q-function to `path` atomically, streaming the weights
    /// (a 42 MB table is not copied into memory first).
    pub fn save(&self, path: &Path) -> Result<(), QFunctionError> {
        let file = path.display().to_string();
        crate::store::atomic::write_atomically(path, |out| {
            let mut out = ChecksummedWriter { inner: BufWriter::new(out), crc: crc32fast::Hasher::new() };
            out.write_all(MAGIC)?;
            for v in [
                VERSION,
                NUM_ACTIONS as u32,
                self.coder.tilings() as u32,
                self.coder.dims() as u32,
                self.table.rows() as u32,
            ] {
                out.write_all(&v.to_le_bytes())?;
            }
            out.write_all(&self.scenario_fingerprint.to_le_bytes())?;
            let mut chunk = Vec::with_capacity(4 * WRITE_CHUNK);
            for values in [self.coder.widths(), self.table.weights()] {
                for part in values.chunks(WRITE_CHUNK) {
                    chunk.clear();
                    chunk.extend(part.iter().flat_map(|w| w.to_le_bytes()));
                    out.write_all(&chunk)?;
                }
            }
            let checksum = u64::from(out.crc.clone().finalize());
            out.inner.write_all(&checksum.to_le_bytes())?;
            out.inner.flush()
        })
        .map_err(|source| QFunctionError::Io { file, source })
    }

    /// Reads a Q-function written by [`QFunction::save`].
    pub fn load(path: &Path) -> Result<Self, QFunctionError> {
        let file = path.display().to_string();
        let io = |source| QFunctionError::Io { file: file.clone(), source };
        let size = std::fs::metadata(path).map_err(io)?.len();
        if size > MAX_Q_FILE_BYTES {
            return Err(QFunctionError::Format {
                file: file.clone(),
                reason: format!("{size} bytes, more than the largest Q-function ({MAX_Q_FILE_BYTES} bytes)"),
            });
        }
        let bytes = std::fs::read(path).map_err(io)?;
        Self::from_bytes(&bytes, &file)
    }

    /// [`QFunction::load`] for a file already in memory; `file` names it in
    /// errors. Checks magic, version, shape, length and checksum before it
    /// reads a weight.
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Self, QFunctionError> {
        let format = |reason: String| QFunctionError::Format { file: file.to_string(), reason };
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(format("not a pedirl Q-function (wrong magic bytes)".into()));
        }
        if bytes.len() < HEADER_LEN + CHECKSUM_LEN {
            return Err(format(format!("truncated: {} bytes, shorter than the header", bytes.len())));
        }
        let u32_at = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
        let version = u32_at(8);
        if version != VERSION {
            return Err(format(format!("format version {version} is not supported (this build reads {VERSION})")));
        }
        let (actions, tilings, dims, rows) = (u32_at(12), u32_at(16), u32_at(20), u32_at(24));
        if actions as usize != NUM_ACTIONS {
            return Err(format(format!("holds {actions} actions, expected {NUM_ACTIONS}")));
        }
        if dims as usize > MAX_STATE_LEN || tilings == 0 || tilings as usize > super::MAX_TILINGS || rows == 0 {
            return Err(format(format!("implausible shape: {tilings} tilings, {dims} dimensions, {rows} rows")));
        }
        let fingerprint = u64::from_le_bytes(bytes[28..36].try_into().unwrap_or_default());
        let weights_len = rows as usize * NUM_ACTIONS;
        let expected = HEADER_LEN + 4 * dims as usize + 4 * weights_len + CHECKSUM_LEN;
        if bytes.len() != expected {
            return Err(format(format!("truncated or padded: {} bytes, the header implies {expected}", bytes.len())));
        }
        let body_end = expected - CHECKSUM_LEN;
        let stored = u64::from_le_bytes(bytes[body_end..].try_into().unwrap_or_default());
        if u64::from(crc32fast::hash(&bytes[..body_end])) != stored {
            return Err(format("checksum mismatch: the file is corrupt".into()));
        }
        let f32s = |from: usize, count: usize| -> Vec<f32> {
            bytes[from..from + 4 * count]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let widths = f32s(HEADER_LEN, dims as usize);
        if widths.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(format(format!("tile widths must be positive, got {widths:?}")));
        }
        let weights = f32s(HEADER_LEN + 4 * dims as usize, weights_len);
        let table = QTable::from_weights(rows as usize, weights)
            .ok_or_else(|| format("weight count does not match the header".into()))?;
        Ok(QFunction::from_parts(TileCoder::new(tilings as usize, &widths, rows), table, fingerprint))
    }

    /// Reads `path` and checks that it was made for the scenario `spec`
    /// describes (errors name the file).
    pub fn load_fitting(path: &Path, spec: &QFunctionSpec) -> Result<Self, QFunctionError> {
        let q = Self::load(path)?;
        q.check_fits(spec, &path.display().to_string())?;
        Ok(q)
    }

    /// Checks that this Q-function was made for the scenario `spec`
    /// describes.
    pub fn check_fits(&self, spec: &QFunctionSpec, file: &str) -> Result<(), QFunctionError> {
        let mismatch = |reason: String| QFunctionError::Mismatch { file: file.to_string(), reason };
        if self.scenario_fingerprint != spec.scenario_fingerprint {
            return Err(mismatch(format!(
                "it was trained on another scenario (fingerprint {:016x}, this scenario `{}` is {:016x})",
                self.scenario_fingerprint, spec.scenario_name, spec.scenario_fingerprint
            )));
        }
        if self.coder != spec.coder {
            return Err(mismatch("its tile coding differs from the scenario's".into()));
        }
        Ok(())
    }
}

/// A Q-function is the binary half of a run's checkpoint.
impl crate::store::checkpoint::Snapshot for QFunction {
    type Error = QFunctionError;

    fn save_snapshot(&self, path: &Path) -> Result<(), QFunctionError> {
        self.save(path)
    }

    fn load_snapshot(path: &Path) -> Result<Self, QFunctionError> {
        Self::load(path)
    }
}
