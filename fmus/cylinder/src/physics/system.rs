//! The whole cylinder as one hybrid ODE: states, right-hand side, event
//! indicators and event handling. Orifices, chambers and slide form one
//! stiff loop and are solved together (DESIGN.md).
//!
//! ```text
//! chamber i:  qm_i = qm(S_supply_i, P_a -> P_i) - qm_series(S_i_exhaust, S_throttle_i, P_i -> P_0)
//!             dP_i/dt = χ/V_i (qm_i R T_a - P_i dV_i/dt)              (eqs. 10-14)
//!             dm_i/dt = qm_i                                          (air mass, bookkeeping)
//! slide:      dy/dt = v,  m_r dv/dt = (P1-P2) S - F_r - c_η v - F_dry (eq. 15 + friction, brake)
//! brake:      dp_b/dt = (opening - p_b)/τ                              (brake chamber, normalised)
//! ```
//!
//! With the energy equation ([`ThermalModel::EnergyEquation`]) the pressure
//! rate is the first law instead, with T_i = P_i V_i/(m_i R):
//!
//! ```text
//! dP_i/dt = (χ (R Σ_k qm_k T_k - P_i dV_i/dt) + (χ-1) hA (T_wall - T_i)) / V_i
//! ```
//!
//! each flow k into the chamber carrying the temperature of its upstream
//! side (T_a from the supply or the atmosphere, T_i out of the chamber)
//! and scaled by √(T_a/T_up) (eq. 11's √T of the upstream air).
//!
//! Assumption: the meter-out throttles sit behind the valve's exhaust
//! edges (throttling silencers in the exhaust ports 3 and 5), so they act
//! on the exhaust flow only; air pushed back to the supply in the
//! pressure-centre position passes the supply edge alone.

use serde::{Deserialize, Serialize};

use super::brake::Brake;
use super::chamber::{Air, Geometry};
use super::friction::Friction;
use super::motion::{drive_force, Contact, Motion, Slide};
use super::orifice::FlowLaw;
use super::series::{series_flow, SeriesFlow};
use super::thermal::{Thermal, ThermalModel};

/// Everything constant during a step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Params {
    pub geometry: Geometry,
    pub air: Air,
    /// The law of the valve edges.
    pub law: FlowLaw,
    /// The law of the meter-out throttles (the edges' law unless the
    /// throttles have a b of their own).
    pub throttle_law: FlowLaw,
    pub thermal: Thermal,
    /// Atmospheric pressure P_0 [Pa], behind the exhaust throttles.
    pub p_0: f64,
    /// Meter-out throttle sections [chamber 1, chamber 2] [m²].
    pub throttle: [f64; 2],
    pub slide: Slide,
    pub friction: Friction,
    pub brake: Brake,
}

/// The inputs at one instant (held over a step, or moved along the
/// host's input derivatives: `crate::fmu`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Inputs {
    /// Valve sections supply -> chamber [1, 2] [m²].
    pub supply: [f64; 2],
    /// Valve sections chamber -> exhaust [1, 2] [m²].
    pub exhaust: [f64; 2],
    /// Brake valve opening, 1 = brake port pressurised [1].
    pub brake_opening: f64,
    /// Resistant force F_r [N] (positive opposes +y).
    pub f_r: f64,
    /// Supply pressure P_a [Pa].
    pub p_a: f64,
}

/// The continuous state, in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Slide position y [m].
    pub y: f64,
    /// Slide velocity v [m/s].
    pub v: f64,
    /// Chamber pressures [Pa].
    pub p: [f64; 2],
    /// Chamber air masses [kg].
    pub m: [f64; 2],
    /// Brake chamber pressure, normalised [1].
    pub brake: f64,
}

pub const N_STATES: usize = 7;

