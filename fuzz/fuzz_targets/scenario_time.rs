//! The scenario validator's time: scenarios of up to tens of thousands of
//! wall segments, in arenas from a metre to a few hundred metres wide, are
//! validated (parse, plausibility, start and goal clearance, the
//! reachability grid) within `BUDGET`, or refused with a `ScenarioError`
//! within it. A slower validation is a crash, as is a panic. (The 10 s
//! per-input timeout of `fuzz/run.sh` catches hangs; this budget catches
//! super-linear growth long before an input is big enough to hang.)
#![no_main]

use std::fmt::Write;
use std::time::{Duration, Instant};

use libfuzzer_sys::fuzz_target;
use pedirl::scenario::Scenario;
use pedirl_fuzz::Bytes;

/// Longest validation of one input. Validation is linear in the wall
/// segments and in the reachability grid's cells, which are at most 4
/// million: the release build takes 0.13 s for 20,000 segments and 0.5 s
/// for a 2.6-million-cell arena on the busy 2-core machine; this
/// instrumented build about four times that (a first budget of 2 s was hit
/// by a 367 m x 137 m arena at 2.2 s). Super-linear growth would exceed it
/// by far.
const BUDGET: Duration = Duration::from_secs(5);

fuzz_target!(|data: &[u8]| {
    let mut bytes = Bytes::new(data);
    // Arena of 1 to 400 m a side, agent radius of 2 cm to 1.3 m.
    let width = 1.0 + f64::from(bytes.u16() % 4000) * 0.1;
    let height = 1.0 + f64::from(bytes.u16() % 4000) * 0.1;
    let radius = 0.02 + f64::from(bytes.byte()) * 0.005;
    let at = |b: &mut Bytes, side: f64| f64::from(b.u16()) / f64::from(u16::MAX) * side;
    let start = [at(&mut bytes, width), at(&mut bytes, height)];
    let goal = [at(&mut bytes, width), at(&mut bytes, height)];
    let mut toml = format!(
        "name = \"fuzz\"\n[agent]\nradius = {radius}\nmax_speed = 1.5\n\
         [simulation]\ndt = 0.25\nmax_steps = 100\nnearest_walls = 1\n\
         [start]\nregion = {{ shape = \"disc\", center = [{}, {}], radius = 0.01 }}\nheading = {{ rule = \"uniform\" }}\n\
         [goal]\ncenter = [{}, {}]\nradius = 0.2\n\
         [[walls]]\npoints = [[0.0, 0.0], [{width}, 0.0], [{width}, {height}], [0.0, {height}], [0.0, 0.0]]\nthickness = 0.1\n",
        start[0], start[1], goal[0], goal[1]
    );
    // Internal polylines until the bytes run out: a thickness, a length and
    // points anywhere in the arena.
    while !bytes.is_empty() {
        let thickness = 0.01 + f64::from(bytes.byte()) * 0.004;
        let points = 2 + usize::from(bytes.byte());
        toml.push_str("[[walls]]\npoints = [");
        for k in 0..points {
            let p = [at(&mut bytes, width), at(&mut bytes, height)];
            let _ = write!(toml, "{}[{}, {}]", if k == 0 { "" } else { ", " }, p[0], p[1]);
        }
        let _ = writeln!(toml, "]\nthickness = {thickness}");
    }
    toml.push_str(
        "[tile_coding]\ntilings = 4\ntable_rows = 64\n\
         widths = { speed = 0.45, goal_angle = 0.785, goal_distance = 1.5, wall_distance = 1.0, wall_angle = 1.57 }\n",
    );
    let started = Instant::now();
    let result = Scenario::from_toml_str(&toml, "fuzz.toml");
    let took = started.elapsed();
    assert!(
        took <= BUDGET,
        "validating {} bytes of scenario ({}) took {took:?}",
        toml.len(),
        if result.is_ok() { "valid" } else { "refused" }
    );
});
