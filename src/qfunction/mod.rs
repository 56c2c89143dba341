//! The linear Q-function over tile-coded states: `Q(s, a)` is the sum of
//! one weight per tiling, looked up in a hashed table.

pub mod config;
pub mod hash;
mod io;
pub mod table;
pub mod tiles;

pub use io::{QFunctionError, MAX_Q_FILE_BYTES};
pub use table::{ActionValues, QTable};
pub use tiles::{TileCoder, MAX_TILINGS};

pub use config::{FeatureWidths, TileCodingConfig};

use crate::world::state::OWN_FEATURES;
use crate::world::{OwnDimension, PaceModel, StateVector};

/// A tile coder and the weight table it indexes.
#[derive(Debug, Clone, PartialEq)]
pub struct QFunction {
    coder: TileCoder,
    table: QTable,
    scenario_fingerprint: u64,
}

/// What a Q-function is made for: the tile coder and table a scenario's
/// tile coding gives, and the scenario it belongs to (a saved Q-function
/// refuses to load against another).
#[derive(Debug, Clone, PartialEq)]
pub struct QFunctionSpec {
    /// The tile coder.
    pub coder: TileCoder,
    /// Rows of the hashed table.
    pub table_rows: usize,
    /// Fingerprint of the scenario.
    pub scenario_fingerprint: u64,
    /// Name of the scenario, for messages.
    pub scenario_name: String,
}

impl QFunctionSpec {
    /// The spec of `config` for states that sense `nearest_walls` walls,
    /// made for the scenario `scenario_name` with `scenario_fingerprint`.
    pub fn new(
        config: &TileCodingConfig,
        nearest_walls: usize,
        scenario_fingerprint: u64,
        scenario_name: &str,
    ) -> Self {
        let coder = TileCoder::new(config.tilings, &config.widths_for(nearest_walls), config.table_rows as u32);
        Self { coder, table_rows: config.table_rows, scenario_fingerprint, scenario_name: scenario_name.to_string() }
    }

    /// This spec for walkers keeping `pace`: one more dimension when the
    /// walker's own dimension is one of the Q-function's
    /// ([`PaceModel::in_q`]), tiled at the speed's width for a pace and at
    /// the nearest wall distance's for a lane offset (both are of their
    /// kind); unchanged otherwise.
    pub fn for_pace(mut self, pace: Option<&PaceModel>) -> Self {
        if let Some(own) = pace.filter(|p| p.in_q()).and_then(PaceModel::own_dimension) {
            let mut widths = self.coder.widths().to_vec();
            let like = match own {
                OwnDimension::Pace => 0,
                OwnDimension::LaneOffset => OWN_FEATURES,
            };
            widths.push(widths.get(like).or(widths.first()).copied().unwrap_or(1.0));
            self.coder = TileCoder::new(self.coder.tilings(), &widths, self.coder.rows());
        }
        self
    }
}

impl QFunction {
    /// A zero-initialised Q-function of `spec`'s shape.
    pub fn new(spec: &QFunctionSpec) -> Self {
        Self::filled(spec, 0.0)
    }

    /// A Q-function of `spec`'s shape with `Q(s, a) = value` everywhere
    /// (each tiling's weight `value / tilings`).
    pub fn filled(spec: &QFunctionSpec, value: f64) -> Self {
        let per_tiling = (value / spec.coder.tilings().max(1) as f64) as f32;
        Self {
            coder: spec.coder.clone(),
            table: QTable::new(spec.table_rows, per_tiling),
            scenario_fingerprint: spec.scenario_fingerprint,
        }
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
