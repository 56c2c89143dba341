//! Importing, selecting and resampling recorded trajectories: small
//! fixtures for every format and error class, and the real HERMES files
//! when they are present.

use std::path::{Path, PathBuf};

use pedirl::demos::import::{
    import_bytes, import_file, CsvOptions, DuplicatePolicy, ImportError, ImportOptions, ImportReport, OptionsError,
    RepairKind, RepairPolicy, Stamp, TraceFormat, MAX_LINE_BYTES,
};
use pedirl::demos::resample::{resample, ResampleOptions, Smoothing};
use pedirl::trajectory::select::{Aabb, Region, Rejection, TrajectoryFilter};
use pedirl::trajectory::DatasetTransform;
use pedirl::trajectory::{Trajectory, TrajectorySample, TrajectorySet, TrajectorySource};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/import").join(name)
}

fn import(name: &str, format: TraceFormat) -> (TrajectorySet, ImportReport) {
    import_with(name, format, &ImportOptions::default())
}

fn import_with(name: &str, format: TraceFormat, options: &ImportOptions) -> (TrajectorySet, ImportReport) {
    import_file(&fixture(name), format, options).unwrap_or_else(|e| panic!("importing {name} failed: {e}"))
}

/// Imports a malformed fixture and checks that the message names the file
/// and, when given, the line.
fn error_of(name: &str, format: TraceFormat, options: &ImportOptions, line: Option<usize>) -> ImportError {
    let err = match import_file(&fixture(name), format, options) {
        Ok(_) => panic!("{name} imported without error"),
        Err(e) => e,
    };
    let message = err.to_string();
    assert!(message.contains(name), "message does not name the file: {message}");
    if let Some(line) = line {
        assert!(message.contains(&format!("line {line}:")), "message does not name line {line}: {message}");
    }
    err
}

fn assert_close(a: f64, b: f64, tolerance: f64, what: &str) {
    assert!((a - b).abs() <= tolerance, "{what}: {a} vs {b} (tolerance {tolerance})");
}

mod formats {
    use super::*;

