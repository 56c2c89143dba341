//! The integration tests, one binary (each test binary links the whole
//! library, rerun included, so one link instead of twenty).

mod common;

mod analysis;
mod bad_inputs;
mod build;
mod cli;
mod crossval;
mod ecosystem;
mod grid_cli;
mod grid_papers_cli;
mod import;
mod import_streaming;
// Kills runs inside their file writes through the write-pause hook, which
// only test builds have (the `test-hooks` feature, on for `cargo test`).
#[cfg(feature = "test-hooks")]
mod interruption;
mod irl;
mod layering;
mod learning;
mod mcap_roundtrip;
mod output_paths;
mod qfunction_file;
mod recordings;
mod replay;
mod report;
mod returns;
mod scenario_validation;
mod stdout;
mod study;
mod sweep;
mod tabular;
#[cfg(feature = "test-hooks")]
mod temp_files;
mod view;
mod world;
