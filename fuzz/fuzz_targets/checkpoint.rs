//! The IRL checkpoint state reader (`checkpoint.json`) for the default
//! maze: any bytes give a step or a `CheckpointError`.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use pedirl::irl::run::check_checkpoint_state;
use pedirl::irl::IrlFiles;
use pedirl::scenario::Scenario;

/// The default maze's (fingerprint, state length), computed once.
fn maze() -> Option<(u64, usize)> {
    static MAZE: OnceLock<Option<(u64, usize)>> = OnceLock::new();
    *MAZE.get_or_init(|| Scenario::default_maze().ok().map(|s| (s.fingerprint(), s.state_len())))
}

fuzz_target!(|data: &[u8]| {
    let Some((fingerprint, state_len)) = maze() else { return };
    let files = IrlFiles::new(std::path::Path::new("fuzz"));
    let _ = check_checkpoint_state(&files, data, fingerprint, state_len);
});
