//! The whole valve as a hybrid ODE system: two solenoids (flux states), one
//! spool (position, velocity, mode), the metering edges as outputs.
//!
//! States x = [φ1, φ2, z, v]. Solenoid 1 pulls the spool towards +z (its
//! gap d - z closes), solenoid 2 towards -z (gap d + z); the 3/2 valve has
//! solenoid 1 only (φ2 stays 0).
//!
//! Event indicators (never identically zero, see [`Valve::event_indicators`]):
//! - moving: 0 = velocity·dir (spool comes to rest), 1 = distance to the
//!   stop ahead, 2 = distance to the centre ahead (5/3, else 1);
//! - held: 0 = upper holding limit - driving force, 1 = driving force -
//!   lower holding limit (1 where the limit is infinite), 2 = 1.

use fmu_export::ode::{EventAction, Integrator, Method, OdeModel};
use fmu_export::StepContext;
use serde::{Deserialize, Serialize};

use super::electromagnet::Electromagnet;
use super::metering::{Metering, Sections};
use super::spool::{Layout, Mode, Place, Spool};

/// Valve configuration (FMU parameter `configuration`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Configuration {
    /// 0: 5/3 pressure centre, two solenoids (DPa).
    FiveThree = 0,
    /// 1: 3/2 single solenoid, spring return (DPf).
    ThreeTwo = 1,
}

/// Every parameter of the valve, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveParams {
    pub configuration: Configuration,
    pub magnet: Electromagnet,
    pub spool: Spool,
    pub metering: Metering,
}

impl ValveParams {
    /// The default design (crate docs: how it gives t_1 ≈ 8 ms and full
    /// opening ≈ 15 ms at 24 V). The only place these numbers are written:
    /// the FMU's start values are read from here.
    pub const DEFAULT: Self = Self {
        configuration: Configuration::FiveThree,
        magnet: Electromagnet {
            resistance: 116.0,
            turns: 7350.0,
            pole_area: 5.0e-5,
            air_gap: 3.0e-3,
            core_length: 50.0e-3,
            mu_r: 1000.0,
            mu_r_sat: 1.0,
            b_sat: 0.7,
            eddy: 0.2,
        },
        spool: Spool {
            layout: Layout::Centred,
            mass: 0.012,
            preload: 1.7,
            rate: 300.0,
            friction: 0.25,
            viscous: 0.0,
            stroke: 1.6e-3,
        },
        metering: Metering {
            nominal_diameter: 4.0e-3,
            spool_diameter: 6.0e-3,
            land_length: 1.0e-3,
            port_length: 0.6e-3,
            conductance: 0.0,
        },
    };
}

impl Default for ValveParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ValveParams {
    /// Force the spool must overcome to leave its rest position, F_0 of
    /// section 3 (spring preload + friction) [N].
    pub fn breakaway_force(&self) -> f64 {
        self.spool.preload + self.spool.friction
    }

    /// Pull-in flux φ0 = sqrt(2 μ0 A F_0) [Wb].
    pub fn pull_in_flux(&self) -> f64 {
        self.magnet.flux_for_force(self.breakaway_force())
    }

    fn has_second_solenoid(&self) -> bool {
        self.configuration == Configuration::FiveThree
    }
}

/// The valve integrates at this fraction of the host's tolerance. At the
/// host's own (1e-7) the ROS34PW2 error in the spool's switching times
/// showed in the paper run's final position at the sub-µm level, where the
/// co-simulation is compared with the monolithic reference (its gap must
/// shrink when the step halves): 0.43 µm at h = 1 ms, 0.58 µm at 0.5 ms.
/// At a tenth of it the gaps are 0.43 / 0.33 / 0.18 µm at 1 / 0.5 /
/// 0.25 ms, and at a hundredth 0.42 / 0.34 / 0.20 µm: the valve's solver
/// error then sits below the coupling error, and a hundredth would only
/// cost steps.
pub const VALVE_TOLERANCE_FACTOR: f64 = 0.1;

/// The valve's continuous and discrete state, its inputs, and the
/// integrator memory: everything `fmu_export::ode::integrate` needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Valve {
    pub params: ValveParams,
    /// Coil voltages u1, u2 [V] (u2 ignored by the 3/2 valve).
    pub u: [f64; 2],
    /// Magnetic fluxes φ1, φ2 [Wb].
    pub phi: [f64; 2],
    /// Spool position z [m] and velocity [m/s].
    pub z: f64,
    pub v: f64,
    pub mode: Mode,
    pub integrator: Integrator,
}

impl Default for Valve {
    fn default() -> Self {
        Self::new(ValveParams::default())
    }
}

