//! Reading text a line at a time, and parsing fields with errors that name
//! the file, line and column.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::error::ImportError;

/// Lines starting with this (after leading blanks) are comments.
const COMMENT: char = '#';

/// Byte order mark some editors put at the start of UTF-8 files.
const BOM: char = '\u{feff}';

/// Whole numbers above this lose precision as f64, so a frame or id
/// written as a float beyond it cannot be trusted.
const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0; // 2^53

/// Longest line accepted, in bytes (1 MiB). Trace lines are well under a
/// few hundred bytes; a longer one means a binary or damaged file, and
/// stopping there keeps a runaway line (say 2 GB) from being read whole.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Reads the whole file as bytes; decoding happens per line so a stray
/// byte is reported with its line instead of failing the whole file.
/// Stops with [`ImportError::LineTooLong`] as soon as a line exceeds
/// [`MAX_LINE_BYTES`].
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, ImportError> {
    read_bytes_limited(path, MAX_LINE_BYTES)
}

/// [`read_bytes`] with a line limit of `limit` bytes (excluding the LF).
fn read_bytes_limited(path: &Path, limit: usize) -> Result<Vec<u8>, ImportError> {
    let io = |source| ImportError::Io { path: path.to_path_buf(), source };
    let mut reader = BufReader::new(File::open(path).map_err(io)?);
    let mut bytes = Vec::new();
    let mut lines = LineLimit::new(limit);
    loop {
        let chunk = reader.fill_buf().map_err(io)?;
        if chunk.is_empty() {
            return Ok(bytes);
        }
        lines.check(path, chunk)?;
        bytes.extend_from_slice(chunk);
        let used = chunk.len();
        reader.consume(used);
    }
}

/// Checks bytes already in memory against [`MAX_LINE_BYTES`], so that text
/// handed over as bytes is held to the same limit as text read from a file.
pub(crate) fn check_line_lengths(path: &Path, bytes: &[u8]) -> Result<(), ImportError> {
    LineLimit::new(MAX_LINE_BYTES).check(path, bytes)
}

/// Counts line lengths across chunks and stops at the first line over the
/// limit.
struct LineLimit {
    limit: usize,
    line: usize,
    line_len: usize,
}

impl LineLimit {
    fn new(limit: usize) -> Self {
        Self { limit, line: 1, line_len: 0 }
    }

