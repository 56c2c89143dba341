//! Reading text a line at a time, and parsing fields with errors that name
//! the file, line and column.

use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::error::ImportError;

/// Lines starting with this (after leading blanks) are comments.
const COMMENT: char = '#';

/// Byte order mark some editors put at the start of UTF-8 files.
const BOM: char = '\u{feff}';
/// [`BOM`] in UTF-8.
const BOM_BYTES: &[u8] = b"\xef\xbb\xbf";

/// Whole numbers above this lose precision as f64, so a frame or id
/// written as a float beyond it cannot be trusted.
const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0; // 2^53

/// Longest line accepted, in bytes (1 MiB). Trace lines are well under a
/// few hundred bytes; a longer one means a binary or damaged file, and
/// stopping there keeps a runaway line (say 2 GB) from being read whole.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Text read a line at a time from a file or from memory, held to
/// [`MAX_LINE_BYTES`] per line as the bytes pass (so a runaway line is
/// never read whole), counting blank and comment lines on the way. Only
/// the current line is held, never the whole text.
pub(crate) struct TextSource<'a> {
    inner: Box<dyn BufRead + 'a>,
    path: PathBuf,
    lines: LineLimit,
    /// Bytes at the front of the inner buffer already checked.
    checked: usize,
    /// The limit's error, when a line exceeded it (the reader then
    /// reports an I/O error, which [`Self::error`] turns back into it).
    failure: Option<ImportError>,
}

impl<'a> TextSource<'a> {
    /// Text from `reader`, named `path` in errors.
    pub(crate) fn new(path: &Path, reader: impl BufRead + 'a) -> Self {
        Self::with_limit(path, reader, MAX_LINE_BYTES)
    }

    /// The file at `path`.
    pub(crate) fn open(path: &Path) -> Result<Self, ImportError> {
        let file = File::open(path).map_err(|source| ImportError::Io { path: path.to_path_buf(), source })?;
        Ok(Self::new(path, BufReader::new(file)))
    }

    fn with_limit(path: &Path, reader: impl BufRead + 'a, limit: usize) -> Self {
        Self {
            inner: Box::new(reader),
            path: path.to_path_buf(),
            lines: LineLimit::new(limit),
            checked: 0,
            failure: None,
        }
    }

    /// The importer's error for an I/O error of this source: the line
    /// limit's, when that is what stopped it.
    pub(crate) fn error(&mut self, source: io::Error) -> ImportError {
        self.failure.take().unwrap_or_else(|| ImportError::Io { path: self.path.clone(), source })
    }

    /// Blank and `#` comment lines passed so far (all of them once the
    /// source is read to its end).
    pub(crate) fn blank_or_comment_lines(&self) -> usize {
        self.lines.ignored + usize::from(self.lines.line_len > 0 && self.lines.blank_or_comment)
    }

    /// Skips a UTF-8 byte order mark at the start.
    pub(crate) fn skip_bom(&mut self) -> Result<(), ImportError> {
        let starts = match self.fill_buf() {
            Ok(chunk) => chunk.starts_with(BOM_BYTES),
            Err(e) => return Err(self.error(e)),
        };
        if starts {
            self.consume(BOM_BYTES.len());
        }
        Ok(())
    }

    /// Calls `f` with (1-based line number, trimmed text) of every data
    /// line: lines split at LF (or CRLF), decoded as UTF-8, blank and `#`
    /// comment lines skipped. Returns how many were skipped.
    pub(crate) fn for_each_data_line(
        &mut self,
        mut f: impl FnMut(usize, &str) -> Result<(), ImportError>,
    ) -> Result<usize, ImportError> {
        let mut raw = Vec::new();
        let mut ignored = 0;
        for number in 1.. {
            raw.clear();
            if self.read_until(b'\n', &mut raw).map_err(|e| self.error(e))? == 0 {
                break;
            }
            let line = raw.strip_suffix(b"\n").unwrap_or(&raw);
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            let text = std::str::from_utf8(line)
                .map_err(|_| ImportError::InvalidUtf8 { path: self.path.clone(), line: number })?;
            let text = if number == 1 { text.trim_start_matches(BOM) } else { text };
            let text = text.trim();
            if text.is_empty() || text.starts_with(COMMENT) {
                ignored += 1;
            } else {
                f(number, text)?;
            }
        }
        Ok(ignored)
    }
}

