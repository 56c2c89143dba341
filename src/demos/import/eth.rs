//! ETH/UCY annotations. Two layouts, told apart by the column count of the
//! first data line and kept throughout the file:
//!
//! - `obsmat.txt` of the ETH sets: `frame id x z y vx vz vy` (8 columns,
//!   metres, metres per second; z is height and unused, velocities kept);
//! - the 4-column `frame id x y` files that ETH/UCY conversions (OpenTraj,
//!   Social-GAN) use.
//!
//! Frame numbers count video frames, but only every 6th or 10th frame is
//! annotated, 2.5 times per second. The frame step is therefore detected as
//! the most common difference between consecutive distinct frame numbers,
//! unless set in the options. Rows are ordered by frame, so pedestrians
//! interleave; the assembler groups them.

use std::collections::{BTreeSet, HashMap};
use std::path::Path;

use super::assemble::{Parsed, Row, RowSink, Timing};
use super::error::{ImportError, Stamp};
use super::options::ImportOptions;
use super::text::{Fields, TextSource};
use super::TraceFormat;

/// Column names of the 8-column obsmat layout.
const OBSMAT: [&str; 8] = ["frame", "id", "x", "z", "y", "vx", "vz", "vy"];
/// Column names of the 4-column layout.
const PLAIN: [&str; 4] = ["frame", "id", "x", "y"];

/// Parses an ETH/UCY file from `text`, handing each row to `sink`.
pub(crate) fn parse(
    path: &Path,
    text: &mut TextSource<'_>,
    options: &ImportOptions,
    sink: &mut RowSink<'_>,
) -> Result<Parsed, ImportError> {
    let native = TraceFormat::Eth.native_unit_scale();
    let transform = &options.transform;
    // The layout of the first data line (and that line): a file uses one.
    let mut layout: Option<(&[&str], usize)> = None;
    // Distinct frame numbers, for the frame step (one entry per frame of
    // the recording, not per row).
    let mut frames = BTreeSet::new();
    let ignored = text.for_each_data_line(|line, content| {
        let fields: Vec<&str> = content.split_ascii_whitespace().collect();
        let (names, first_line) = match layout {
            Some(known) => known,
            None => {
                let names: &[&str] = match fields.len() {
                    8 => &OBSMAT,
                    4 => &PLAIN,
                    found => {
                        return Err(ImportError::WrongColumnCount {
                            path: path.to_path_buf(),
                            line,
                            expected: "8 (frame id x z y vx vz vy) or 4 (frame id x y)".into(),
                            found,
                        })
                    }
                };
                *layout.insert((names, line))
            }
        };
        if fields.len() != names.len() {
            return Err(ImportError::WrongColumnCount {
                path: path.to_path_buf(),
                line,
                expected: format!("{} (as on line {first_line})", names.len()),
                found: fields.len(),
            });
        }
        let f = Fields::new(path, line);
        let frame = f.whole(names[0], fields[0])?;
        let id = f.id(names[1], fields[1])?;
        let row = if names.len() == OBSMAT.len() {
            let value = |i: usize| f.real(names[i], fields[i]);
            let [x, z, y, vx, vz, vy] = [value(2)?, value(3)?, value(4)?, value(5)?, value(6)?, value(7)?];
            Row {
                id,
                stamp: Stamp::Frame(frame),
                position: transform.apply_point([x, y], native),
                velocity: Some(transform.apply_vector([vx, vy], native)),
                extra: [z, vz],
                line,
            }
        } else {
            let x = f.real(names[2], fields[2])?;
            let y = f.real(names[3], fields[3])?;
            Row {
                id,
                stamp: Stamp::Frame(frame),
                position: transform.apply_point([x, y], native),
                velocity: None,
                extra: [0.0, 0.0],
                line,
            }
        };
        frames.insert(frame);
        sink(row)
    })?;
    let Some((names, _)) = layout else {
        return Err(ImportError::Empty { path: path.to_path_buf(), detail: "only blank or comment lines" });
    };

    let rate = options.frame_rate_for(TraceFormat::Eth).unwrap_or(super::ETH_FRAME_RATE);
    let step = match options.frame_step {
        Some(step) => i64::from(step),
        None => detect_frame_step(&frames),
    };
    let layout = if names.len() == OBSMAT.len() { format!("obsmat: {}", names.join(" ")) } else { names.join(" ") };
    Ok(Parsed {
        layout,
        lines_ignored: ignored,
        timing: Timing::Frames { rate, step },
        unit_scale: transform.scale_for(native),
    })
}

/// The most common difference between consecutive distinct frame numbers
/// (the smaller one on a tie; 1 when there is a single frame).
fn detect_frame_step(frames: &BTreeSet<i64>) -> i64 {
    let mut counts: HashMap<i64, usize> = HashMap::new();
    let sorted: Vec<i64> = frames.iter().copied().collect();
    for pair in sorted.windows(2) {
        *counts.entry(pair[1] - pair[0]).or_default() += 1;
    }
    counts.into_iter().max_by(|(da, ca), (db, cb)| ca.cmp(cb).then(db.cmp(da))).map_or(1, |(diff, _)| diff)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(list: &[i64]) -> BTreeSet<i64> {
        list.iter().copied().collect()
    }

    #[test]
    fn frame_step_is_the_most_common_difference() {
        assert_eq!(detect_frame_step(&frames(&[0, 10, 20, 30, 50, 56])), 10);
        assert_eq!(detect_frame_step(&frames(&[7])), 1);
        // Tie between 4 and 6: the smaller wins.
        assert_eq!(detect_frame_step(&frames(&[0, 4, 10])), 4);
    }
}
