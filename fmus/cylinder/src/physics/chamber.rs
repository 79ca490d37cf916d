//! The two chambers of the rodless cylinder: volumes and pressure rates,
//! eqs. 13-14 derived again.
//!
//! Energy balance of an adiabatic chamber of volume V holding an ideal gas
//! (internal energy P·V/(χ-1)), fed with air at T_a:
//!
//! ```text
//! d(P·V)/dt / (χ-1) = c_p·T_a·qm - P·dV/dt,   c_p = χ·R/(χ-1)
//! =>  dP/dt = χ/V · (qm·R·T_a - P·dV/dt)
//! ```
//!
//! with qm the mass flow INTO the chamber. Chamber 1 grows with y
//! (V1 = V_P0 + S·y, dV1/dt = +S·v): that is eq. 13. Chamber 2 shrinks
//! (V2 = V_P0 + S·(c - y), dV2/dt = -S·v), so
//!
//! ```text
//! dP2/dt = χ/V2 · (qm2·R·T_a + S·P2·v)
//! ```
//!
//! The printed eq. 14 carries `- S·P2·dy/dt`, chamber 1's sign: it would
//! make chamber 2 lose pressure while the piston compresses it.
//!
//! Assumption (the paper's): air leaving a chamber also carries enthalpy
//! at T_a ("the same air temperature T_a along the whole flowing path").
//! The chamber's own temperature, T = P·V/(m·R), drifts away from T_a under
//! compression; it is reported (from the air mass, integrated separately)
//! but does not feed back. This is the default form; the energy
//! equation with outflow at the chamber's own temperature and wall heat
//! is [`Air::pressure_rate_energy`], chosen by
//! [`super::thermal::ThermalModel`].
//!
//! With the energy equation the temperature is a state too, carried as
//! the pair (P, m): T = P·V/(m·R) is exact at every instant, so a third
//! variable per chamber would only add a constraint to drift from.

use serde::{Deserialize, Serialize};

/// Geometry of the rodless slide: one piston area for both chambers.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Geometry {
    /// Piston area S_P [m²].
    pub area: f64,
    /// Stroke c [m].
    pub stroke: f64,
    /// Dead volume V_P0 of each chamber at its end of stroke [m³].
    pub dead_volume: f64,
    /// Tubing volume between the valve and each chamber's port [m³]: a
    /// lumped dead volume added to the chamber (0 = no tubing).
    pub tube_volume: [f64; 2],
}

impl Geometry {
    /// Volumes [V1, V2] [m³] at slide position `y` [m].
    pub fn volumes(&self, y: f64) -> [f64; 2] {
        [
            self.dead_volume + self.tube_volume[0] + self.area * y,
            self.dead_volume + self.tube_volume[1] + self.area * (self.stroke - y),
        ]
    }

    /// Volume rates [dV1/dt, dV2/dt] [m³/s] at slide velocity `v` [m/s].
    pub fn volume_rates(&self, v: f64) -> [f64; 2] {
        [self.area * v, -self.area * v]
    }
}

/// The air: ideal gas, adiabatic chambers.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Air {
    /// Adiabatic exponent χ [1].
    pub chi: f64,
    /// Gas constant R [J/(kg·K)].
    pub r: f64,
    /// Temperature T_a of the air that flows in [K].
    pub t_a: f64,
}

impl Air {
    /// dP/dt [Pa/s] of a chamber of `volume` [m³] changing at `volume_rate`
    /// [m³/s], at `pressure` [Pa], with `mass_flow_in` [kg/s] entering.
    pub fn pressure_rate(
        &self,
        volume: f64,
        volume_rate: f64,
        pressure: f64,
        mass_flow_in: f64,
    ) -> f64 {
        self.chi / volume * (mass_flow_in * self.r * self.t_a - pressure * volume_rate)
    }

    /// dP/dt [Pa/s] from the energy equation of an open chamber:
    ///
    /// ```text
    /// d(P·V)/dt / (χ-1) = c_p·Σ qm_k·T_k + Q - P·dV/dt
    /// =>  dP/dt = (χ·(R·Σ qm_k·T_k - P·dV/dt) + (χ-1)·Q) / V
    /// ```
    ///
    /// `enthalpy_flow` is Σ qm_k·T_k [kg·K/s] over the flows into the
    /// chamber (an outflow counts negative and carries the chamber's
    /// temperature), `heat` the heat flow into the air [W].
    pub fn pressure_rate_energy(
        &self,
        volume: f64,
        volume_rate: f64,
        pressure: f64,
        enthalpy_flow: f64,
        heat: f64,
    ) -> f64 {
        (self.chi * (self.r * enthalpy_flow - pressure * volume_rate) + (self.chi - 1.0) * heat)
            / volume
    }

