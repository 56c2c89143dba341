//! The q.bin reader: any bytes give a Q-function or a `QFunctionError`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pedirl::qfunction::QFunction;

fuzz_target!(|data: &[u8]| {
    let _ = QFunction::from_bytes(data, "fuzz.bin");
});
