//! The hashed weight table. Each row holds the weights of all 81 actions
//! for one tile, contiguously, so Q(s, .) is `tilings` row reads that the
//! compiler turns into vector adds.

use crate::actions::NUM_ACTIONS;

/// Q(s, .) for every action.
pub type ActionValues = [f32; NUM_ACTIONS];

/// Rows x 81 weights, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    rows: usize,
    weights: Vec<f32>,
}

impl QTable {
    /// A table of `rows` rows, all weights `initial`.
    pub fn new(rows: usize, initial: f32) -> Self {
        Self { rows, weights: vec![initial; rows * NUM_ACTIONS] }
    }

    /// A table from raw weights; `None` unless `weights.len() == rows * 81`.
    pub fn from_weights(rows: usize, weights: Vec<f32>) -> Option<Self> {
        (weights.len() == rows * NUM_ACTIONS).then_some(Self { rows, weights })
    }

    /// Memory of a table with `rows` rows, bytes.
    pub fn bytes_for(rows: usize) -> usize {
        rows * NUM_ACTIONS * std::mem::size_of::<f32>()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// All weights, row-major.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The 81 weights of one row.
    #[inline]
    pub fn row(&self, row: u32) -> &ActionValues {
        let start = row as usize * NUM_ACTIONS;
        // Rows come from the tile coder, which stays below `rows`.
        self.weights[start..start + NUM_ACTIONS]
            .try_into()
            .expect("row slice has NUM_ACTIONS weights")
    }

    /// Sum of the given rows: Q(s, a) for every action a.
    #[inline]
    pub fn action_values(&self, tiles: &[u32]) -> ActionValues {
        let mut q = [0.0f32; NUM_ACTIONS];
        for &r in tiles {
            let row = self.row(r);
            for (acc, w) in q.iter_mut().zip(row) {
                *acc += *w;
            }
        }
        q
    }

    /// Sum of the given rows for one action.
    #[inline]
    pub fn value(&self, tiles: &[u32], action: usize) -> f32 {
        tiles
            .iter()
            .map(|&r| self.weights[r as usize * NUM_ACTIONS + action])
            .sum()
    }

    /// Adds `delta` to the weight of `action` in every given row.
    #[inline]
    pub fn add(&mut self, tiles: &[u32], action: usize, delta: f32) {
        for &r in tiles {
            self.weights[r as usize * NUM_ACTIONS + action] += delta;
        }
    }

    /// Adds `delta` to one weight by flat index (row * 81 + action).
    #[inline]
    pub fn add_flat(&mut self, index: u32, delta: f32) {
        self.weights[index as usize] += delta;
    }

    /// True when every weight is finite.
    pub fn all_finite(&self) -> bool {
        self.weights.iter().all(|w| w.is_finite())
    }
}
