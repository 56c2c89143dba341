//! `resample` and `resample_set`: any trajectory (times and positions of any
//! value, NaN and infinities included) and any step give a resampled
//! trajectory on the asked grid, or a `ResampleError`; never a panic or an
//! allocation beyond `MAX_RESAMPLED_SAMPLES`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pedirl::demos::resample::{resample_set, ResampleOptions, Smoothing, MAX_RESAMPLED_SAMPLES};
use pedirl_fuzz::Bytes;

fuzz_target!(|data: &[u8]| {
    let mut bytes = Bytes::new(data);
    let dt = bytes.step();
    let smoothing = match bytes.byte() % 3 {
        0 => Smoothing::None,
        _ => Smoothing::SavitzkyGolay { window: bytes.number() },
    };
    let set = bytes.trajectories();
    let options = ResampleOptions::new(dt).with_smoothing(smoothing);
    if let Ok(out) = resample_set(&set, &options) {
        assert_eq!(out.trajectories.len(), set.trajectories.len());
        for t in &out.trajectories {
            assert!(t.samples.len() >= 2 && t.samples.len() <= MAX_RESAMPLED_SAMPLES);
            assert!(t.samples.windows(2).all(|w| w[1].time > w[0].time), "times not increasing");
        }
    }
});