    /// `import_bytes` (the fuzz targets' door) gives what `import_file`
    /// gives, results and errors alike, for every fixture and format.
    #[test]
    fn importing_bytes_equals_importing_the_file() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/import");
        let mut compared = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            for format in [TraceFormat::Juelich, TraceFormat::Csv, TraceFormat::Eth] {
                let options = ImportOptions::default();
                let (from_file, from_bytes) =
                    (import_file(&path, format, &options), import_bytes(&path, &bytes, format, &options));
                match (from_file, from_bytes) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "{}", path.display()),
                    (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                    (a, b) => panic!("{}: {a:?} vs {b:?}", path.display()),
                }
                compared += 1;
            }
        }
        assert!(compared >= 60, "only {compared} comparisons");
        // The line limit holds for bytes too.
        let long = vec![b'7'; MAX_LINE_BYTES + 1];
        let err =
            import_bytes(Path::new("long.txt"), &long, TraceFormat::Juelich, &ImportOptions::default()).unwrap_err();
        assert!(matches!(err, ImportError::LineTooLong { line: 1, .. }), "{err:?}");
    }

    #[test]
    fn juelich_repairs_are_counted() {
        let (set, report) = import("juelich_good.txt", TraceFormat::Juelich);
        assert_eq!(report.pedestrians_read, 3);
        assert_eq!(report.samples_read, 10);
        assert_eq!(report.lines_ignored, 4);
        assert_eq!(report.layout, "ID FRAME X Y Z");
        assert_eq!(report.count(RepairKind::DuplicateRemoved), 1);
        let gaps = report.repair(RepairKind::GapInterpolated).unwrap();
        assert_eq!((gaps.count, gaps.samples, gaps.pedestrians.clone()), (1, 2, vec![1]));
        let single = report.repair(RepairKind::SingleSampleDropped).unwrap();
        assert_eq!(single.pedestrians, vec![3]);
        assert_eq!(report.pedestrians_kept, 2);
        assert_eq!(report.samples_kept, 10 - 1 - 1 + 2);
        assert_eq!(set.sample_count(), report.samples_kept);
        assert_eq!(set.frame_rate, Some(16.0));

        let p1 = &set.trajectories[0];
        assert_eq!(p1.id, 1);
        assert_eq!(p1.source.kind, "juelich");
        let times: Vec<f64> = p1.samples.iter().map(|s| s.time * 16.0).collect();
        assert_eq!(times, vec![10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 16.0]);
        // Frame 13 lies a third of the way from frame 12 to frame 15.
        assert_close(p1.samples[3].position[0], 1.005 + 0.005 / 3.0, 1e-12, "x at frame 13");
        assert_close(p1.samples[3].position[1], 4.70, 1e-12, "y at frame 13");
        assert_eq!(set.trajectories[1].len(), 3);
    }

    #[test]
    fn juelich_four_columns() {
        let (set, report) = import("juelich_4col.txt", TraceFormat::Juelich);
        assert_eq!(report.layout, "ID FRAME X Y");
        assert_eq!(set.trajectories.len(), 2);
        assert_eq!(set.trajectories[0].samples[2].position, [0.2, 0.0]);
        assert!(report.repairs.is_empty());
    }

    #[test]
    fn csv_with_time_column_and_interleaved_rows() {
        let (set, report) = import("tracks.csv", TraceFormat::Csv);
        assert_eq!(report.layout, "id,time,x,y");
        assert_eq!(report.lines_ignored, 1);
        assert_eq!((report.pedestrians_read, report.samples_read), (2, 5));
        assert_eq!(set.frame_rate, None);
        let p1 = &set.trajectories[0];
        assert_eq!(p1.samples.iter().map(|s| s.time).collect::<Vec<_>>(), vec![0.0, 0.5, 1.0]);
        assert_eq!(p1.samples[2].position, [1.2, 0.1]);
    }

    #[test]
    fn csv_with_custom_columns_delimiter_and_frames() {
        let options = ImportOptions::default().with_frame_rate(10.0).with_csv(CsvOptions {
            delimiter: ';',
            id: "person".into(),
            frame: "frame_no".into(),
            x: "pos_x".into(),
            y: "pos_y".into(),
            ..CsvOptions::default()
        });
        let (set, report) = import_with("tracks_custom.csv", TraceFormat::Csv, &options);
        assert_eq!(report.layout, "person,frame_no,pos_x,pos_y");
        assert_eq!(set.trajectories[0].id, 7);
        assert_close(set.trajectories[0].samples[2].time, 10.2, 1e-12, "time");
    }

    #[test]
    fn csv_frames_fill_gaps_when_given_a_rate() {
        let options = ImportOptions::default().with_frame_rate(10.0);
        let (set, report) = import_with("frames.csv", TraceFormat::Csv, &options);
        assert_eq!(report.count(RepairKind::GapInterpolated), 1);
        assert_eq!(set.trajectories[0].len(), 4);
        assert_close(set.trajectories[0].samples[2].position[0], 0.2, 1e-12, "x at frame 2");
    }

    #[test]
    fn eth_obsmat_keeps_velocities_and_detects_the_frame_step() {
        let (set, report) = import("eth_obsmat.txt", TraceFormat::Eth);
        assert!(report.layout.starts_with("obsmat"));
        assert_eq!(report.frame_step, Some(6));
        assert_eq!(report.frame_rate, Some(2.5));
        assert_eq!(report.count(RepairKind::GapInterpolated), 1);
        let p1 = &set.trajectories[0];
        assert_eq!(p1.len(), 5);
        assert_close(p1.samples[0].time, 780.0 / 15.0, 1e-9, "time of frame 780");
        assert_close(p1.samples[1].time - p1.samples[0].time, 0.4, 1e-9, "annotation step");
        assert_eq!(p1.samples[0].velocity, Some([1.25, 0.0]));
        assert_close(p1.samples[3].position[0], 2.5, 1e-12, "interpolated x");
        let p2 = &set.trajectories[1];
        assert_eq!(p2.samples[0].position, [8.0, 5.0]);
        assert_eq!(p2.samples[0].velocity, Some([0.0, -1.0]));
    }

    #[test]
    fn eth_four_columns() {
        let (set, report) = import("eth_plain.txt", TraceFormat::Eth);
        assert_eq!(report.layout, "frame id x y");
        assert_eq!(report.frame_step, Some(10));
        assert_eq!(set.trajectories.len(), 2);
        assert_eq!(set.trajectories[0].samples[1].position, [8.0, 3.6]);
        assert_eq!(set.trajectories[0].samples[1].velocity, None);
    }

    #[test]
    fn transform_applies_scale_swap_flip_and_offset() {
        let transform =
            DatasetTransform { unit_scale: Some(0.02), swap_xy: true, flip_x: false, flip_y: true, offset: [1.0, 0.0] };
        let options = ImportOptions::default().with_transform(transform);
        let (set, report) = import_with("juelich_4col.txt", TraceFormat::Juelich, &options);
        assert_eq!(report.unit_scale, 0.02);
        // Pedestrian 1, frame 2: (20, 0) -> (0.4, 0) m -> swap (0, 0.4) -> flip y -> +offset.
        assert_eq!(set.trajectories[0].samples[2].position, [1.0, -0.4]);
    }

    #[test]
    fn options_come_from_toml() {
        let options: ImportOptions = toml::from_str(
            "frame_rate = 25.0\n\
             [transform]\nunit_scale = 0.001\nflip_x = true\n\
             [repair]\nmax_gap_frames = 3\nduplicates = \"error\"\n",
        )
        .unwrap();
        assert_eq!(options.frame_rate, Some(25.0));
        assert_eq!(options.repair.max_gap_frames, 3);
        assert_eq!(options.repair.duplicates, DuplicatePolicy::Error);
        assert!(toml::from_str::<ImportOptions>("framerate = 25.0").is_err());
    }

    #[test]
    fn report_serialises_to_json() {
        let (_, report) = import("juelich_good.txt", TraceFormat::Juelich);
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["format"], "juelich");
        assert_eq!(json["repairs"][0]["kind"], "duplicate_removed");
        assert!(json["repairs"][0]["reason"].as_str().unwrap().contains("exact"));
    }
}

