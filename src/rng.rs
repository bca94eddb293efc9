//! The seeded random number generator used everywhere, so that the same seed
//! gives the same result on every machine.

/// A portable, seedable, serializable generator (ChaCha8). Planners, agents
/// and simulators take `&mut SeededRng` so that runs are reproducible.
///
/// ```
/// use rand::{Rng, SeedableRng};
/// let mut a = waymaker::SeededRng::seed_from_u64(3);
/// let mut b = waymaker::SeededRng::seed_from_u64(3);
/// assert_eq!(a.random::<u64>(), b.random::<u64>());
/// ```
pub type SeededRng = rand_chacha::ChaCha8Rng;

/// Derives an independent stream seed from a base seed and a stream index
/// (SplitMix64), e.g. one for the environment and one for the agent.
///
/// ```
/// assert_ne!(waymaker::rng::derive_seed(1, 0), waymaker::rng::derive_seed(1, 1));
/// ```
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed
        .wrapping_add(stream.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
