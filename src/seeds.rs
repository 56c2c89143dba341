//! Stable seeds and fingerprints. Saved models store content fingerprints
//! and every run derives its random streams from these functions, so they
//! must never change between versions or platforms (std's randomised
//! hasher would break that).

/// 64-bit FNV-1a offset basis.
pub(crate) const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
/// 64-bit FNV-1a prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a over a byte string: a content fingerprint (not cryptographic).
pub fn fingerprint_bytes(bytes: &[u8]) -> u64 {
    bytes.iter().fold(FNV_OFFSET, |h, &b| (h ^ u64::from(b)).wrapping_mul(FNV_PRIME))
}

/// Finaliser of SplitMix64: a cheap, well-mixing 64-bit permutation.
#[inline]
pub fn mix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Seed for episode `index` of a run with master seed `seed`: independent
/// streams per episode, so results do not depend on how episodes are
/// scheduled over threads.
pub fn episode_seed(seed: u64, index: u64) -> u64 {
    mix64(mix64(seed) ^ index.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingerprint_is_fnv1a() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fingerprint_bytes(b""), 0xcbf29ce484222325);
        assert_eq!(fingerprint_bytes(b"a"), 0xaf63dc4c8601ec8c);
    }
}