/// The solver works on the state divided by these: each component is
/// then of order 1, which (a) makes the absolute tolerance rtol·scale, a
/// sensible accuracy per component (0.1 µm for rtol = 1e-6 on y, 0.1 Pa on
/// the pressures, 1e-10 kg on the masses) and (b) keeps the export layer's
/// finite-difference Jacobian honest: it perturbs every state by
/// √eps·‖x‖, which with pressures in Pa (‖x‖ ~ 1e6) would move y by a
/// centimetre and v by a centimetre per second, across the Stribeck
/// curve.
pub const SCALE: [f64; N_STATES] = [0.1, 1.0, 1e5, 1e5, 1e-4, 1e-4, 1.0];

impl State {
    pub fn to_scaled(&self, x: &mut [f64]) {
        let raw = [
            self.y, self.v, self.p[0], self.p[1], self.m[0], self.m[1], self.brake,
        ];
        for ((x, r), s) in x.iter_mut().zip(raw).zip(SCALE) {
            *x = r / s;
        }
    }

    pub fn from_scaled(x: &[f64]) -> Self {
        // An array, not a Vec: this runs in every right-hand side, and a
        // doStep must not allocate.
        let r: [f64; N_STATES] = std::array::from_fn(|i| x[i] * SCALE[i]);
        Self {
            y: r[0],
            v: r[1],
            p: [r[2], r[3]],
            m: [r[4], r[5]],
            brake: r[6],
        }
    }
}

/// The discrete state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Modes {
    pub motion: Motion,
    pub brake_engaged: bool,
    /// The engaged brake's pads have bitten (its engagement travel is used up).
    pub brake_bitten: bool,
    /// Slide position where the brake engaged [m].
    pub brake_anchor: f64,
}

/// Mass flows of both chambers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flows {
    /// From the supply into each chamber [kg/s].
    pub supply: [f64; 2],
    /// Out of each chamber to the atmosphere, through edge and throttle.
    pub exhaust: [SeriesFlow; 2],
    /// Net flow into each chamber [kg/s].
    pub net: [f64; 2],
    /// Σ qm·T of the flows into each chamber [kg·K/s] (energy equation
    /// only; the paper's form carries T_a: net·T_a).
    pub enthalpy: [f64; 2],
}

/// Number of event indicators: brake switch, the five of the slide, the
/// brake's bite.
pub const N_EVENTS: usize = 7;
pub const EVENT_NAMES: [&str; N_EVENTS] = [
    "brake switch",
    "breakaway +",
    "breakaway -",
    "velocity reversal",
    "lower end stop",
    "upper end stop",
    "brake bite",
];

/// Outputs that follow from state, modes and inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    pub flows: Flows,
    /// dv/dt [m/s²].
    pub a: f64,
    /// Friction + brake force on the slide, +y positive [N].
    pub f_friction: f64,
}

impl Params {
    // Inlined into the right-hand side as before the energy equation
    // existed: out of line (LLVM's choice once it grew the thermal branch,
    // #[inline] did not change it) the cylinder's doStep cost 1.5 % more
    // instructions (callgrind over fmu-bench), inlined 1.0 %.
    #[inline(always)]
    pub fn flows(&self, u: &Inputs, s: &State) -> Flows {
        let mut supply = [0.0; 2];
        let mut exhaust = [SeriesFlow {
            mass_flow: 0.0,
            p_mid: self.p_0,
        }; 2];
        let mut net = [0.0; 2];
        for i in 0..2 {
            supply[i] = self.law.mass_flow(u.supply[i], u.p_a, s.p[i]);
            exhaust[i] = series_flow(
                &self.law,
                &self.throttle_law,
                u.exhaust[i],
                self.throttle[i],
                s.p[i],
                self.p_0,
            );
            net[i] = supply[i] - exhaust[i].mass_flow;
        }
        let mut flows = Flows {
            supply,
            exhaust,
            net,
            enthalpy: [0.0; 2],
        };
        if self.thermal.model == ThermalModel::EnergyEquation {
            self.at_chamber_temperatures(&mut flows, s);
        }
        flows
    }