impl io::Read for TextSource<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(buf.len());
        buf[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for TextSource<'_> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        let chunk = self.inner.fill_buf()?;
        if chunk.len() > self.checked {
            if let Err(e) = self.lines.check(&self.path, &chunk[self.checked..]) {
                self.failure = Some(e);
                return Err(io::Error::new(io::ErrorKind::InvalidData, "line too long"));
            }
            self.checked = chunk.len();
        }
        Ok(chunk)
    }

    fn consume(&mut self, amount: usize) {
        self.inner.consume(amount);
        self.checked = self.checked.saturating_sub(amount);
    }
}

/// Counts line lengths across chunks and stops at the first line over the
/// limit; counts blank and comment lines on the way.
struct LineLimit {
    limit: usize,
    line: usize,
    line_len: usize,
    /// The current line is blank so far, or its first non-blank byte is
    /// the comment mark.
    blank_or_comment: bool,
    /// Only blanks so far on the current line.
    blank: bool,
    /// Finished blank or comment lines.
    ignored: usize,
}

impl LineLimit {
    fn new(limit: usize) -> Self {
        Self { limit, line: 1, line_len: 0, blank_or_comment: true, blank: true, ignored: 0 }
    }

    /// Feeds the next chunk of the text.
    fn check(&mut self, path: &Path, chunk: &[u8]) -> Result<(), ImportError> {
        for &b in chunk {
            if b == b'\n' {
                self.ignored += usize::from(self.blank_or_comment);
                self.line += 1;
                self.line_len = 0;
                self.blank_or_comment = true;
                self.blank = true;
            } else {
                self.line_len += 1;
                // A byte order mark at the start of the text is no content.
                let bom = self.line == 1 && self.line_len <= 3 && BOM_BYTES.get(self.line_len - 1) == Some(&b);
                if self.blank && !bom && !b.is_ascii_whitespace() {
                    self.blank = false;
                    self.blank_or_comment = b == COMMENT as u8;
                }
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

    fn data_lines(bytes: &[u8]) -> Result<(Vec<(usize, String)>, usize), ImportError> {
        let mut lines = Vec::new();
        let ignored = TextSource::new(Path::new("f"), bytes).for_each_data_line(|n, text| {
            lines.push((n, text.to_string()));
            Ok(())
        })?;
        Ok((lines, ignored))
    }

    #[test]
    fn splits_crlf_and_skips_comments_and_blanks() {
        let bytes = b"\xef\xbb\xbf# header\r\n1 2 3 4\r\n\r\n  \n2 3 4 5";
        let (lines, ignored) = data_lines(bytes).unwrap();
        assert_eq!(lines, vec![(2, "1 2 3 4".to_string()), (5, "2 3 4 5".to_string())]);
        assert_eq!(ignored, 3);
        let mut source = TextSource::new(Path::new("f"), &bytes[..]);
        std::io::copy(&mut source, &mut std::io::sink()).unwrap();
        assert_eq!(source.blank_or_comment_lines(), 3, "counted as the bytes pass");
    }

    #[test]
    fn a_line_over_the_limit_is_refused_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("long.txt");
        let mut text = b"1 2 3 4\n".to_vec();
        text.extend(std::iter::repeat_n(b'9', 17));
        text.push(b'\n');
        std::fs::write(&path, &text).unwrap();
        let read = |limit| {
            let file = BufReader::new(File::open(&path).unwrap());
            let mut source = TextSource::with_limit(&path, file, limit);
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut source, &mut bytes).map(|_| bytes).map_err(|e| source.error(e))
        };
        let err = read(16).unwrap_err();
        assert!(matches!(err, ImportError::LineTooLong { line: 2, limit: 16, .. }), "{err:?}");
        assert_eq!(read(17).unwrap(), text);
    }

    #[test]
    fn reports_the_line_of_invalid_utf8() {
        let err = data_lines(b"ok\nbad \xff\n").unwrap_err();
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
