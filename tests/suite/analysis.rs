//! The analysis code against peers: Procrustes disparities computed once
//! with scipy.spatial.procrustes by tests/peer/procrustes_reference.py
//! (tests/fixtures/analysis/procrustes_scipy.json), and individual speeds
//! computed once with PedPy by tests/peer/pedpy_speed_reference.py
//! (tests/fixtures/analysis/pedpy_speed.json).

use crate::common;

use pedirl::analysis::metrics::{individual_speeds, windowed_speeds};
use pedirl::analysis::procrustes;
use pedirl::demos::import::{import_file, ImportOptions, TraceFormat};
use serde::Deserialize;

/// Agreement required with scipy's values.
const TOLERANCE: f64 = 1e-9;

#[derive(Deserialize)]
struct Case {
    name: String,
    a: Vec<[f64; 2]>,
    b: Vec<[f64; 2]>,
    disparity: f64,
}

#[derive(Deserialize)]
struct Reference {
    cases: Vec<Case>,
}

fn reference() -> Reference {
    let path = common::fixture("analysis/procrustes_scipy.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("valid reference file")
}

#[test]
fn disparities_match_scipy_with_reflection_allowed() {
    let reference = reference();
    assert!(reference.cases.len() >= 5, "a handful of cases");
    for case in &reference.cases {
        let fit = procrustes(&case.a, &case.b, true).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        assert!(
            (fit.disparity - case.disparity).abs() < TOLERANCE,
            "{}: pedirl {} vs scipy {}",
            case.name,
            fit.disparity,
            case.disparity
        );
    }
}

#[test]
fn without_reflection_only_the_mirrored_case_differs() {
    for case in &reference().cases {
        let fit = procrustes(&case.a, &case.b, false).unwrap();
        if case.name == "quad_vs_mirrored" {
            assert!(fit.disparity > 0.05, "{}: {}", case.name, fit.disparity);
        } else {
            // No reflection can only fit worse, never better.
            assert!(fit.disparity >= case.disparity - TOLERANCE, "{}", case.name);
        }
    }
}

/// Agreement required with PedPy's speeds, m/s.
const SPEED_TOLERANCE: f64 = 1e-9;

#[derive(Deserialize)]
struct SpeedCase {
    frame_step: usize,
    /// `[id, frame, speed]`, sorted by id and frame.
    speeds: Vec<(u64, i64, f64)>,
}

#[derive(Deserialize)]
struct SpeedReference {
    pedpy: String,
    trajectories: String,
    frame_rate: f64,
    cases: Vec<SpeedCase>,
}

fn speed_reference() -> SpeedReference {
    let path = common::fixture("analysis/pedpy_speed.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("valid reference file")
}

/// The fixture's trajectories read by pedirl's own Juelich importer
/// (centimetres, 16 fps), as `pedirl import` reads a recording.
fn speed_trajectories(reference: &SpeedReference) -> pedirl::trajectory::TrajectorySet {
    let path = common::fixture(&format!("analysis/{}", reference.trajectories));
    let (set, report) = import_file(&path, TraceFormat::Juelich, &ImportOptions::default()).unwrap();
    assert_eq!(report.repairs.len(), 0, "the fixture needs no repair: {report:?}");
    set
}

/// pedirl's speeds of `case` as `[id, frame, speed]`, frames from the
/// sample times.
fn pedirl_speeds(set: &pedirl::trajectory::TrajectorySet, frame_step: usize, rate: f64) -> Vec<(u64, i64, f64)> {
    let mut out = Vec::new();
    for t in &set.trajectories {
        let speeds = individual_speeds(t, frame_step).unwrap();
        // Values belong to samples frame_step .. len - frame_step.
        for (k, v) in speeds.into_iter().enumerate() {
            let time = t.samples[k + frame_step].time;
            out.push((t.id, (time * rate).round() as i64, v));
        }
    }
    out.sort_by_key(|&(id, frame, _)| (id, frame));
    out
}

#[test]
fn individual_speeds_match_pedpy() {
    let reference = speed_reference();
    assert_eq!(reference.pedpy, "1.5.1");
    let set = speed_trajectories(&reference);
    assert!(set.trajectories.len() >= 4 && reference.cases.len() >= 3, "a handful of walkers and frame steps");
    for case in &reference.cases {
        let ours = pedirl_speeds(&set, case.frame_step, reference.frame_rate);
        assert_eq!(ours.len(), case.speeds.len(), "frame step {}: as many speeds as PedPy", case.frame_step);
        let mut worst = 0.0_f64;
        for (&(id, frame, v), &(pid, pframe, pv)) in ours.iter().zip(&case.speeds) {
            assert_eq!((id, frame), (pid, pframe), "frame step {}: the same samples have a speed", case.frame_step);
            worst = worst.max((v - pv).abs());
        }
        println!(
            "frame step {}: {} speeds, largest difference from PedPy {worst:.3e} m/s",
            case.frame_step,
            ours.len()
        );
        assert!(worst < SPEED_TOLERANCE, "frame step {}: pedirl differs from PedPy by {worst}", case.frame_step);
    }
}

#[test]
fn the_default_one_second_window_is_pedpys_frame_step_8_at_16_fps() {
    let reference = speed_reference();
    let set = speed_trajectories(&reference);
    let case = reference.cases.iter().find(|c| c.frame_step == 8).expect("a frame step 8 case");
    let window = pedirl::analysis::compare::DEFAULT_SPEED_WINDOW;
    let mut ours = Vec::new();
    for t in &set.trajectories {
        match windowed_speeds(t, window).unwrap() {
            Some(w) => {
                assert_eq!(w.frame_step, 8, "walker {}", t.id);
                assert!((w.window - window).abs() < 1e-12, "walker {}: {}", t.id, w.window);
                ours.extend(w.speeds);
            }
            None => panic!("walker {} has time steps", t.id),
        }
    }
    let theirs: Vec<f64> = case.speeds.iter().map(|s| s.2).collect();
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs) {
        assert!((a - b).abs() < SPEED_TOLERANCE, "{a} vs {b}");
    }
}
