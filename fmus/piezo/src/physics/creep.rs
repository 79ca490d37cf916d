//! Creep of the stack (optional, off by default): after a voltage step the
//! displacement keeps growing by about `γ_c` per decade of time (PI
//! tutorial: γ_c = 0.01-0.02).
//!
//! Modelled as a chain of Kelvin-Voigt elements, one per decade (time
//! constants 0.1, 1, 10, 100 s): each state z_i follows the hysteresis
//! output y_h with its own lag, and the creep displacement is
//! `γ_c·Σ z_i`, which grows by ≈ γ_c·y_h per decade between 0.1 s and
//! 100 s (A: four decades are enough for a positioning cycle).

/// Time constants of the creep elements [s].
pub const TIME_CONSTANTS: [f64; 4] = [0.1, 1.0, 10.0, 100.0];

/// dz_i/dt for hysteresis output `y_h`.
pub fn rate(z: f64, y_h: f64, tau: f64) -> f64 {
    (y_h - z) / tau
}

/// Creep displacement [m].
pub fn displacement(per_decade: f64, z: &[f64]) -> f64 {
    per_decade * z.iter().sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_about_gamma_per_decade() {
        // Step response of the chain (closed form), 1 s -> 10 s.
        let y = |t: f64| displacement(0.015, &TIME_CONSTANTS.map(|tau| 1.0 - (-t / tau).exp()));
        let per_decade = y(10.0) - y(1.0);
        assert!((per_decade - 0.015).abs() < 0.003, "{per_decade}");
    }
}
