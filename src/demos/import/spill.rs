//! The rows of a whole file in (pedestrian slot, line) order with bounded
//! memory: an external merge sort.
//!
//! Rows arrive in file order, with pedestrians interleaved (ETH files are
//! ordered by frame). They collect in a buffer of at most
//! [`SpillOptions::buffer_rows`]; a full buffer is sorted and written as one
//! sorted run to an anonymous temporary file, and at the end the runs (and
//! what is left in the buffer) are merged back by a k-way merge, which
//! yields each pedestrian's rows together and in file order.
//!
//! Written here rather than with an external-sort crate because the rows
//! are pushed by the parsers through a fallible callback (an error must
//! stop the read at once), where the crates (`extsort`) pull from an
//! infallible iterator and keep their runs as named files in a folder,
//! which a killed process leaves behind. The runs here are
//! `tempfile::tempfile_in` files: unlinked from the start (`O_TMPFILE` on
//! Linux), so the operating system removes them on every exit, a panic or
//! a kill included; the merge is `std`'s `BinaryHeap`.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use super::assemble::Row;
use super::error::Stamp;

/// Rows held in memory before they are sorted and spilled: 64 MiB of rows
/// (96 bytes each), small beside what an import of a large file held
/// before (4.4 GB for 20 million rows) and large enough that files of a
/// few hundred thousand rows (every shared recording) never touch the disk.
pub const DEFAULT_SPILL_BUFFER_ROWS: usize = (64 << 20) / std::mem::size_of::<Record>();

/// Sorted runs merged at once; more are first merged into one run. Each
/// open run costs a read buffer and a file descriptor, and 64 stay far
/// below the usual limit of 1,024 descriptors.
pub const MAX_MERGE_RUNS: usize = 64;

/// Read and write buffer of one run file: large enough for sequential
/// disk transfers, small enough that [`MAX_MERGE_RUNS`] of them are 4 MiB.
const RUN_BUFFER_BYTES: usize = 64 << 10;

/// Where and how much a streamed import spills.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpillOptions {
    /// Folder of the temporary run files; the system's temporary folder
    /// when `None`. `pedirl import` puts them beside its output, which is
    /// on a disk that takes the output (the temporary folder may be a
    /// `tmpfs`, i.e. memory).
    pub dir: Option<PathBuf>,
    /// Rows held in memory before a sorted run is spilled (at least 1).
    /// Tests make it tiny to exercise the spill and the merge.
    pub buffer_rows: usize,
}

impl Default for SpillOptions {
    fn default() -> Self {
        Self { dir: None, buffer_rows: DEFAULT_SPILL_BUFFER_ROWS }
    }
}

impl SpillOptions {
    /// The folder the run files go to.
    pub(crate) fn folder(&self) -> PathBuf {
        self.dir.clone().unwrap_or_else(std::env::temp_dir)
    }
}

/// A row and the slot of its pedestrian (order of first appearance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Record {
    /// The pedestrian's slot.
    pub slot: u32,
    /// The row.
    pub row: Row,
}

impl Record {
    /// Sort key: pedestrian slot, then line (lines are unique in a file).
    fn key(&self) -> (u32, usize) {
        (self.slot, self.row.line)
    }
}

/// Bytes of the longest encoded record: slot 4, id 8, line 8, stamp 1 + 8,
/// position 16, velocity 1 + 16, extra 16.
const MAX_RECORD_BYTES: usize = 78;
const STAMP_FRAME: u8 = 0;
const STAMP_TIME: u8 = 1;
const NO_VELOCITY: u8 = 0;
const VELOCITY: u8 = 1;

/// Writes `record` compactly (little-endian, no padding; floats by their
/// bits, so every value comes back bit for bit).
fn encode(record: &Record, out: &mut impl Write) -> io::Result<()> {
    let mut buf = [0u8; MAX_RECORD_BYTES];
    let mut at = 0;
    let mut put = |bytes: &[u8]| {
        buf[at..at + bytes.len()].copy_from_slice(bytes);
        at += bytes.len();
    };
    let row = &record.row;
    put(&record.slot.to_le_bytes());
    put(&row.id.to_le_bytes());
    put(&(row.line as u64).to_le_bytes());
    match row.stamp {
        Stamp::Frame(frame) => {
            put(&[STAMP_FRAME]);
            put(&frame.to_le_bytes());
        }
        Stamp::Time(time) => {
            put(&[STAMP_TIME]);
            put(&time.to_bits().to_le_bytes());
        }
    }
    for v in row.position {
        put(&v.to_bits().to_le_bytes());
    }
    match row.velocity {
        None => put(&[NO_VELOCITY]),
        Some(velocity) => {
            put(&[VELOCITY]);
            for v in velocity {
                put(&v.to_bits().to_le_bytes());
            }
        }
    }
    for v in row.extra {
        put(&v.to_bits().to_le_bytes());
    }
    out.write_all(&buf[..at])
}

