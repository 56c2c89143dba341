//! Tile coding with asymmetric offsets (Sutton and Barto's tiles3): tiling
//! `t` is displaced by `t * (2d + 1)` units of `width / tilings` along
//! dimension `d`, which spreads the tilings more evenly than uniform
//! diagonal offsets. Tiles are hashed into a table of `rows` rows.

use super::hash::hash_coords;
use crate::world::state::{StateVector, MAX_STATE_LEN};

/// Most tilings a coder accepts (Sutton's rule of thumb asks for at least
/// 4 x the state dimensions, 76 for the largest state; 1024 leaves room
/// while keeping a damaged or hostile file from asking for billions).
pub const MAX_TILINGS: usize = 1024;

/// Maps a state vector to one table row per tiling.
#[derive(Debug, Clone, PartialEq)]
pub struct TileCoder {
    tilings: usize,
    dims: usize,
    // tilings / width, per dimension: multiplying by it gives the state in
    // units of the finest offset.
    scale: [f32; MAX_STATE_LEN],
    widths: Vec<f32>,
    rows: u32,
    // log2(tilings) when tilings is a power of two: floor division by it
    // is then an arithmetic shift instead of a 64-bit division (576 of
    // them per state at 64 tilings and 9 features).
    shift: Option<u32>,
}

impl TileCoder {
    /// A coder with `tilings` tilings over features of the given tile
    /// widths, hashing into `rows` rows. Widths must be positive, `rows`
    /// non-zero and `widths.len() <= MAX_STATE_LEN` (the scenario checks).
    pub fn new(tilings: usize, widths: &[f32], rows: u32) -> Self {
        let dims = widths.len().min(MAX_STATE_LEN);
        let mut scale = [0.0; MAX_STATE_LEN];
        for (s, w) in scale.iter_mut().zip(widths) {
            *s = tilings as f32 / *w;
        }
        let shift = tilings.is_power_of_two().then(|| tilings.trailing_zeros());
        Self { tilings, dims, scale, widths: widths[..dims].to_vec(), rows: rows.max(1), shift }
    }

    /// Number of tilings (= active tiles per state).
    pub fn tilings(&self) -> usize {
        self.tilings
    }

    /// Number of state dimensions.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Tile widths per dimension.
    pub fn widths(&self) -> &[f32] {
        &self.widths
    }

    /// Rows of the table indexed.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// Writes the row of each tiling's active tile into `out` (cleared
    /// first; capacity is reused, so steady-state calls do not allocate).
    pub fn tiles_into(&self, state: &StateVector, out: &mut Vec<u32>) {
        let x = state.as_slice();
        let dims = self.dims.min(x.len());
        let mut q = [0i64; MAX_STATE_LEN];
        for d in 0..dims {
            q[d] = (x[d] * self.scale[d]).floor() as i64;
        }
        let n = self.tilings as i64;
        let mut coords = [0i64; MAX_STATE_LEN];
        out.clear();
        for t in 0..self.tilings {
            let mut offset = t as i64;
            for d in 0..dims {
                coords[d] = match self.shift {
                    Some(shift) => (q[d] + offset) >> shift,
                    None => (q[d] + offset).div_euclid(n),
                };
                offset += 2 * t as i64;
            }
            let h = hash_coords(t as u32, &coords[..dims]);
            out.push((h % u64::from(self.rows)) as u32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coder() -> TileCoder {
        TileCoder::new(64, &[0.45, 0.785, 1.5, 0.6, 0.785], 1 << 17)
    }

    fn state(v: [f32; 5]) -> StateVector {
        StateVector::from_slice(&v).unwrap()
    }

    #[test]
    fn same_point_gives_same_tiles() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        coder().tiles_into(&state([1.0, 0.2, 5.0, 0.4, -1.0]), &mut a);
        coder().tiles_into(&state([1.0, 0.2, 5.0, 0.4, -1.0]), &mut b);
        assert_eq!(a.len(), 64);
        assert_eq!(a, b);
    }

    #[test]
    fn neighbours_share_most_tiles_and_far_points_few() {
        let c = coder();
        let (mut a, mut b, mut far) = (Vec::new(), Vec::new(), Vec::new());
        c.tiles_into(&state([1.0, 0.2, 5.0, 0.4, -1.0]), &mut a);
        c.tiles_into(&state([1.01, 0.2, 5.02, 0.4, -1.0]), &mut b);
        c.tiles_into(&state([0.1, 2.0, 1.0, 0.1, 1.0]), &mut far);
        let shared = |x: &[u32], y: &[u32]| x.iter().zip(y).filter(|(p, q)| p == q).count();
        assert!(shared(&a, &b) >= 56, "neighbours share {} of 64", shared(&a, &b));
        assert!(shared(&a, &far) <= 2, "far points share {}", shared(&a, &far));
    }

    #[test]
    fn hashing_stays_inside_the_table() {
        let c = TileCoder::new(64, &[0.45, 0.785, 1.5], 1000);
        let mut out = Vec::new();
        for i in 0..2000 {
            let f = i as f32 * 0.37 - 300.0;
            c.tiles_into(&StateVector::from_slice(&[f, -f, f * 3.0]).unwrap(), &mut out);
            assert!(out.iter().all(|&r| r < 1000));
        }
    }

    #[test]
    fn shift_and_division_paths_agree() {
        // 64 tilings take the shift path; the same offsets computed by
        // division must give the same tiles for negative and positive states.
        let pow2 = TileCoder::new(64, &[0.3, 0.7], 1 << 16);
        let mut by_division = pow2.clone();
        by_division.shift = None;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in -200..200 {
            let s = StateVector::from_slice(&[i as f32 * 0.013, -(i as f32) * 0.29, 0.0]).unwrap();
            pow2.tiles_into(&s, &mut a);
            by_division.tiles_into(&s, &mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn sharing_falls_linearly_with_distance_along_one_dimension() {
        // Moving by a fraction f of a tile width changes about f of the
        // tilings' tiles: that is what generalisation width means.
        let c = TileCoder::new(64, &[1.0, 1.0, 1.0], 1 << 20);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        c.tiles_into(&StateVector::from_slice(&[0.3, 0.3, 0.3]).unwrap(), &mut a);
        c.tiles_into(&StateVector::from_slice(&[0.55, 0.3, 0.3]).unwrap(), &mut b);
        let shared = a.iter().zip(&b).filter(|(p, q)| p == q).count();
        assert!((44..=52).contains(&shared), "shared {shared}, expected about 48");
    }
}