    /// The flows of the energy equation from those of the laws (set up
    /// for air at T_a upstream): a flow out of a chamber at T_i passes
    /// √(T_a/T_i) of it and carries T_i, a flow in carries T_a. Between
    /// the exhaust edge and the throttle the air keeps T_i (isenthalpic
    /// throttling of an ideal gas), so both sections scale alike and p_mid
    /// is unchanged. Out of line: the default path carries only the
    /// branch.
    #[inline(never)]
    fn at_chamber_temperatures(&self, flows: &mut Flows, s: &State) {
        let t_a = self.air.t_a;
        let temps = self.temperatures(s);
        for (i, t_i) in temps.into_iter().enumerate() {
            let out_factor = (t_a / t_i).sqrt();
            let supply = &mut flows.supply[i];
            let exhaust = &mut flows.exhaust[i].mass_flow;
            if *supply < 0.0 {
                *supply *= out_factor;
            }
            if *exhaust > 0.0 {
                *exhaust *= out_factor;
            }
            let t_supply = if *supply > 0.0 { t_a } else { t_i };
            let t_exhaust = if *exhaust > 0.0 { t_i } else { t_a };
            flows.net[i] = *supply - *exhaust;
            flows.enthalpy[i] = *supply * t_supply - *exhaust * t_exhaust;
        }
    }

    /// Air temperatures [T1, T2] [K] the state implies, P·V/(m·R).
    pub fn temperatures(&self, s: &State) -> [f64; 2] {
        let vol = self.geometry.volumes(s.y);
        [0, 1].map(|i| self.air.temperature(s.p[i], vol[i], s.m[i]))
    }

    /// Dry force held at rest now: friction plus engaged brake [N].
    pub fn static_limit(&self, modes: &Modes, s: &State) -> f64 {
        self.friction.static_limit()
            + self
                .brake
                .static_limit(modes.brake_engaged, modes.brake_bitten, s.brake)
    }

    /// Magnitude of the dry force while sliding at `speed` [N].
    pub fn dry_sliding(&self, modes: &Modes, s: &State, speed: f64) -> f64 {
        self.friction.sliding(speed)
            + self
                .brake
                .sliding_force(modes.brake_engaged, modes.brake_bitten, s.brake)
    }

    pub fn drive(&self, u: &Inputs, s: &State) -> f64 {
        drive_force(s.p[0], s.p[1], self.geometry.area, u.f_r)
    }

    /// The time derivative of the state.
    pub fn derivatives(&self, u: &Inputs, modes: &Modes, s: &State) -> State {
        let flows = self.flows(u, s);
        let moving = !matches!(modes.motion, Motion::Stuck(_));
        let v = if moving { s.v } else { 0.0 };
        let vol = self.geometry.volumes(s.y);
        let dvol = self.geometry.volume_rates(v);
        let dv = self.slide.acceleration(
            modes.motion,
            v,
            self.drive(u, s),
            self.dry_sliding(modes, s, v.abs()),
        );
        let p = match self.thermal.model {
            ThermalModel::InflowTemperature => [0, 1].map(|i| {
                self.air
                    .pressure_rate(vol[i], dvol[i], s.p[i], flows.net[i])
            }),
            ThermalModel::EnergyEquation => {
                let temps = self.temperatures(s);
                [0, 1].map(|i| {
                    self.air.pressure_rate_energy(
                        vol[i],
                        dvol[i],
                        s.p[i],
                        flows.enthalpy[i],
                        self.thermal.wall_heat(temps[i]),
                    )
                })
            }
        };
        State {
            y: v,
            v: dv,
            p,
            m: flows.net,
            brake: self.brake.pressure_rate(u.brake_opening, s.brake),
        }
    }

