//! PeTrack text files as published by the Juelich pedestrian dynamics data
//! archive: `ID FRAME X Y Z` per line, whitespace separated, `#` comments,
//! positions in centimetres, frames at 16 fps unless told otherwise. The
//! 4-column variant `ID FRAME X Y` (no height) is accepted too; a file uses
//! one of the two throughout.

use std::path::Path;

use super::assemble::{Parsed, Row, Timing};
use super::error::{ImportError, Stamp};
use super::options::ImportOptions;
use super::text::{data_lines, Fields};
use super::TraceFormat;

/// Column names, as in the archive's file headers.
const NAMES: [&str; 5] = ["ID", "FRAME", "X", "Y", "Z"];

/// Parses a Juelich file already read into `bytes`.
pub(crate) fn parse(path: &Path, bytes: &[u8], options: &ImportOptions) -> Result<Parsed, ImportError> {
    let text = data_lines(path, bytes)?;
    let Some(&(first_line, first)) = text.lines.first() else {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "only blank or comment lines" });
    };
    let columns = first.split_ascii_whitespace().count();
    if !(4..=5).contains(&columns) {
        return Err(ImportError::WrongColumnCount {
            path: path.to_path_buf(),
            line: first_line,
            expected: "4 (ID FRAME X Y) or 5 (ID FRAME X Y Z)".into(),
            found: columns,
        });
    }

    let native = TraceFormat::Juelich.native_unit_scale();
    let transform = &options.transform;
    let mut rows = Vec::with_capacity(text.lines.len());
    for &(line, content) in &text.lines {
        let fields: Vec<&str> = content.split_ascii_whitespace().collect();
        if fields.len() != columns {
            return Err(ImportError::WrongColumnCount {
                path: path.to_path_buf(),
                line,
                expected: format!("{columns} (as on line {first_line})"),
                found: fields.len(),
            });
        }
        let f = Fields::new(path, line);
        let id = f.id(NAMES[0], fields[0])?;
        let frame = f.whole(NAMES[1], fields[1])?;
        let x = f.real(NAMES[2], fields[2])?;
        let y = f.real(NAMES[3], fields[3])?;
        // Height is not used, but a non-number there means a broken row.
        let z = match fields.get(4) {
            Some(text) => f.real(NAMES[4], text)?,
            None => 0.0,
        };
        rows.push(Row {
            id,
            stamp: Stamp::Frame(frame),
            position: transform.apply_point([x, y], native),
            velocity: None,
            extra: [z, 0.0],
            line,
        });
    }

    let rate = options.frame_rate_for(TraceFormat::Juelich).unwrap_or(super::JUELICH_FRAME_RATE);
    let step = i64::from(options.frame_step.unwrap_or(1));
    Ok(Parsed {
        rows,
        layout: NAMES[..columns].join(" "),
        lines_ignored: text.ignored,
        timing: Timing::Frames { rate, step },
        unit_scale: transform.scale_for(native),
    })
}