mod errors {
    use super::*;

    fn default() -> ImportOptions {
        ImportOptions::default()
    }

    #[test]
    fn unreadable_file() {
        let err = error_of("no_such_file.txt", TraceFormat::Juelich, &default(), None);
        assert!(matches!(err, ImportError::Io { .. }), "{err}");
    }

    #[test]
    fn empty_comment_only_and_header_only() {
        for (name, format) in [
            ("empty.txt", TraceFormat::Juelich),
            ("comments_only.txt", TraceFormat::Eth),
            ("empty.txt", TraceFormat::Csv),
            ("header_only.csv", TraceFormat::Csv),
        ] {
            let err = error_of(name, format, &default(), None);
            assert!(matches!(err, ImportError::Empty { .. }), "{name}: {err}");
        }
    }

    #[test]
    fn invalid_utf8_names_the_line() {
        let err = error_of("bad_utf8.txt", TraceFormat::Juelich, &default(), Some(3));
        assert!(matches!(err, ImportError::InvalidUtf8 { line: 3, .. }), "{err}");
        let err = error_of("bad_utf8.csv", TraceFormat::Csv, &default(), Some(4));
        assert!(matches!(err, ImportError::InvalidUtf8 { line: 4, .. }), "{err}");
    }

    #[test]
    fn wrong_column_counts() {
        let err = error_of("wrong_columns.txt", TraceFormat::Juelich, &default(), Some(3));
        assert!(matches!(err, ImportError::WrongColumnCount { found: 3, .. }), "{err}");
        let err = error_of("eth_mixed_columns.txt", TraceFormat::Eth, &default(), Some(3));
        assert!(matches!(err, ImportError::WrongColumnCount { found: 4, .. }), "{err}");
        let err = error_of("ragged.csv", TraceFormat::Csv, &default(), Some(3));
        assert!(matches!(err, ImportError::WrongColumnCount { found: 5, .. }), "{err}");
    }

    #[test]
    fn missing_csv_column() {
        let err = error_of("missing_column.csv", TraceFormat::Csv, &default(), Some(1));
        assert!(matches!(&err, ImportError::MissingColumn { column, .. } if column == "y"), "{err}");
    }