    pub fn indicators(&self, u: &Inputs, modes: &Modes, s: &State) -> [f64; N_EVENTS] {
        let m = self.slide.indicators(
            modes.motion,
            s.y,
            s.v,
            self.drive(u, s),
            self.static_limit(modes, s),
        );
        [
            Brake::switch_indicator(modes.brake_engaged, s.brake),
            m[0],
            m[1],
            m[2],
            m[3],
            m[4],
            self.brake.bite_indicator(
                modes.brake_engaged,
                modes.brake_bitten,
                modes.brake_anchor,
                s.y,
            ),
        ]
    }

    /// Handle the event of indicator `index`: switch modes, reset the
    /// state where the physics jumps (impact, stick).
    pub fn on_event(&self, u: &Inputs, modes: &mut Modes, s: &mut State, index: usize) {
        match index {
            0 => {
                let was = modes.brake_engaged;
                modes.brake_engaged = Brake::engaged_after(was, s.brake);
                if modes.brake_engaged && !was {
                    modes.brake_anchor = s.y;
                    modes.brake_bitten = self.brake.bites_at_once();
                }
                self.settle(u, modes, s);
            }
            6 => {
                modes.brake_bitten = true;
                self.settle(u, modes, s);
            }
            1 | 2 => {
                modes.motion =
                    self.slide
                        .at_rest(s.y, self.drive(u, s), self.static_limit(modes, s))
            }
            3 => {
                s.v = 0.0;
                modes.motion =
                    self.slide
                        .at_rest(s.y, self.drive(u, s), self.static_limit(modes, s));
            }
            4 | 5 => {
                // Plastic impact on the stop.
                s.y = if index == 4 { 0.0 } else { self.slide.stroke };
                s.v = 0.0;
                modes.motion =
                    self.slide
                        .at_rest(s.y, self.drive(u, s), self.static_limit(modes, s));
            }
            _ => unreachable!("no event indicator {index}"),
        }
    }

    /// Make the modes consistent with the state and the current inputs:
    /// at the start, at every communication point (inputs and tunable
    /// parameters may have jumped, e.g. a force that now beats the static
    /// limit: its indicator would start positive and never cross) and
    /// after a brake switch.
    pub fn settle(&self, u: &Inputs, modes: &mut Modes, s: &mut State) {
        let c = self.slide.stroke;
        if (s.y <= 0.0 && s.v < 0.0) || (s.y >= c && s.v > 0.0) {
            s.y = s.y.clamp(0.0, c);
            s.v = 0.0;
        }
        let drive = self.drive(u, s);
        let limit = self.static_limit(modes, s);
        modes.motion = match modes.motion {
            Motion::Stuck(_) => self.slide.at_rest(s.y, drive, limit),
            Motion::Sliding(d) if s.v * f64::from(d) <= 0.0 => {
                s.v = 0.0;
                self.slide.at_rest(s.y, drive, limit)
            }
            Motion::Sliding(_) | Motion::Free => self.slide.moving(s.y, s.v, drive, limit),
        };
        if matches!(modes.motion, Motion::Stuck(_)) {
            s.v = 0.0;
        }
    }

    pub fn outputs(&self, u: &Inputs, modes: &Modes, s: &State) -> Outputs {
        let flows = self.flows(u, s);
        let rate = self.derivatives(u, modes, s);
        let drive = self.drive(u, s);
        let limit = self.static_limit(modes, s);
        let f_friction = match modes.motion {
            Motion::Free => -self.slide.c_eta * s.v,
            Motion::Sliding(d) => {
                -self.slide.c_eta * s.v - f64::from(d) * self.dry_sliding(modes, s, s.v.abs())
            }
            // Into a stop the stop reacts; otherwise friction and brake hold.
            Motion::Stuck(Contact::Lower) if drive < 0.0 => 0.0,
            Motion::Stuck(Contact::Upper) if drive > 0.0 => 0.0,
            Motion::Stuck(_) => -drive.clamp(-limit, limit),
        };
        Outputs {
            flows,
            a: rate.v,
            f_friction,
        }
    }
}