/// Reads back one record [`encode`] wrote.
fn decode(input: &mut impl Read) -> io::Result<Record> {
    fn u64_of(input: &mut impl Read) -> io::Result<u64> {
        let mut b = [0u8; 8];
        input.read_exact(&mut b)?;
        Ok(u64::from_le_bytes(b))
    }
    fn f64_of(input: &mut impl Read) -> io::Result<f64> {
        u64_of(input).map(f64::from_bits)
    }
    fn byte_of(input: &mut impl Read) -> io::Result<u8> {
        let mut b = [0u8; 1];
        input.read_exact(&mut b)?;
        Ok(b[0])
    }
    let damaged = |what: &str| io::Error::new(io::ErrorKind::InvalidData, format!("damaged sort file: {what}"));
    let mut slot = [0u8; 4];
    input.read_exact(&mut slot)?;
    let id = u64_of(input)?;
    let line = usize::try_from(u64_of(input)?).map_err(|_| damaged("line number"))?;
    let stamp = match byte_of(input)? {
        STAMP_FRAME => Stamp::Frame(u64_of(input)? as i64),
        STAMP_TIME => Stamp::Time(f64_of(input)?),
        _ => return Err(damaged("stamp kind")),
    };
    let position = [f64_of(input)?, f64_of(input)?];
    let velocity = match byte_of(input)? {
        NO_VELOCITY => None,
        VELOCITY => Some([f64_of(input)?, f64_of(input)?]),
        _ => return Err(damaged("velocity flag")),
    };
    let extra = [f64_of(input)?, f64_of(input)?];
    Ok(Record { slot: u32::from_le_bytes(slot), row: Row { id, stamp, position, velocity, extra, line } })
}

/// A sorted run in a temporary file and how many records it holds.
struct FileRun {
    file: File,
    len: u64,
}

/// Collects records and spills sorted runs (see the module comment).
pub(crate) struct Spiller {
    dir: PathBuf,
    buffer_rows: usize,
    buffer: Vec<Record>,
    runs: Vec<FileRun>,
    /// Run files written in all, merged ones included.
    runs_written: usize,
}

impl Spiller {
    /// An empty sorter spilling into `options`' folder.
    pub(crate) fn new(options: &SpillOptions) -> Self {
        Self {
            dir: options.folder(),
            buffer_rows: options.buffer_rows.max(1),
            buffer: Vec::new(),
            runs: Vec::new(),
            runs_written: 0,
        }
    }

    /// The folder the runs go to (named in errors).
    pub(crate) fn dir(&self) -> &Path {
        &self.dir
    }

    /// Adds a record; spills the buffer when it is full.
    pub(crate) fn push(&mut self, record: Record) -> io::Result<()> {
        if self.buffer.len() == self.buffer.capacity() {
            // Grow by doubling, but never past the budget (a doubling
            // from just below it would almost double the memory).
            let room = self.buffer_rows.saturating_sub(self.buffer.len()).max(1);
            self.buffer.reserve_exact(self.buffer.capacity().max(1).min(room));
        }
        self.buffer.push(record);
        if self.buffer.len() >= self.buffer_rows {
            self.spill()?;
        }
        Ok(())
    }

    /// Sorts the buffer into a new run file; merges the runs into one when
    /// there are [`MAX_MERGE_RUNS`] of them.
    fn spill(&mut self) -> io::Result<()> {
        self.buffer.sort_by_key(Record::key);
        let mut out = self.new_run_writer()?;
        for record in &self.buffer {
            encode(record, &mut out)?;
        }
        let len = self.buffer.len() as u64;
        self.buffer.clear();
        self.runs.push(finish_run(out, len)?);
        if self.runs.len() >= MAX_MERGE_RUNS {
            let runs = std::mem::take(&mut self.runs);
            let mut merge = Merge::new(runs.into_iter().map(Run::file).collect::<io::Result<_>>()?)?;
            let mut out = self.new_run_writer()?;
            let mut len = 0;
            while let Some(record) = merge.next_record()? {
                encode(&record, &mut out)?;
                len += 1;
            }
            self.runs.push(finish_run(out, len)?);
        }
        Ok(())
    }

    fn new_run_writer(&mut self) -> io::Result<BufWriter<File>> {
        self.runs_written += 1;
        Ok(BufWriter::with_capacity(RUN_BUFFER_BYTES, tempfile::tempfile_in(&self.dir)?))
    }

    /// Run files written so far.
    #[cfg(test)]
    pub(crate) fn runs_written(&self) -> usize {
        self.runs_written
    }

    /// Every record pushed, by (slot, line).
    pub(crate) fn into_sorted(mut self) -> io::Result<Merge> {
        self.buffer.sort_by_key(Record::key);
        if !self.runs.is_empty() {
            // The rest after the last spill is merged from memory; the
            // buffer's free part would only stand beside the pedestrian
            // being built.
            self.buffer.shrink_to_fit();
        }
        let memory = Run::Memory(std::mem::take(&mut self.buffer).into_iter());
        let mut runs: Vec<Run> = self.runs.into_iter().map(Run::file).collect::<io::Result<_>>()?;
        runs.push(memory);
        Merge::new(runs)
    }
}

