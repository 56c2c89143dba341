//! `replay_trajectories` in the small open room: any trajectories and any
//! options give a replay or a `ReplayError`, never a panic; every replayed
//! demonstration has one state per time and one action per step.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pedirl::demos::replay::{replay_trajectories, ReplayOptions};
use pedirl::demos::resample::Smoothing;
use pedirl::scenario::Scenario;
use pedirl_fuzz::Bytes;

const ROOM: &str = include_str!("../../tests/fixtures/scenarios/open.toml");

fuzz_target!(|data: &[u8]| {
    let scenario = Scenario::from_toml_str(ROOM, "open.toml").expect("the fixture validates");
    let mut bytes = Bytes::new(data);
    let smoothing = match bytes.byte() % 3 {
        0 => Smoothing::None,
        _ => Smoothing::SavitzkyGolay { window: bytes.number() },
    };
    let options = ReplayOptions { smoothing, penetration_tolerance: bytes.number(), still_speed: bytes.number() };
    let set = bytes.trajectories();
    if let Ok(replay) = replay_trajectories(&scenario, &set, &options) {
        for demo in &replay.demos {
            assert_eq!(demo.times.len(), demo.states.len());
            assert_eq!(demo.agents.len(), demo.states.len());
            assert_eq!(demo.actions.len() + 1, demo.states.len());
            assert!(demo.states.iter().all(|s| s.len() == scenario.state_len()));
        }
    }
});