impl Valve {
    /// De-energised valve at rest (z = 0, no flux).
    pub fn new(params: ValveParams) -> Self {
        let mut valve = Self {
            params,
            u: [0.0; 2],
            phi: [0.0; 2],
            z: 0.0,
            v: 0.0,
            mode: Mode::Held(Place::LowerStop),
            // ROS34PW2 at a tolerance below the host's: see
            // VALVE_TOLERANCE_FACTOR.
            integrator: Integrator::with_method(Method::Rosenbrock34)
                .with_tolerance_factor(VALVE_TOLERANCE_FACTOR),
        };
        valve.mode = params.spool.settle(0.0, 0.0, None);
        valve
    }

    /// Air gaps of solenoids 1 and 2 at spool position `z` [m].
    pub fn gaps(&self, z: f64) -> [f64; 2] {
        let d = self.params.magnet.air_gap;
        [d - z, d + z]
    }

    /// Net magnetic force towards +z [N] for fluxes `phi`.
    pub fn magnetic_force(&self, phi: [f64; 2]) -> f64 {
        let m = &self.params.magnet;
        m.force(phi[0])
            - if self.params.has_second_solenoid() {
                m.force(phi[1])
            } else {
                0.0
            }
    }

    /// Coil currents i1, i2 [A] (eq. 2).
    pub fn currents(&self) -> [f64; 2] {
        let g = self.gaps(self.z);
        let m = &self.params.magnet;
        [m.current(self.phi[0], g[0]), m.current(self.phi[1], g[1])]
    }

    /// Flow sections at the current spool position.
    pub fn sections(&self) -> Sections {
        self.sections_at(self.z)
    }

    /// Flow sections at spool position `z` (a pure function of the state,
    /// for a host that integrates the valve inside a larger system and
    /// needs the sections at the solver's trial states).
    pub fn sections_at(&self, z: f64) -> Sections {
        match self.params.configuration {
            Configuration::FiveThree => self.params.metering.five_three(z),
            Configuration::ThreeTwo => self.params.metering.three_two(z),
        }
    }

    /// Rates of the flow sections at spool position `z` moving at `dz`
    /// (dA/dt = dA/dz dz/dt, exact: the edges are linear in z).
    pub fn sections_rate_at(&self, z: f64, dz: f64) -> Sections {
        match self.params.configuration {
            Configuration::FiveThree => self.params.metering.five_three_rate(z, dz),
            Configuration::ThreeTwo => self.params.metering.three_two_rate(z, dz),
        }
    }

    /// Second time derivatives of the flow sections at spool position `z`
    /// moving at `dz` with acceleration `ddz` (d²A/dt² = dA/dz d²z/dt²:
    /// the edges are linear in z, d²A/dz² is zero off their corners).
    pub fn sections_acceleration_at(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let m = &self.params.metering;
        match self.params.configuration {
            Configuration::FiveThree => m.five_three_acceleration(z, dz, ddz),
            Configuration::ThreeTwo => m.three_two_acceleration(z, dz, ddz),
        }
    }

    /// d(section)/dz of each edge at `z`, on the side the spool moves
    /// into (`dz`, or `ddz` from rest): a section's n-th time derivative is
    /// this times z's (the edges are linear in z).
    pub fn sections_slope_at(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let m = &self.params.metering;
        match self.params.configuration {
            Configuration::FiveThree => m.five_three_slopes(z, dz, ddz),
            Configuration::ThreeTwo => m.three_two_slopes(z, dz, ddz),
        }
    }

    /// Voltage actually applied to coil `k` (the 3/2 valve has no coil 2).
    fn voltage(&self, u: [f64; 2], k: usize) -> f64 {
        if k == 1 && !self.params.has_second_solenoid() {
            0.0
        } else {
            u[k]
        }
    }

    /// The derivatives at states `x` with coil voltages `u` (the held
    /// ones, or inputs set since the step: the output derivatives).
    pub fn derivatives_with(&self, u: [f64; 2], x: &[f64], dx: &mut [f64]) {
        let (phi, z, v) = ([x[0], x[1]], x[2], x[3]);
        let g = self.gaps(z);
        let m = &self.params.magnet;
        dx[0] = m.flux_rate(self.voltage(u, 0), phi[0], g[0]);
        dx[1] = if self.params.has_second_solenoid() {
            m.flux_rate(self.voltage(u, 1), phi[1], g[1])
        } else {
            0.0
        };
        match self.mode {
            Mode::Moving { .. } => {
                dx[2] = v;
                dx[3] = self
                    .params
                    .spool
                    .acceleration(self.magnetic_force(phi), z, v, self.mode);
            }
            Mode::Held(_) => {
                dx[2] = 0.0;
                dx[3] = 0.0;
            }
        }
    }

