//! The tile hash. Saved Q-functions index their table by it, so it must
//! never change between versions or platforms.

use crate::seeds::{mix64, FNV_OFFSET};

/// Multiplier of the per-coordinate combining step (FxHash's constant).
const COMBINE: u64 = 0x51_7c_c1_b7_27_22_0a_95;

/// Hashes a tiling index and integer tile coordinates into one word: a
/// cheap FxHash-style combine per coordinate, then one full SplitMix64
/// finaliser so that every output bit depends on every input bit.
#[inline]
pub fn hash_coords(tiling: u32, coords: &[i64]) -> u64 {
    let h = coords
        .iter()
        .fold(u64::from(tiling).wrapping_add(FNV_OFFSET), |h, &c| (h.rotate_left(5) ^ c as u64).wrapping_mul(COMBINE));
    mix64(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinate_hash_separates_tilings_and_coordinates() {
        assert_ne!(hash_coords(0, &[1, 2]), hash_coords(1, &[1, 2]));
        assert_ne!(hash_coords(0, &[1, 2]), hash_coords(0, &[2, 1]));
        assert_eq!(hash_coords(3, &[-5, 7]), hash_coords(3, &[-5, 7]));
    }
}
