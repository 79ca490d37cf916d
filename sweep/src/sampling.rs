//! The parameter values of run `index`: a pure function of the spec, its
//! seed and the index, so that a table is the same whatever the number of
//! jobs, the chunking, or the machine a chunk runs on.
//!
//! - Grid axes (`values`, `grid`) combine as a full factorial: run `index`
//!   takes cell `index % cells`, the cells numbered with the first declared
//!   axis varying slowest and the last fastest (nested loops in
//!   declaration order). Every prefix of indices thus covers the cells as
//!   evenly as it can.
//! - Random laws draw from a ChaCha8 generator seeded with the spec's seed
//!   on stream `index` (counter-based: no state carried from one run to
//!   the next), in declaration order. The conversions from its 64-bit
//!   words are written here rather than taken from `rand`'s distributions,
//!   whose exact algorithms may change between versions: a table must
//!   read the same next year.
//! - `follows` is computed from the earlier parameter's value of the run.

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::spec::{Law, Spec};

/// A uniform number in `[0, 1)` from the top 53 bits of a word (every
/// value a multiple of 2^-53, each equally likely).
pub fn unit_interval(word: u64) -> f64 {
    (word >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number from two words (Box-Muller; the first word
/// is mapped to `(0, 1]` so that its logarithm is finite).
pub fn standard_normal(w1: u64, w2: u64) -> f64 {
    let u1 = 1.0 - unit_interval(w1);
    let u2 = unit_interval(w2);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The generator of run `index`.
fn generator(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

impl Spec {
    /// `(instance.variable, value)` of every varied parameter of run
    /// `index`, in declaration order.
    pub fn sample(&self, index: u64) -> Vec<(String, f64)> {
        let mut rng = generator(self.seed, index);
        let mut cell = index % self.grid_cells();
        // Grid digits from the last axis (fastest) to the first.
        let mut digits = vec![0usize; self.parameters.len()];
        for (k, p) in self.parameters.iter().enumerate().rev() {
            if let Some(axis) = p.law.axis() {
                let n = axis.len() as u64;
                digits[k] = (cell % n) as usize;
                cell /= n;
            }
        }
        let mut values: Vec<f64> = Vec::with_capacity(self.parameters.len());
        for (k, p) in self.parameters.iter().enumerate() {
            let x = match &p.law {
                Law::Values(_) | Law::Grid { .. } => p.law.axis().expect("a grid axis")[digits[k]],
                Law::Uniform { low, high } => low + (high - low) * unit_interval(rng.next_u64()),
                Law::Normal { mean, sd } => {
                    let (w1, w2) = (rng.next_u64(), rng.next_u64());
                    mean + sd * standard_normal(w1, w2)
                }
                Law::Follows {
                    parameter,
                    offset,
                    scale,
                } => offset + scale * values[*parameter],
            };
            values.push(x);
        }
        self.parameters
            .iter()
            .map(|p| p.name.clone())
            .zip(values)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_interval_spans_zero_to_just_below_one() {
        assert_eq!(unit_interval(0), 0.0);
        let top = unit_interval(u64::MAX);
        assert!(top < 1.0);
        assert_eq!(top, 1.0 - f64::EPSILON / 2.0);
    }

    #[test]
    fn standard_normal_is_finite_at_the_extreme_words() {
        // w1 = u64::MAX maps to the smallest u1 = 2^-53: the largest radius.
        let z = standard_normal(u64::MAX, 0);
        assert!(z.is_finite());
        assert!((z - (2.0 * 53.0 * std::f64::consts::LN_2).sqrt()).abs() < 1e-12);
        assert_eq!(standard_normal(0, 0), 0.0);
    }
}