    /// Re-decide the mode at a rest state (after an event, or when a step
    /// begins); `forbid` as in [`Spool::settle`].
    fn settle(&mut self, forbid: Option<i8>) {
        self.v = 0.0;
        let f_mag = self.magnetic_force(self.phi);
        self.mode = self.params.spool.settle(f_mag, self.z, forbid);
    }

    /// Repair what a step boundary may leave inconsistent: a held spool
    /// whose force is already outside its holding range (a root the solver
    /// could not see because the indicator started past zero), or a moving
    /// spool whose velocity already points against its mode.
    ///
    /// Called where a step begins, so it also tells the integrator where
    /// the dynamics jumped since the last step: a switched coil voltage
    /// (the controller's outputs are piecewise constant) or a new mode.
    pub fn make_consistent(&mut self) {
        self.integrator.reset_on_jump(self.u);
        let s = self.params.spool;
        let before = (self.mode, self.z, self.v);
        self.z = self.z.clamp(s.lower_stop(), s.upper_stop());
        match self.mode {
            Mode::Held(_) => self.settle(None),
            Mode::Moving { dir, .. } if self.v * f64::from(dir) < 0.0 => self.settle(Some(dir)),
            Mode::Moving { .. } => {}
        }
        if (self.mode, self.z, self.v) != before {
            self.integrator.reset();
        }
    }
}

impl OdeModel for Valve {
    fn n_states(&self) -> usize {
        4
    }

    fn n_events(&self) -> usize {
        3
    }

    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&[self.phi[0], self.phi[1], self.z, self.v]);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.phi = [x[0], x[1]];
        self.z = x[2];
        self.v = x[3];
    }

    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        self.derivatives_with(self.u, x, dx);
    }

    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        let s = &self.params.spool;
        let (z, v) = (x[2], x[3]);
        match self.mode {
            Mode::Moving { dir, to_centre } => {
                let d = f64::from(dir);
                g[0] = v * d;
                g[1] = if dir > 0 {
                    s.upper_stop() - z
                } else {
                    z - s.lower_stop()
                };
                g[2] = if to_centre { -d * z } else { 1.0 };
            }
            Mode::Held(place) => {
                let (lo, hi) = s.holding_range(place);
                let f = s.rest_force(self.magnetic_force([x[0], x[1]]), z);
                g[0] = if hi.is_finite() { hi - f } else { 1.0 };
                g[1] = if lo.is_finite() { f - lo } else { 1.0 };
                g[2] = 1.0;
            }
        }
    }

    fn on_event(&mut self, cx: &StepContext, t: f64, x: &mut [f64], index: usize) -> EventAction {
        self.set_states(x);
        let s = self.params.spool;
        let before = self.mode;
        match (self.mode, index) {
            // Velocity reached zero: held by friction, or moving back.
            (Mode::Moving { dir, .. }, 0) => self.settle(Some(dir)),
            // End stop: inelastic impact (A-SP2).
            (Mode::Moving { dir, .. }, 1) => {
                self.z = if dir > 0 {
                    s.upper_stop()
                } else {
                    s.lower_stop()
                };
                self.settle(Some(dir));
            }
            // Back at the centre of the 5/3 valve (A-SP3).
            // The spool may leave again at once, either way (e.g. u1 -> u2).
            (Mode::Moving { .. }, _) => {
                self.z = 0.0;
                self.settle(None);
            }
            // Holding limit crossed: the root lies where the force equals
            // the limit, so start in the direction of that limit directly
            // (re-deciding there could fall back to "held" by round-off).
            (Mode::Held(_), 0) => {
                self.v = 0.0;
                self.mode = s.start(self.z, 1);
            }
            (Mode::Held(_), _) => {
                self.v = 0.0;
                self.mode = s.start(self.z, -1);
            }
        }
        cx.log_event(|| {
            format!(
                "spool at t = {t}: {before:?} -> {:?} at z = {} m",
                self.mode, self.z
            )
        });
        self.states(x);
        EventAction::Continue
    }

    fn nominals(&self, nominal: &mut [f64]) {
        let phi = self.params.magnet.saturation_flux();
        nominal.copy_from_slice(&[phi, phi, self.params.spool.stroke, 0.1]);
    }

    /// Time enters the derivatives and indicators only through the inputs:
    /// autonomous while they are held over the step. Input interpolation
    /// must call `integrator.set_inputs_vary(true)` while an input ramps.
    fn autonomous(&self) -> bool {
        !self.integrator.inputs_vary()
    }

    fn integrator(&mut self) -> &mut Integrator {
        &mut self.integrator
    }
}

#[cfg(test)]
mod tests;
