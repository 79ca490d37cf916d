//! A seeded uniform stream for the probes and checks that evaluate a model
//! at random points (the ModelStructure probe, the Jacobian checks of the
//! model crates): the same seed gives the same points on every machine.

/// The next uniform in [0, 1) of the stream `seed` (a 64-bit LCG with
/// Knuth's constants, its top 53 bits).
pub fn uniform(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}
