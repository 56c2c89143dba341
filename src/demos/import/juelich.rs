//! PeTrack text files as published by the Juelich pedestrian dynamics data
//! archive: `ID FRAME X Y Z` per line, whitespace separated, `#` comments,
//! positions in centimetres, frames at 16 fps unless told otherwise. The
//! 4-column variant `ID FRAME X Y` (no height) is accepted too; a file uses
//! one of the two throughout.

use std::path::Path;

use super::assemble::{Parsed, Row, RowSink, Timing};
use super::error::{ImportError, Stamp};
use super::options::ImportOptions;
use super::text::{Fields, TextSource};
use super::TraceFormat;

/// Column names, as in the archive's file headers.
const NAMES: [&str; 5] = ["ID", "FRAME", "X", "Y", "Z"];

/// Parses a Juelich file from `text`, handing each row to `sink`.
pub(crate) fn parse(
    path: &Path,
    text: &mut TextSource<'_>,
    options: &ImportOptions,
    sink: &mut RowSink<'_>,
) -> Result<Parsed, ImportError> {
    let native = TraceFormat::Juelich.native_unit_scale();
    let transform = &options.transform;
    // Column count and line of the first data line: a file uses one layout.
    let mut layout: Option<(usize, usize)> = None;
    let ignored = text.for_each_data_line(|line, content| {
        let mut fields = [""; 5];
        let mut count = 0;
        for field in content.split_ascii_whitespace() {
            if count < fields.len() {
                fields[count] = field;
            }
            count += 1;
        }
        let (columns, first_line) = *layout.get_or_insert((count, line));
        if !(4..=5).contains(&columns) {
            return Err(ImportError::WrongColumnCount {
                path: path.to_path_buf(),
                line: first_line,
                expected: "4 (ID FRAME X Y) or 5 (ID FRAME X Y Z)".into(),
                found: columns,
            });
        }
        if count != columns {
            return Err(ImportError::WrongColumnCount {
                path: path.to_path_buf(),
                line,
                expected: format!("{columns} (as on line {first_line})"),
                found: count,
            });
        }
        let f = Fields::new(path, line);
        let id = f.id(NAMES[0], fields[0])?;
        let frame = f.whole(NAMES[1], fields[1])?;
        let x = f.real(NAMES[2], fields[2])?;
        let y = f.real(NAMES[3], fields[3])?;
        // Height is not used, but a non-number there means a broken row.
        let z = if columns == 5 { f.real(NAMES[4], fields[4])? } else { 0.0 };
        sink(Row {
            id,
            stamp: Stamp::Frame(frame),
            position: transform.apply_point([x, y], native),
            velocity: None,
            extra: [z, 0.0],
            line,
        })
    })?;
    let Some((columns, _)) = layout else {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "only blank or comment lines" });
    };

    let rate = options.frame_rate_for(TraceFormat::Juelich).unwrap_or(super::JUELICH_FRAME_RATE);
    let step = i64::from(options.frame_step.unwrap_or(1));
    Ok(Parsed {
        layout: NAMES[..columns].join(" "),
        lines_ignored: ignored,
        timing: Timing::Frames { rate, step },
        unit_scale: transform.scale_for(native),
    })
}
