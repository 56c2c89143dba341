//! Tile coding settings of the Q-function (a scenario's `[tile_coding]`).

use serde::{Deserialize, Serialize};

/// Tile widths per state feature (one tile of one tiling spans this much).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureWidths {
    /// Own speed, m/s.
    pub speed: f64,
    /// Heading relative to the goal line, radians.
    pub goal_angle: f64,
    /// Distance to the goal, metres.
    pub goal_distance: f64,
    /// Distance to a nearest wall, metres.
    pub wall_distance: f64,
    /// Angle of a nearest wall point relative to the goal line, radians.
    pub wall_angle: f64,
}

/// Tile coding of the Q-function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TileCodingConfig {
    /// Number of tilings.
    #[serde(default = "defaults::tilings")]
    pub tilings: usize,
    /// Rows of the hashed table (each row holds the 81 action values).
    #[serde(default = "defaults::table_rows")]
    pub table_rows: usize,
    /// Tile widths.
    pub widths: FeatureWidths,
}

impl TileCodingConfig {
    /// The tile width of every state dimension, in state layout order, for
    /// states that sense `nearest_walls` walls.
    pub fn widths_for(&self, nearest_walls: usize) -> Vec<f32> {
        let w = &self.widths;
        let mut widths = vec![w.speed as f32, w.goal_angle as f32, w.goal_distance as f32];
        for _ in 0..nearest_walls {
            widths.push(w.wall_distance as f32);
            widths.push(w.wall_angle as f32);
        }
        widths
    }
}

/// Default values, named so the TOML documentation can point at them.
pub mod defaults {
    /// Tilings.
    pub fn tilings() -> usize {
        64
    }
    /// Hashed table rows: 2^17 rows x 81 actions x 4 bytes = 42.5 MB.
    pub fn table_rows() -> usize {
        1 << 17
    }
}