    /// Feeds the next chunk of the file.
    fn check(&mut self, path: &Path, chunk: &[u8]) -> Result<(), ImportError> {
        for &b in chunk {
            if b == b'\n' {
                self.line += 1;
                self.line_len = 0;
            } else {
                self.line_len += 1;
                if self.line_len > self.limit {
                    return Err(ImportError::LineTooLong {
                        path: path.to_path_buf(),
                        line: self.line,
                        limit: self.limit,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The data lines of a whitespace-separated text file.
#[derive(Debug)]
pub(crate) struct DataLines<'a> {
    /// (1-based line number, trimmed text) of every data line.
    pub lines: Vec<(usize, &'a str)>,
    /// Blank and comment lines skipped.
    pub ignored: usize,
}

/// Splits `bytes` into lines (LF or CRLF), decodes each as UTF-8 and skips
/// blank and `#` comment lines.
pub(crate) fn data_lines<'a>(path: &Path, bytes: &'a [u8]) -> Result<DataLines<'a>, ImportError> {
    // A final newline ends the last line rather than starting an empty one.
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut out = DataLines { lines: Vec::new(), ignored: 0 };
    if body.is_empty() {
        return Ok(out);
    }
    for (index, raw) in body.split(|&b| b == b'\n').enumerate() {
        let number = index + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = std::str::from_utf8(raw)
            .map_err(|_| ImportError::InvalidUtf8 { path: path.to_path_buf(), line: number })?;
        let text = if number == 1 { text.trim_start_matches(BOM) } else { text };
        let text = text.trim();
        if text.is_empty() || text.starts_with(COMMENT) {
            out.ignored += 1;
        } else {
            out.lines.push((number, text));
        }
    }
    Ok(out)
}

/// Parses the fields of one line, naming file, line and column in errors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fields<'a> {
    path: &'a Path,
    line: usize,
}

impl<'a> Fields<'a> {
    /// A parser for line `line` of `path`.
    pub(crate) fn new(path: &'a Path, line: usize) -> Self {
        Self { path, line }
    }

    fn path(&self) -> PathBuf {
        self.path.to_path_buf()
    }

    /// A finite real number.
    pub(crate) fn real(&self, field: &str, text: &str) -> Result<f64, ImportError> {
        let value: f64 = text.parse().map_err(|_| ImportError::NotNumeric {
            path: self.path(),
            line: self.line,
            field: field.to_string(),
            text: text.to_string(),
        })?;
        if !value.is_finite() {
            return Err(ImportError::NotFinite {
                path: self.path(),
                line: self.line,
                field: field.to_string(),
                text: text.to_string(),
            });
        }
        Ok(value)
    }

    /// A whole number, written as an integer or as an integral float
    /// (ETH files write frames as `7.8000000e+02`).
    pub(crate) fn whole(&self, field: &str, text: &str) -> Result<i64, ImportError> {
        if let Ok(value) = text.parse::<i64>() {
            return Ok(value);
        }
        let value = self.real(field, text)?;
        if value.fract() != 0.0 || value.abs() > MAX_EXACT_INTEGER {
            return Err(self.not_integer(field, text, "a whole number"));
        }
        // In range and integral, so the conversion is exact.
        Ok(value as i64)
    }

    /// A pedestrian id: a whole number >= 0.
    pub(crate) fn id(&self, field: &str, text: &str) -> Result<u64, ImportError> {
        let value = self.whole(field, text)?;
        u64::try_from(value).map_err(|_| self.not_integer(field, text, "a whole number >= 0"))
    }

    fn not_integer(&self, field: &str, text: &str, expected: &'static str) -> ImportError {
        ImportError::NotInteger {
            path: self.path(),
            line: self.line,
            field: field.to_string(),
            text: text.to_string(),
            expected,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_crlf_and_skips_comments_and_blanks() {
        let bytes = b"\xef\xbb\xbf# header\r\n1 2 3 4\r\n\r\n  \n2 3 4 5";
        let lines = data_lines(Path::new("f"), bytes).unwrap();
        assert_eq!(lines.lines, vec![(2, "1 2 3 4"), (5, "2 3 4 5")]);
        assert_eq!(lines.ignored, 3);
    }

    #[test]
    fn a_line_over_the_limit_is_refused_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("long.txt");
        let mut text = b"1 2 3 4\n".to_vec();
        text.extend(std::iter::repeat_n(b'9', 17));
        text.push(b'\n');
        std::fs::write(&path, &text).unwrap();
        let err = read_bytes_limited(&path, 16).unwrap_err();
        assert!(matches!(err, ImportError::LineTooLong { line: 2, limit: 16, .. }), "{err:?}");
        assert_eq!(read_bytes_limited(&path, 17).unwrap(), text);
    }

    #[test]
    fn reports_the_line_of_invalid_utf8() {
        let err = data_lines(Path::new("f"), b"ok\nbad \xff\n").unwrap_err();
        assert!(matches!(err, ImportError::InvalidUtf8 { line: 2, .. }));
    }

    #[test]
    fn whole_numbers_accept_integral_floats_only() {
        let f = Fields::new(Path::new("f"), 1);
        assert_eq!(f.whole("frame", "7.8000000e+02").unwrap(), 780);
        assert_eq!(f.whole("frame", "-3").unwrap(), -3);
        assert!(matches!(f.whole("frame", "1.5"), Err(ImportError::NotInteger { .. })));
        assert!(matches!(f.id("id", "-1"), Err(ImportError::NotInteger { .. })));
        assert!(matches!(f.real("x", "nan"), Err(ImportError::NotFinite { .. })));
        assert!(matches!(f.real("x", "1,5"), Err(ImportError::NotNumeric { .. })));
    }
}