    #[test]
    fn bad_fields_name_their_column() {
        let err = error_of("not_numeric.txt", TraceFormat::Juelich, &default(), Some(2));
        assert!(matches!(&err, ImportError::NotNumeric { field, .. } if field == "X"), "{err}");
        let err = error_of("not_finite.txt", TraceFormat::Juelich, &default(), Some(2));
        assert!(matches!(&err, ImportError::NotFinite { field, .. } if field == "Y"), "{err}");
        let err = error_of("frame_not_integer.txt", TraceFormat::Juelich, &default(), Some(2));
        assert!(matches!(&err, ImportError::NotInteger { field, .. } if field == "FRAME"), "{err}");
    }

    #[test]
    fn frames_going_backwards() {
        let err = error_of("backwards.txt", TraceFormat::Juelich, &default(), Some(3));
        assert!(
            matches!(
                err,
                ImportError::FramesBackwards {
                    pedestrian: 1,
                    previous: Stamp::Frame(11),
                    current: Stamp::Frame(9),
                    previous_line: 2,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn duplicates() {
        let err = error_of("conflicting_duplicate.txt", TraceFormat::Juelich, &default(), Some(4));
        assert!(matches!(err, ImportError::ConflictingDuplicate { first_line: 2, pedestrian: 1, .. }), "{err}");
        let strict =
            default().with_repair(RepairPolicy { duplicates: DuplicatePolicy::Error, ..RepairPolicy::default() });
        let err = error_of("juelich_good.txt", TraceFormat::Juelich, &strict, Some(7));
        assert!(matches!(err, ImportError::DuplicateSample { first_line: 6, .. }), "{err}");
    }

    #[test]
    fn gaps_beyond_the_limit() {
        let err = error_of("gap_too_large.txt", TraceFormat::Juelich, &default(), Some(3));
        assert!(
            matches!(
                err,
                ImportError::GapTooLarge { pedestrian: 1, from_frame: 11, to_frame: 21, missing: 9, limit: 8, .. }
            ),
            "{err}"
        );
        let no_repair = default().with_repair(RepairPolicy { max_gap_frames: 0, ..RepairPolicy::default() });
        let err = error_of("juelich_good.txt", TraceFormat::Juelich, &no_repair, Some(9));
        assert!(matches!(err, ImportError::GapTooLarge { missing: 2, .. }), "{err}");
    }

    #[test]
    fn frames_off_the_eth_grid() {
        let err = error_of("eth_off_grid.txt", TraceFormat::Eth, &default(), Some(7));
        assert!(matches!(err, ImportError::OffGrid { frame: 33, step: 10, .. }), "{err}");
    }

    #[test]
    fn implausible_speed_hints_at_units() {
        let err = error_of("speed_in_centimetres.csv", TraceFormat::Csv, &default(), Some(3));
        assert!(matches!(err, ImportError::ImplausibleSpeed { .. }), "{err}");
        assert!(err.to_string().contains("unit scale"));
        // The same file with the right unit imports.
        let options = default().with_unit_scale(0.01);
        assert!(import_file(&fixture("speed_in_centimetres.csv"), TraceFormat::Csv, &options).is_ok());
    }

    #[test]
    fn invalid_options() {
        let err = error_of("frames.csv", TraceFormat::Csv, &default(), None);
        assert!(
            matches!(err, ImportError::InvalidOptions { source: OptionsError::FrameRateRequired { .. }, .. }),
            "{err}"
        );
        let err = error_of("juelich_4col.txt", TraceFormat::Juelich, &default().with_unit_scale(0.0), None);
        assert!(matches!(err, ImportError::InvalidOptions { .. }), "{err}");
        let err = error_of("juelich_4col.txt", TraceFormat::Juelich, &default().with_frame_rate(-1.0), None);
        assert!(matches!(err, ImportError::InvalidOptions { .. }), "{err}");
    }
}

/// The HERMES recordings of the Juelich archive, read from
/// `PEDIRL_HERMES_DIR` (default `../shared/data/hermes` from the package).
mod hermes {
    use super::*;

    use crate::common::{hermes_file, HERMES_BO as BO, HERMES_UO as UO};

    fn load(name: &str) -> Option<(TrajectorySet, ImportReport)> {
        let path = hermes_file(name)?;
        let imported =
            import_file(&path, TraceFormat::Juelich, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        println!("{name}: {}", serde_json::to_string(&imported.1).unwrap_or_default());
        Some(imported)
    }

    /// (min x, max x, min y, max y) over all samples, metres.
    fn extent(set: &TrajectorySet) -> [f64; 4] {
        let mut e = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
        for s in set.trajectories.iter().flat_map(|t| &t.samples) {
            e[0] = e[0].min(s.position[0]);
            e[1] = e[1].max(s.position[0]);
            e[2] = e[2].min(s.position[1]);
            e[3] = e[3].max(s.position[1]);
        }
        e
    }

    /// The README gives extents in whole centimetres.
    fn assert_extent(set: &TrajectorySet, cm: [f64; 4]) {
        let got = extent(set);
        for (g, c) in got.iter().zip(cm) {
            assert_close(*g, c * 0.01, 0.01, "extent");
        }
    }

    fn net_y(t: &Trajectory) -> f64 {
        t.samples[t.len() - 1].position[1] - t.samples[0].position[1]
    }

    #[test]
    fn uo_counts_extent_and_direction() {
        let Some((set, report)) = load(UO) else {
            return;
        };
        assert_eq!((report.pedestrians_read, report.samples_read), (61, 9_712));
        assert_eq!((report.pedestrians_kept, report.samples_kept), (61, 9_712));
        assert!(report.repairs.is_empty(), "{:?}", report.repairs);
        assert_extent(&set, [0.0, 210.0, -617.0, 797.0]);
        assert_close(set.trajectories[0].samples[0].position[1], 7.74, 0.005, "pedestrian 1 start y");
        assert!(set.trajectories.iter().all(|t| net_y(t) < 0.0));
    }

    #[test]
    fn uo_filter_selects_every_walker() {
        let Some((set, _)) = load(UO) else { return };
        let south = TrajectoryFilter::new().towards([0.0, -1.0], 0.9).select(&set).unwrap();
        assert_eq!(south.set.trajectories.len(), 61);
    }

    #[test]
    fn bo_counts_and_extent() {
        let Some((set, report)) = load(BO) else {
            return;
        };
        assert_eq!((report.pedestrians_read, report.samples_read), (118, 18_261));
        assert_eq!((report.pedestrians_kept, report.samples_kept), (118, 18_261));
        assert!(report.repairs.is_empty(), "{:?}", report.repairs);
        assert_extent(&set, [-136.0, 485.0, -715.0, 701.0]);
        let north = set.trajectories.iter().filter(|t| net_y(t) > 0.0).count();
        assert_eq!((north, set.trajectories.len() - north), (61, 57));
    }

    #[test]
    fn bo_filters_select_the_two_flows() {
        let Some((set, _)) = load(BO) else { return };

        let north = TrajectoryFilter::new().towards([0.0, 1.0], 0.7).select(&set).unwrap();
        let south = TrajectoryFilter::new().towards([0.0, -1.0], 0.7).select(&set).unwrap();
        assert_eq!(north.set.trajectories.len(), 61);
        assert_eq!(south.set.trajectories.len(), 57);
        assert_eq!(north.rejected_for(Rejection::Direction), 57);

        // Mean start and end x of each flow, as in the README (cm).
        let mean_x = |s: &TrajectorySet, last: bool| {
            let xs = s.trajectories.iter().map(|t| {
                let i = if last { t.len() - 1 } else { 0 };
                t.samples[i].position[0]
            });
            xs.sum::<f64>() / s.trajectories.len() as f64
        };
        assert_close(mean_x(&north.set, false), 1.93, 0.05, "north start x");
        assert_close(mean_x(&north.set, true), 4.62, 0.05, "north end x");
        assert_close(mean_x(&south.set, false), 1.63, 0.05, "south start x");
        assert_close(mean_x(&south.set, true), -1.08, 0.05, "south end x");
    }

    #[test]
    fn bo_regions_split_the_flows() {
        let Some((set, _)) = load(BO) else { return };
        // Entering from the far negative-y end means walking towards +y.
        let low_end = Region::Box(Aabb { min: [-2.0, -8.0], max: [6.0, -5.0] });
        let from_low = TrajectoryFilter::new().starting_in(low_end).select(&set).unwrap();
        let north = TrajectoryFilter::new().towards([0.0, 1.0], 0.7).select(&from_low.set).unwrap();
        assert_eq!(north.set.trajectories.len(), from_low.set.trajectories.len());
        assert!(from_low.set.trajectories.len() > 40, "{}", from_low.set.trajectories.len());
        assert_eq!(from_low.rejected_total() + from_low.set.trajectories.len(), 118);
    }

    /// Path length of the recorded samples up to time `end`.
    fn length_until(t: &Trajectory, end: f64) -> f64 {
        let covered: Vec<&TrajectorySample> = t.samples.iter().take_while(|s| s.time <= end + 1e-9).collect();
        covered
            .windows(2)
            .map(|w| (w[1].position[0] - w[0].position[0]).hypot(w[1].position[1] - w[0].position[1]))
            .sum()
    }

    #[test]
    fn resampling_keeps_path_length_of_real_walks() {
        for name in [UO, BO] {
            let Some((set, _)) = load(name) else { return };
            // Whole walks at 8 Hz: smoothing, chords and the dropped
            // remainder (< dt) together stay within 2 %.
            let fine = ResampleOptions::new(0.125);
            // At the 0.25 s control step the remainder alone can reach 2 %
            // of a 14 m walk, so compare over the time span covered.
            let control = ResampleOptions::new(0.25);
            let (mut worst_whole, mut worst_covered): (f64, f64) = (0.0, 0.0);
            for t in &set.trajectories {
                let r = resample(t, &fine).unwrap();
                worst_whole = worst_whole.max((r.path_length() / t.path_length() - 1.0).abs());
                let r = resample(t, &control).unwrap();
                assert!(r.samples.windows(2).all(|w| (w[1].time - w[0].time - 0.25).abs() < 1e-9));
                let end = r.samples[r.len() - 1].time;
                assert!(t.samples[t.len() - 1].time - end < 0.25);
                let covered = length_until(t, end);
                worst_covered = worst_covered.max((r.path_length() / covered - 1.0).abs());
            }
            println!(
                "{name}: worst relative path-length change {worst_whole:.4} (whole walk, dt 0.125 s), \
                 {worst_covered:.4} (covered span, dt 0.25 s)"
            );
            assert!(worst_whole < 0.02, "{name}: {worst_whole}");
            assert!(worst_covered < 0.02, "{name}: {worst_covered}");
        }
    }
}

mod resampling {
    use super::*;

    #[test]
    fn straight_line_length_is_exact_with_uneven_input() {
        // Constant speed along a diagonal, sampled at uneven times over 4 s.
        let times =
            [0.0, 0.05, 0.1, 0.2, 0.26, 0.3, 0.41, 0.5, 0.6, 0.75, 0.8, 1.0, 1.5, 2.0, 2.2, 2.5, 3.0, 3.3, 3.5, 4.0];
        let t = Trajectory {
            id: 1,
            samples: times
                .iter()
                .map(|&time| TrajectorySample::at(time, [1.0 + 0.9 * time, -2.0 + 1.2 * time]))
                .collect(),
            source: TrajectorySource::default(),
        };
        for smoothing in [Smoothing::None, Smoothing::default()] {
            let r = resample(&t, &ResampleOptions::new(0.25).with_smoothing(smoothing)).unwrap();
            assert_eq!(r.len(), 17);
            assert_close(r.path_length(), t.path_length(), 1e-9, "path length");
            assert_close(r.path_length(), 1.5 * 4.0, 1e-9, "speed times duration");
            for s in &r.samples {
                let v = s.velocity.unwrap();
                assert_close(v[0], 0.9, 1e-9, "vx");
                assert_close(v[1], 1.2, 1e-9, "vy");
            }
        }
    }
}
