//! CSV files with a header: one row per sample with a pedestrian id, a
//! time (seconds) or frame number, and x, y (metres unless the transform's
//! unit scale says otherwise). Column names and delimiter come from
//! [`CsvOptions`](super::CsvOptions); other columns are ignored. Lines
//! starting with `#` are comments.

use std::path::Path;

use ::csv::{ByteRecord, ErrorKind, ReaderBuilder, Trim};

use super::assemble::{Parsed, Row, Timing};
use super::error::{ImportError, Stamp};
use super::options::{ImportOptions, OptionsError};
use super::text::Fields;
use super::TraceFormat;

/// Comment marker at the start of a line.
const COMMENT: u8 = b'#';

/// UTF-8 byte order mark, which the CSV reader would take as part of the
/// first column name.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// Which column holds the stamp.
#[derive(Debug, Clone, Copy)]
enum StampColumn {
    Time(usize),
    Frame(usize),
}

/// Parses a CSV file already read into `bytes`.
pub(crate) fn parse(path: &Path, bytes: &[u8], options: &ImportOptions) -> Result<Parsed, ImportError> {
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    let invalid = |source: OptionsError| ImportError::InvalidOptions { path: path.to_path_buf(), source };
    let names = &options.csv;
    let mut reader = ReaderBuilder::new()
        .delimiter(names.delimiter_byte().map_err(invalid)?)
        .has_headers(true)
        .comment(Some(COMMENT))
        .trim(Trim::All)
        .from_reader(bytes);

    let headers = reader.byte_headers().map_err(|e| csv_error(path, e))?.clone();
    let header_line = headers.position().map_or(1, |p| p.line() as usize);
    if headers.is_empty() {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "empty file" });
    }
    let header = decode(path, header_line, &headers)?;
    // A repeated name would make `find` silently pick the first of two
    // columns that may hold different data.
    for (second, name) in header.iter().enumerate() {
        if name.is_empty() {
            continue;
        }
        if let Some(first) = header[..second].iter().position(|h| h.eq_ignore_ascii_case(name)) {
            return Err(ImportError::RepeatedColumn {
                path: path.to_path_buf(),
                line: header_line,
                column: name.clone(),
                first: first + 1,
                second: second + 1,
            });
        }
    }
    let find = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name.trim()));
    let missing = |column: String| ImportError::MissingColumn {
        path: path.to_path_buf(),
        line: header_line,
        column,
        header: header.join(","),
    };
    let id_col = find(&names.id).ok_or_else(|| missing(names.id.clone()))?;
    let x_col = find(&names.x).ok_or_else(|| missing(names.x.clone()))?;
    let y_col = find(&names.y).ok_or_else(|| missing(names.y.clone()))?;
    let stamp_col = match (find(&names.time), find(&names.frame)) {
        (Some(t), _) => StampColumn::Time(t),
        (None, Some(f)) => StampColumn::Frame(f),
        (None, None) => return Err(missing(format!("{} or {}", names.time, names.frame))),
    };
    let timing = match stamp_col {
        StampColumn::Time(_) => Timing::Seconds,
        StampColumn::Frame(_) => Timing::Frames {
            rate: options
                .frame_rate
                .ok_or_else(|| invalid(OptionsError::FrameRateRequired { column: names.frame.clone() }))?,
            step: i64::from(options.frame_step.unwrap_or(1)),
        },
    };

    let native = TraceFormat::Csv.native_unit_scale();
    let transform = &options.transform;
    let mut rows = Vec::new();
    let mut record = ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, e)),
        }
        let line = record.position().map_or(0, |p| p.line() as usize);
        let fields = decode(path, line, &record)?;
        let f = Fields::new(path, line);
        let id = f.id(&header[id_col], &fields[id_col])?;
        let stamp = match stamp_col {
            StampColumn::Time(c) => Stamp::Time(f.real(&header[c], &fields[c])?),
            StampColumn::Frame(c) => Stamp::Frame(f.whole(&header[c], &fields[c])?),
        };
        let x = f.real(&header[x_col], &fields[x_col])?;
        let y = f.real(&header[y_col], &fields[y_col])?;
        rows.push(Row {
            id,
            stamp,
            position: transform.apply_point([x, y], native),
            velocity: None,
            extra: [0.0, 0.0],
            line,
        });
    }
    if rows.is_empty() {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "header only" });
    }

    let layout = match stamp_col {
        StampColumn::Time(c) | StampColumn::Frame(c) => {
            format!("{},{},{},{}", header[id_col], header[c], header[x_col], header[y_col])
        }
    };
    Ok(Parsed {
        rows,
        layout,
        lines_ignored: count_ignored_lines(bytes),
        timing,
        unit_scale: transform.scale_for(native),
    })
}

/// Decodes every field of a record as UTF-8.
fn decode(path: &Path, line: usize, record: &ByteRecord) -> Result<Vec<String>, ImportError> {
    record
        .iter()
        .map(|field| {
            std::str::from_utf8(field)
                .map(str::to_string)
                .map_err(|_| ImportError::InvalidUtf8 { path: path.to_path_buf(), line })
        })
        .collect()
}

/// Maps a CSV reader error to the importer's error classes.
fn csv_error(path: &Path, error: ::csv::Error) -> ImportError {
    let line = error.position().map_or(0, |p| p.line() as usize);
    if let ErrorKind::UnequalLengths { expected_len, len, .. } = error.kind() {
        return ImportError::WrongColumnCount {
            path: path.to_path_buf(),
            line,
            expected: format!("{expected_len} (as in the header)"),
            found: usize::try_from(*len).unwrap_or(usize::MAX),
        };
    }
    // The reader reads from memory, so it has no I/O errors to report.
    ImportError::Csv { path: path.to_path_buf(), line, source: error }
}

/// Blank and comment lines, which the CSV reader skips without telling.
fn count_ignored_lines(bytes: &[u8]) -> usize {
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    body.split(|&b| b == b'\n')
        .filter(|line| {
            let trimmed = line.trim_ascii();
            trimmed.is_empty() || trimmed.first() == Some(&COMMENT)
        })
        .count()
}
