//! The Procrustes code against a peer: disparities computed once with
//! scipy.spatial.procrustes by tests/peer/procrustes_reference.py and
//! stored in tests/fixtures/analysis/procrustes_scipy.json.

use crate::common;

use pedirl::analysis::procrustes;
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
