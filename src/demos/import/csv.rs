//! CSV files with a header: one row per sample with a pedestrian id, a
//! time (seconds) or frame number, and x, y (metres unless the transform's
//! unit scale says otherwise). Column names and delimiter come from
//! [`CsvOptions`](super::CsvOptions); other columns are ignored. Lines
//! starting with `#` are comments.

use std::path::Path;

use ::csv::{ByteRecord, ErrorKind, ReaderBuilder, Trim};

use super::assemble::{Parsed, Row, RowSink, Timing};
use super::error::{ImportError, Stamp};
use super::options::{ImportOptions, OptionsError};
use super::text::{Fields, TextSource};
use super::TraceFormat;

/// Comment marker at the start of a line.
const COMMENT: u8 = b'#';

/// Which column holds the stamp.
#[derive(Debug, Clone, Copy)]
enum StampColumn {
    Time(usize),
    Frame(usize),
}

/// Parses a CSV file from `text`, handing each row to `sink`.
pub(crate) fn parse(
    path: &Path,
    text: &mut TextSource<'_>,
    options: &ImportOptions,
    sink: &mut RowSink<'_>,
) -> Result<Parsed, ImportError> {
    // The CSV reader would take a byte order mark as part of the first
    // column name.
    text.skip_bom()?;
    let invalid = |source: OptionsError| ImportError::InvalidOptions { path: path.to_path_buf(), source };
    let names = &options.csv;
    let mut reader = ReaderBuilder::new()
        .delimiter(names.delimiter_byte().map_err(invalid)?)
        .has_headers(true)
        .comment(Some(COMMENT))
        .trim(Trim::All)
        .from_reader(&mut *text);

    let headers = match reader.byte_headers() {
        Ok(headers) => headers.clone(),
        Err(e) => return Err(csv_error(path, reader.get_mut(), e)),
    };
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
    let mut rows = 0usize;
    let mut record = ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_error(path, reader.get_mut(), e)),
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
        rows += 1;
        sink(Row {
            id,
            stamp,
            position: transform.apply_point([x, y], native),
            velocity: None,
            extra: [0.0, 0.0],
            line,
        })?;
    }
    drop(reader);
    if rows == 0 {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "header only" });
    }

    let layout = match stamp_col {
        StampColumn::Time(c) | StampColumn::Frame(c) => {
            format!("{},{},{},{}", header[id_col], header[c], header[x_col], header[y_col])
        }
    };
    Ok(Parsed {
        layout,
        // The CSV reader skips blank and comment lines without telling;
        // the source counted them as they passed.
        lines_ignored: text.blank_or_comment_lines(),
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

/// Maps a CSV reader error to the importer's error classes (an I/O error
/// of `text`: its own error, e.g. a line over the limit).
fn csv_error(path: &Path, text: &mut TextSource<'_>, error: ::csv::Error) -> ImportError {
    if let ErrorKind::Io(source) = error.kind() {
        return text.error(std::io::Error::new(source.kind(), source.to_string()));
    }
    let line = error.position().map_or(0, |p| p.line() as usize);
    if let ErrorKind::UnequalLengths { expected_len, len, .. } = error.kind() {
        return ImportError::WrongColumnCount {
            path: path.to_path_buf(),
            line,
            expected: format!("{expected_len} (as in the header)"),
            found: usize::try_from(*len).unwrap_or(usize::MAX),
        };
    }
    ImportError::Csv { path: path.to_path_buf(), line, source: error }
}
