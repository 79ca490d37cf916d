//! Which energy balance the chambers obey, and the heat their air
//! exchanges with the walls.
//!
//! - [`ThermalModel::InflowTemperature`] (the default, the paper's): every
//!   flow carries enthalpy at T_a, in or out, and no heat crosses the
//!   walls (eqs. 13-14). Simple and what the paper's numbers come from,
//!   but a chamber that exhausts keeps "losing" air at T_a while its own
//!   air has expanded and cooled: the temperatures the states imply fall
//!   to ~265 K in the default run.
//! - [`ThermalModel::EnergyEquation`]: the first law per chamber. Inflow
//!   carries the temperature of where it comes from (the supply, or the
//!   atmosphere behind the exhaust, both at T_a), outflow the chamber's
//!   own T = P·V/(m·R); the flow rate itself scales with 1/√T of its
//!   upstream side (eq. 11's √T_a becomes √T_up); the wall adds
//!   Q = hA·(T_wall - T).
//!
//! The wall: one lumped coefficient hA [W/K] per chamber, constant
//! (assumption: convection coefficient h ≈ 25 W/(m²·K) for air moving in
//! a small cylinder, times the bore wall of a 25 mm chamber at half stroke,
//! π·25 mm·250 mm + the piston face ≈ 0.02 m²: hA ≈ 0.5 W/K). A sealed
//! chamber at rest then relaxes to T_wall with the time constant
//! τ = m·c_v/hA: 1.6 s for 1.1 g of air (7 bar, half stroke), far slower
//! than a positioning stroke, which is why the strokes are nearly
//! adiabatic. The wall itself is a heat sink at T_wall (its heat capacity
//! is hundreds of times the air's).

use serde::{Deserialize, Serialize};

/// The energy balance of the chambers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ThermalModel {
    /// Paper eqs. 13-14: enthalpy at T_a in and out, no wall heat.
    #[default]
    InflowTemperature,
    /// The first law with outflow at the chamber temperature and wall heat.
    EnergyEquation,
}

impl ThermalModel {
    /// The FMU's `thermal_model` code: 0 the paper's form, 1 the energy
    /// equation.
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::InflowTemperature),
            1 => Some(Self::EnergyEquation),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Thermal {
    pub model: ThermalModel,
    /// Wall heat-transfer coefficient times area hA of each chamber [W/K].
    pub h_a: f64,
    /// Wall temperature T_wall [K].
    pub t_wall: f64,
}

impl Thermal {
    /// Heat flow [W] from the wall into air at temperature `t` [K].
    pub fn wall_heat(&self, t: f64) -> f64 {
        self.h_a * (self.t_wall - t)
    }

    /// Time constant [s] with which `mass` [kg] of air at a fixed volume
    /// relaxes to the wall temperature, with specific heat `cv`
    /// [J/(kg·K)]: m·c_v·dT/dt = hA·(T_wall - T).
    pub fn relaxation_time(&self, mass: f64, cv: f64) -> f64 {
        mass * cv / self.h_a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_map_to_models_and_others_are_refused() {
        assert_eq!(
            ThermalModel::from_code(0),
            Some(ThermalModel::InflowTemperature)
        );
        assert_eq!(
            ThermalModel::from_code(1),
            Some(ThermalModel::EnergyEquation)
        );
        assert_eq!(ThermalModel::from_code(2), None);
        assert_eq!(ThermalModel::default(), ThermalModel::InflowTemperature);
    }

    #[test]
    fn wall_heat_flows_from_hot_to_cold() {
        let w = Thermal {
            model: ThermalModel::EnergyEquation,
            h_a: 0.5,
            t_wall: 293.0,
        };
        assert_eq!(w.wall_heat(293.0), 0.0);
        assert!((w.wall_heat(273.0) - 10.0).abs() < 1e-12);
        assert!(w.wall_heat(313.0) < 0.0);
        // the documented figure: 1.1 g of air, c_v = 717.5 J/(kg K)
        let tau = w.relaxation_time(1.1e-3, 287.0 / 0.4);
        assert!((tau - 1.5785).abs() < 1e-3, "{tau}");
    }
}
