//! The hashed weight table. Each row holds the weights of all 81 actions
//! for one tile, contiguously, so Q(s, .) is `tilings` row reads that the
//! compiler turns into vector adds.

use crate::actions::NUM_ACTIONS;

/// Q(s, .) for every action.
pub type ActionValues = [f32; NUM_ACTIONS];

/// f32 weights per 64-byte cache line.
#[cfg(target_arch = "x86_64")]
const CACHE_LINE_FLOATS: usize = 16;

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
        self.weights[start..start + NUM_ACTIONS].try_into().expect("row slice has NUM_ACTIONS weights")
    }

    /// Sum of the given rows: Q(s, a) for every action a.
    #[inline]
    pub fn action_values(&self, tiles: &[u32]) -> ActionValues {
        self.prefetch(tiles);
        let mut q = [0.0f32; NUM_ACTIONS];
        for &r in tiles {
            let row = self.row(r);
            for (acc, w) in q.iter_mut().zip(row) {
                *acc += *w;
            }
        }
        q
    }

    /// Asks the CPU to start loading the given rows into cache. Q(s', .)
    /// reads 64 rows scattered over a table far larger than the caches;
    /// issuing all loads at once, before other work, overlaps their misses
    /// instead of waiting for them one row at a time. A hint only: it
    /// changes no value.
    #[inline]
    pub fn prefetch(&self, tiles: &[u32]) {
        #[cfg(target_arch = "x86_64")]
        for &r in tiles {
            let start = r as usize * NUM_ACTIONS;
            if let Some(row) = self.weights.get(start..start + NUM_ACTIONS) {
                // One hint per 64-byte cache line of the 324-byte row.
                for line in row.chunks(CACHE_LINE_FLOATS) {
                    // SAFETY: prefetching is a hint that never faults; the
                    // pointer is inside the table anyway.
                    unsafe {
                        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line.as_ptr().cast());
                    }
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = tiles;
    }

    /// Sum of the given rows for one action.
    #[inline]
    pub fn value(&self, tiles: &[u32], action: usize) -> f32 {
        tiles.iter().map(|&r| self.weights[r as usize * NUM_ACTIONS + action]).sum()
    }

    /// Adds `delta` to the weight of `action` in every given row.
    #[inline]
    pub fn add(&mut self, tiles: &[u32], action: usize, delta: f32) {
        for &r in tiles {
            self.weights[r as usize * NUM_ACTIONS + action] += delta;
        }
    }

    /// Adds `delta` to the weights of every action in every given row (a
    /// change of the state's value level that all its actions share).
    #[inline]
    pub fn add_to_all_actions(&mut self, tiles: &[u32], delta: f32) {
        for &r in tiles {
            let start = r as usize * NUM_ACTIONS;
            for w in &mut self.weights[start..start + NUM_ACTIONS] {
                *w += delta;
            }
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
