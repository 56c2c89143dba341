//! The scenario parser and validation: any text gives a scenario or a
//! `ScenarioError`; a scenario that validates builds its world and takes a
//! step without a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pedirl::actions::Action;
use pedirl::scenario::Scenario;
use pedirl::world::Env;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(scenario) = Scenario::from_toml_str(text, "fuzz.toml") {
        let mut env = Env::new(&scenario.world());
        env.reset(0);
        env.step(Action::KEEP);
    }
});