/// Flushes a run and rewinds it for reading.
fn finish_run(out: BufWriter<File>, len: u64) -> io::Result<FileRun> {
    let mut file = out.into_inner().map_err(io::IntoInnerError::into_error)?;
    file.rewind()?;
    Ok(FileRun { file, len })
}

/// One sorted run being merged.
enum Run {
    /// The last, unspilled buffer.
    Memory(std::vec::IntoIter<Record>),
    /// A run file and the records left in it.
    File { input: BufReader<File>, left: u64 },
}

impl Run {
    fn file(run: FileRun) -> io::Result<Run> {
        Ok(Run::File { input: BufReader::with_capacity(RUN_BUFFER_BYTES, run.file), left: run.len })
    }

    fn next_record(&mut self) -> io::Result<Option<Record>> {
        match self {
            Run::Memory(records) => Ok(records.next()),
            Run::File { left: 0, .. } => Ok(None),
            Run::File { input, left } => {
                *left -= 1;
                decode(input).map(Some)
            }
        }
    }
}

/// The k-way merge of sorted runs: yields every record by (slot, line).
pub(crate) struct Merge {
    runs: Vec<Run>,
    /// Each run's next record, taken out of the run.
    heads: Vec<Option<Record>>,
    /// The heads' keys, smallest first, with the run they came from.
    heap: BinaryHeap<Reverse<((u32, usize), usize)>>,
}

impl Merge {
    fn new(mut runs: Vec<Run>) -> io::Result<Self> {
        let mut heads = Vec::with_capacity(runs.len());
        let mut heap = BinaryHeap::with_capacity(runs.len());
        for (i, run) in runs.iter_mut().enumerate() {
            let head = run.next_record()?;
            if let Some(record) = &head {
                heap.push(Reverse((record.key(), i)));
            }
            heads.push(head);
        }
        Ok(Self { runs, heads, heap })
    }

    /// The next record, or `None` when every run is exhausted.
    pub(crate) fn next_record(&mut self) -> io::Result<Option<Record>> {
        let Some(Reverse((_, i))) = self.heap.pop() else {
            return Ok(None);
        };
        let next = self.runs[i].next_record()?;
        if let Some(record) = &next {
            self.heap.push(Reverse((record.key(), i)));
        }
        Ok(std::mem::replace(&mut self.heads[i], next))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn record(rng: &mut impl Rng, line: usize) -> Record {
        let stamp = if rng.random() { Stamp::Frame(rng.random()) } else { Stamp::Time(f64::from_bits(rng.random())) };
        Record {
            slot: rng.random_range(0..20),
            row: Row {
                id: rng.random(),
                stamp,
                position: [f64::from_bits(rng.random()), -0.0],
                velocity: rng.random::<bool>().then(|| [f64::from_bits(rng.random()), 1.5]),
                extra: [f64::from_bits(rng.random()), 0.0],
                line,
            },
        }
    }

    fn same_bits(a: &Record, b: &Record) -> bool {
        let bits = |r: &Record| {
            let row = &r.row;
            let stamp = match row.stamp {
                Stamp::Frame(f) => (0, f as u64),
                Stamp::Time(t) => (1, t.to_bits()),
            };
            (
                r.slot,
                row.id,
                row.line,
                stamp,
                row.position.map(f64::to_bits),
                row.velocity.map(|v| v.map(f64::to_bits)),
                row.extra.map(f64::to_bits),
            )
        };
        bits(a) == bits(b)
    }

    #[test]
    fn records_round_trip_bit_for_bit() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let records: Vec<Record> = (0..1_000).map(|line| record(&mut rng, line)).collect();
        let mut bytes = Vec::new();
        for r in &records {
            encode(r, &mut bytes).unwrap();
        }
        let mut input = bytes.as_slice();
        for r in &records {
            assert!(same_bits(&decode(&mut input).unwrap(), r));
        }
        assert!(input.is_empty());
    }

    #[test]
    fn every_budget_yields_the_records_by_slot_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        // 700 records: with 3 rows a run, more than MAX_MERGE_RUNS runs, so
        // the intermediate merge runs too.
        let records: Vec<Record> = (0..700).map(|line| record(&mut rng, line)).collect();
        let mut expected = records.clone();
        expected.sort_by_key(Record::key);
        for buffer_rows in [1, 3, 64, 10_000] {
            let mut spiller = Spiller::new(&SpillOptions { dir: Some(dir.path().to_path_buf()), buffer_rows });
            for r in &records {
                spiller.push(*r).unwrap();
            }
            let spilled = spiller.runs_written();
            assert_eq!(spilled > 0, buffer_rows < records.len(), "budget {buffer_rows}");
            let mut merge = spiller.into_sorted().unwrap();
            let mut got = Vec::new();
            while let Some(r) = merge.next_record().unwrap() {
                got.push(r);
            }
            assert_eq!(got.len(), expected.len());
            assert!(got.iter().zip(&expected).all(|(a, b)| same_bits(a, b)), "budget {buffer_rows}");
        }
        // Anonymous files: nothing ever appears in the folder.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
