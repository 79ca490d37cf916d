//! Prandtl-Ishlinskii hysteresis: a weighted sum of play (backlash)
//! operators of the stack voltage,
//!
//! ```text
//! y = p_0·V + Σ_{j=1}^{n-1} p_j·w_j,     w_j = play of width r_j = j·Δr
//! p_j = ρ·p_0 (j >= 1), p_0 calibrated so the rising branch from 0 V
//! reaches the stroke at the nominal voltage.
//! ```
//!
//! Play operator (one-sided, for a unipolar drive): w_j stays inside the
//! band `[V - r_j, V]` and moves only when an edge of the band pushes it,
//! `w_j <- clamp(w_j, V - r_j, V)`. Starting at w_j = 0 (stack at rest at
//! 0 V), every loop that comes back to 0 V closes there, as a unipolar
//! piezo loop does. (The symmetric play `[V - r, V + r]` from w = 0 would
//! leave a remanence at 0 V: it is made for bipolar inputs.)
//!
//! Memory: the operator outputs are discrete memory, not ODE states. The
//! play law is rate-independent and non-smooth (an operator sticks or
//! slides), so as a state it would need switching events on every band
//! edge. Instead the right-hand side evaluates `clamp(memory, V - r_j, V)`
//! at the trial voltage (continuous, piecewise linear in V: the ODE stays
//! Lipschitz), and the memory is committed once per communication step.
//! That is exact because the amplifier moves V monotonically within a
//! step (its input is held, see `amplifier`): over a monotone sweep the
//! play output at the end depends only on the memory at the start and on
//! the end voltage.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrandtlIshlinskii {
    /// Width of the j-th operator, r_j = j·Δr, j = 0..n-1 [V].
    pub thresholds: Vec<f64>,
    /// Weights p_j [m/V].
    pub weights: Vec<f64>,
}

impl PrandtlIshlinskii {
    /// `n` operators of widths 0, Δr, ..., (n-1)·Δr; weights p_0 and
    /// ρ·p_0, p_0 such that the rising branch from rest reaches `stroke`
    /// at `v_nominal`.
    pub fn calibrated(
        n: usize,
        threshold_step: f64,
        ratio: f64,
        stroke: f64,
        v_nominal: f64,
    ) -> Self {
        let thresholds: Vec<f64> = (0..n).map(|j| j as f64 * threshold_step).collect();
        let shape: Vec<f64> = (0..n).map(|j| if j == 0 { 1.0 } else { ratio }).collect();
        let unit_rise: f64 = thresholds
            .iter()
            .zip(&shape)
            .map(|(r, s)| s * (v_nominal - r).max(0.0))
            .sum();
        let p0 = stroke / unit_rise;
        Self {
            thresholds,
            weights: shape.iter().map(|s| s * p0).collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.thresholds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.thresholds.is_empty()
    }

    /// One play operator: its output at voltage `v` from output `w`.
    pub fn play(w: f64, v: f64, r: f64) -> f64 {
        w.clamp(v - r, v)
    }

    /// Displacement [m] at voltage `v` given the memory (outputs at the
    /// last commit).
    pub fn output(&self, v: f64, memory: &[f64]) -> f64 {
        self.thresholds
            .iter()
            .zip(&self.weights)
            .zip(memory)
            .map(|((r, p), w)| p * Self::play(*w, v, *r))
            .sum()
    }

    /// ∂output/∂v: the weights of the operators an edge of their band
    /// pushes (those inside the band stay put).
    pub fn slope(&self, v: f64, memory: &[f64]) -> f64 {
        self.thresholds
            .iter()
            .zip(&self.weights)
            .zip(memory)
            .filter(|((r, _), w)| **w >= v || **w <= v - **r)
            .map(|((_, p), _)| p)
            .sum()
    }

    /// Commit the memory at voltage `v` (end of a monotone sweep).
    pub fn commit(&self, v: f64, memory: &mut [f64]) {
        for (w, r) in memory.iter_mut().zip(&self.thresholds) {
            *w = Self::play(*w, v, *r);
        }
    }

    /// Memory of a stack at rest at 0 V brought up slowly to `v`.
    pub fn rest_memory(&self, v: f64) -> Vec<f64> {
        let mut m = vec![0.0; self.len()];
        self.commit(v, &mut m);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// parameters.md: r_j = 50·j V (j = 0..9), p_j/p_0 = 0.1; 700 µm at 1000 V.
    fn stack() -> PrandtlIshlinskii {
        PrandtlIshlinskii::calibrated(10, 50.0, 0.1, 700e-6, 1000.0)
    }

    /// (rising, falling) displacement at each voltage of a 0 -> 1000 -> 0 sweep.
    fn triangle(pi: &PrandtlIshlinskii, n: usize) -> Vec<(f64, f64, f64)> {
        let volts: Vec<f64> = (0..=n).map(|i| 1000.0 * i as f64 / n as f64).collect();
        let mut mem = pi.rest_memory(0.0);
        let mut rising = Vec::new();
        for &v in &volts {
            pi.commit(v, &mut mem);
            rising.push(pi.output(v, &mem));
        }
        let mut falling = vec![0.0; volts.len()];
        for (i, &v) in volts.iter().enumerate().rev() {
            pi.commit(v, &mut mem);
            falling[i] = pi.output(v, &mem);
        }
        volts
            .iter()
            .zip(rising)
            .zip(falling)
            .map(|((v, r), f)| (*v, r, f))
            .collect()
    }

    #[test]
    fn rising_branch_reaches_the_stroke_and_the_loop_closes_at_zero() {
        let pi = stack();
        let loop_ = triangle(&pi, 1000);
        assert!((loop_.last().unwrap().1 - 700e-6).abs() < 1e-15);
        assert!(loop_[0].2.abs() < 1e-18, "remanence {}", loop_[0].2);
    }

    #[test]
    fn widest_gap_is_the_closed_form() {
        // Mid-range, every operator j >= 1 lags by its full width r_j:
        // gap = Σ p_j r_j = ρ·p_0·Δr·n(n-1)/2.
        let pi = stack();
        let loop_ = triangle(&pi, 1000);
        let widest = loop_.iter().map(|(_, r, f)| f - r).fold(f64::MIN, f64::max);
        assert!(loop_.iter().all(|(_, r, f)| f >= &(r - 1e-18)));
        let p0 = pi.weights[0];
        let closed = 0.1 * p0 * 50.0 * 45.0;
        assert!((widest - closed).abs() < 1e-15, "{widest} vs {closed}");
        let rel = widest / 700e-6;
        assert!((0.10..=0.15).contains(&rel), "{rel}");
    }

    #[test]
    fn rate_independent_commit_anywhere_on_a_monotone_sweep() {
        // Committing at every intermediate voltage or only at the end of a
        // monotone sweep gives the same memory: what the FMU relies on.
        let pi = stack();
        let mut fine = pi.rest_memory(800.0);
        let mut coarse = fine.clone();
        for i in 0..=100 {
            pi.commit(800.0 - 5.0 * i as f64, &mut fine);
        }
        pi.commit(300.0, &mut coarse);
        assert_eq!(fine, coarse);
    }
}