    /// Specific heat at constant volume c_v = R/(χ-1) [J/(kg·K)].
    pub fn cv(&self) -> f64 {
        self.r / (self.chi - 1.0)
    }

    /// Internal energy U = m·c_v·T = P·V/(χ-1) [J] of a chamber.
    pub fn internal_energy(&self, pressure: f64, volume: f64) -> f64 {
        pressure * volume / (self.chi - 1.0)
    }

    /// Air mass [kg] of a chamber at `pressure`, `volume` and temperature `t`.
    pub fn mass(&self, pressure: f64, volume: f64, t: f64) -> f64 {
        pressure * volume / (self.r * t)
    }

    /// Temperature [K] of `mass` [kg] of air at `pressure` in `volume`.
    pub fn temperature(&self, pressure: f64, volume: f64, mass: f64) -> f64 {
        pressure * volume / (mass * self.r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GEO: Geometry = Geometry {
        area: 4.9087e-4,
        stroke: 0.5,
        dead_volume: 1e-5,
        tube_volume: [0.0; 2],
    };
    const AIR: Air = Air {
        chi: 1.4,
        r: 287.0,
        t_a: 293.0,
    };

    #[test]
    fn volumes_add_up_and_rates_are_their_derivatives() {
        let [v1, v2] = GEO.volumes(0.2);
        assert!((v1 + v2 - (2.0 * GEO.dead_volume + GEO.area * GEO.stroke)).abs() < 1e-18);
        let tubed = Geometry {
            tube_volume: [3e-6, 5e-6],
            ..GEO
        }
        .volumes(0.2);
        assert!((tubed[0] - v1 - 3e-6).abs() < 1e-18 && (tubed[1] - v2 - 5e-6).abs() < 1e-18);
        let h = 1e-6;
        let [a1, a2] = GEO.volumes(0.2 + h);
        let [r1, r2] = GEO.volume_rates(1.0);
        assert!(((a1 - v1) / h - r1).abs() < 1e-9 && ((a2 - v2) / h - r2).abs() < 1e-9);
        assert!(r2 < 0.0, "chamber 2 shrinks as y grows");
    }

    #[test]
    fn sealed_compression_is_isentropic() {
        // qm = 0: dP/dt = -χ P/V dV/dt, i.e. P·V^χ constant, for either
        // chamber and either direction. Integrated by small explicit steps.
        for v in [0.5, -0.5] {
            let (mut y, mut p) = (0.25, [5e5, 5e5]);
            let inv = |y: f64, p: [f64; 2]| {
                let vol = GEO.volumes(y);
                [p[0] * vol[0].powf(1.4), p[1] * vol[1].powf(1.4)]
            };
            let start = inv(y, p);
            let dt = 1e-6;
            for _ in 0..200_000 {
                // midpoint rule
                let rate = |y: f64, p: [f64; 2]| {
                    let vol = GEO.volumes(y);
                    let dv = GEO.volume_rates(v);
                    [
                        AIR.pressure_rate(vol[0], dv[0], p[0], 0.0),
                        AIR.pressure_rate(vol[1], dv[1], p[1], 0.0),
                    ]
                };
                let k = rate(y, p);
                let pm = [p[0] + 0.5 * dt * k[0], p[1] + 0.5 * dt * k[1]];
                let k2 = rate(y + 0.5 * dt * v, pm);
                p = [p[0] + dt * k2[0], p[1] + dt * k2[1]];
                y += dt * v;
            }
            let end = inv(y, p);
            for i in 0..2 {
                assert!(
                    (end[i] / start[i] - 1.0).abs() < 1e-6,
                    "v = {v}, chamber {}: {}",
                    i + 1,
                    end[i] / start[i]
                );
            }
            // chamber 2 is compressed when y grows
            assert_eq!(p[1] > 5e5, v > 0.0);
            assert_eq!(p[0] > 5e5, v < 0.0);
        }
    }

    #[test]
    fn filling_a_fixed_volume_stores_chi_times_the_isothermal_mass() {
        // Adiabatic filling at fixed volume: dP = χ·R·T_a·dm/V, so the gas
        // ends up hotter than T_a, at T = χ·T_a in the limit of a large
        // pressure rise. Checked through the rate.
        let vol = 1e-4;
        let dp = AIR.pressure_rate(vol, 0.0, 1e5, 1e-3);
        assert!((dp - 1.4 * 287.0 * 293.0 * 1e-3 / vol).abs() < 1e-6 * dp);
        let m = AIR.mass(2e5, vol, 300.0);
        assert!((AIR.temperature(2e5, vol, m) - 300.0).abs() < 1e-12);
    }
}
