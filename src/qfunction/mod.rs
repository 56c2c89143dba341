//! The linear Q-function over tile-coded states: `Q(s, a)` is the sum of
//! one weight per tiling, looked up in a hashed table.

pub mod hash;
mod io;
pub mod table;
pub mod tiles;

pub use io::QFunctionError;
pub use table::{ActionValues, QTable};
pub use tiles::{TileCoder, MAX_TILINGS};

use crate::scenario::Scenario;
use crate::world::StateVector;

/// A tile coder and the weight table it indexes.
#[derive(Debug, Clone, PartialEq)]
pub struct QFunction {
    coder: TileCoder,
    table: QTable,
    scenario_fingerprint: u64,
}

impl QFunction {
    /// A zero-initialised Q-function shaped by the scenario's tile coding.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        let tc = &scenario.tile_coding;
        let coder = TileCoder::new(tc.tilings, &tile_widths(scenario), tc.table_rows as u32);
        Self { coder, table: QTable::new(tc.table_rows, 0.0), scenario_fingerprint: scenario.fingerprint() }
    }

    /// Assembles a Q-function from parts (used by the file reader).
    pub fn from_parts(coder: TileCoder, table: QTable, scenario_fingerprint: u64) -> Self {
        Self { coder, table, scenario_fingerprint }
    }

    /// The tile coder.
    pub fn coder(&self) -> &TileCoder {
        &self.coder
    }

    /// The weight table.
    pub fn table(&self) -> &QTable {
        &self.table
    }

    /// The weight table, mutable (learners update it).
    pub fn table_mut(&mut self) -> &mut QTable {
        &mut self.table
    }

    /// Fingerprint of the scenario this Q-function was made for.
    pub fn scenario_fingerprint(&self) -> u64 {
        self.scenario_fingerprint
    }

    /// Active rows of `state` into `tiles` (reused buffer).
    #[inline]
    pub fn tiles_into(&self, state: &StateVector, tiles: &mut Vec<u32>) {
        self.coder.tiles_into(state, tiles);
    }

    /// Q(s, .) for all actions.
    pub fn action_values(&self, state: &StateVector) -> ActionValues {
        let mut tiles = Vec::with_capacity(self.coder.tilings());
        self.coder.tiles_into(state, &mut tiles);
        self.table.action_values(&tiles)
    }
}

/// The tile width of every state dimension, in state layout order.
pub fn tile_widths(scenario: &Scenario) -> Vec<f32> {
    let w = &scenario.tile_coding.widths;
    let mut widths = vec![w.speed as f32, w.goal_angle as f32, w.goal_distance as f32];
    for _ in 0..scenario.simulation.nearest_walls {
        widths.push(w.wall_distance as f32);
        widths.push(w.wall_angle as f32);
    }
    widths
}
