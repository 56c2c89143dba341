//! The q.bin format: round trip, and clear errors for damaged files.

use crate::common;

use pedirl::qfunction::{QFunction, QFunctionError};

fn trained_like() -> QFunction {
    let scenario = common::open_room();
    let mut q = QFunction::new(&scenario.q_spec());
    let tiles: Vec<u32> = (0..16).map(|i| i * 977 % 16384).collect();
    for a in 0..81 {
        q.table_mut().add(&tiles, a, a as f32 * 0.25 - 3.0);
    }
    q
}

#[test]
fn save_and_load_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.bin");
    let q = trained_like();
    q.save(&path).unwrap();
    let back = QFunction::load(&path).unwrap();
    assert_eq!(q, back);
    back.check_fits(&common::open_room().q_spec(), "q.bin").unwrap();
}

#[test]
fn truncated_file_is_rejected_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.bin");
    trained_like().save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = QFunction::load(&path).unwrap_err();
    assert!(matches!(err, QFunctionError::Format { .. }), "{err:?}");
    assert!(err.to_string().contains("q.bin") && err.to_string().contains("truncated"), "{err}");
}

#[test]
fn wrong_magic_and_flipped_bits_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.bin");
    std::fs::write(&path, b"PK\x03\x04 definitely not a Q-function file").unwrap();
    let err = QFunction::load(&path).unwrap_err();
    assert!(err.to_string().contains("magic"), "{err}");

    trained_like().save(&path).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let err = QFunction::load(&path).unwrap_err();
    assert!(err.to_string().contains("checksum"), "{err}");
}

#[test]
fn q_function_of_another_scenario_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.bin");
    trained_like().save(&path).unwrap();
    let q = QFunction::load(&path).unwrap();
    let err = q.check_fits(&common::maze().q_spec(), "q.bin").unwrap_err();
    assert!(matches!(err, QFunctionError::Mismatch { .. }), "{err:?}");
    assert!(err.to_string().contains("another scenario"), "{err}");
}

/// A file larger than any Q-function (a sparse one, so the test writes
/// nothing) is refused from its size, before it is read into memory.
#[test]
fn a_q_file_larger_than_any_table_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.bin");
    std::fs::File::create(&path).unwrap().set_len(pedirl::qfunction::MAX_Q_FILE_BYTES + 1).unwrap();
    let err = pedirl::qfunction::QFunction::load(&path).unwrap_err().to_string();
    assert!(err.contains("huge.bin") && err.contains("more than the largest Q-function"), "{err}");
}
