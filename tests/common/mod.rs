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
