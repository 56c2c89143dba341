//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use pedirl::scenario::Scenario;

/// Path of a file under tests/fixtures.
pub fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(rel)
}

/// The small open room scenario.
pub fn open_room() -> Scenario {
    Scenario::load(&fixture("scenarios/open.toml")).expect("open room fixture is valid")
}

/// The default maze.
pub fn maze() -> Scenario {
    Scenario::default_maze().expect("default maze is valid")
}

/// Name of the HERMES uni-directional recording.
pub const HERMES_UO: &str = "uo-050-180-180.txt";
/// Name of the HERMES bi-directional recording.
pub const HERMES_BO: &str = "bo-360-050-050.txt";

/// A HERMES recording from `PEDIRL_HERMES_DIR` (default
/// `../shared/data/hermes` from the package), or `None` after printing why
/// the calling test skips.
pub fn hermes_file(name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("PEDIRL_HERMES_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/hermes"));
    let path = dir.join(name);
    if path.is_file() {
        Some(path)
    } else {
        println!("skipping: HERMES file {} not found (set PEDIRL_HERMES_DIR)", path.display());
        None
    }
}
