//! `import_bytes` with the juelich format: any bytes give trajectories or an
//! `ImportError`, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use pedirl::demos::import::{import_bytes, ImportOptions, TraceFormat};

fuzz_target!(|data: &[u8]| {
    let _ = import_bytes(Path::new("fuzz.juelich"), data, TraceFormat::Juelich, &ImportOptions::default());
});
