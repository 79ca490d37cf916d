//! The FMU: variable table (names fixed by the system interface), parameter
//! checks, and the hand-over of [`crate::physics::system`] to the export
//! layer's stiff integrator.

use fmu_export::checks::{declared_bounds, non_negative, positive};
use fmu_export::ode::{self, EventAction, Integrator, Method, OdeModel};
use fmu_export::{
    ContinuousState, FmuModel, InitialDependencies, InputRamps, Model, ModelError, ModelExchange,
    StepContext, StepOutcome,
};
use serde::{Deserialize, Serialize};

use crate::physics::brake::Brake;
use crate::physics::chamber::{Air, Geometry};
use crate::physics::friction::Friction;
use crate::physics::motion::{Motion, Slide};
use crate::physics::orifice::{critical_ratio, section_of_conductance, FlowLaw, Shape};
use crate::physics::system::{Inputs, Modes, Params, State, EVENT_NAMES, N_EVENTS, N_STATES};
use crate::physics::thermal::{Thermal, ThermalModel};

/// Pneumatic linear motor MPL (rodless slide, equal areas) with meter-out
/// exhaust throttles, seal friction, end stops and the spring-applied brake
/// DF (pneutronic, after Avram et al., eqs. 10-15).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "cylinder",
    model_name = "Cylinder MPL with brake DF",
    stop_time = 1.0,
    step_size = 1e-3,
    tolerance = 1e-7
)]
pub struct Cylinder {
    // ---- inputs ---------------------------------------------------------
    /// Valve flow section supply -> chamber 1
    #[variable(vr = 0, causality = input, start = 0.0, unit = "m2", min = 0.0, max = 1e-4)]
    pub section_supply_1: f64,
    /// Valve flow section chamber 1 -> exhaust
    #[variable(vr = 1, causality = input, start = 0.0, unit = "m2", min = 0.0, max = 1e-4)]
    pub section_1_exhaust: f64,
    /// Valve flow section supply -> chamber 2
    #[variable(vr = 2, causality = input, start = 0.0, unit = "m2", min = 0.0, max = 1e-4)]
    pub section_supply_2: f64,
    /// Valve flow section chamber 2 -> exhaust
    #[variable(vr = 3, causality = input, start = 0.0, unit = "m2", min = 0.0, max = 1e-4)]
    pub section_2_exhaust: f64,
    /// Brake valve opening: 1 = brake port pressurised (brake released), 0 = vented (engaged)
    #[variable(vr = 4, causality = input, start = 0.0, unit = "1", min = 0.0, max = 1.0)]
    pub brake_opening: f64,
    /// External resistant force on the slide (positive opposes +y)
    #[variable(vr = 5, name = "F_r", causality = input, start = 0.0, unit = "N", min = -1000000.0, max = 1000000.0)]
    pub f_r: f64,
    /// Supply pressure (absolute)
    #[variable(vr = 6, name = "P_a", causality = input, start = 7e5, unit = "Pa", min = 1e4, max = 2e6)]
    pub p_a: f64,

    // ---- geometry and mass ------------------------------------------------
    /// Piston area S_P (bore 25 mm)
    #[variable(vr = 7, name = "S_P", causality = parameter, start = 4.908738521234052e-4, unit = "m2", min = 1.0e-06, max = 0.1)]
    pub s_p: f64,
    /// Stroke c
    #[variable(vr = 8, causality = parameter, start = 0.5, unit = "m", min = 0.001, max = 10.0)]
    pub stroke: f64,
    /// Dead volume V_P0 of each chamber
    #[variable(vr = 9, name = "V_P0", causality = parameter, start = 1e-5, unit = "m3", min = 1.0e-09, max = 10.0)]
    pub v_p0: f64,
    /// Moving mass m_r (piston + slide + load)
    #[variable(vr = 10, causality = parameter, start = 3.0, unit = "kg", min = 0.001, max = 10000.0)]
    pub m_r: f64,
    /// Viscous friction coefficient c_eta (eq. 15)
    #[variable(vr = 11, causality = parameter, variability = tunable, start = 60.0, unit = "N.s/m", min = 0.0, max = 100000.0)]
    pub c_eta: f64,

    // ---- friction ---------------------------------------------------------
    /// Dry friction (Coulomb + Stribeck + sticking) on; off = the paper's idealised eq. 15
    #[variable(vr = 12, causality = parameter, start = true)]
    pub friction_on: bool,
    /// Coulomb friction force F_C
    #[variable(vr = 13, name = "F_coulomb", causality = parameter, variability = tunable, start = 20.0, unit = "N", min = 0.0, max = 100000.0)]
    pub f_coulomb: f64,
    /// Static (breakaway) friction force F_S >= F_C
    #[variable(vr = 14, name = "F_static", causality = parameter, variability = tunable, start = 30.0, unit = "N", min = 0.0, max = 100000.0)]
    pub f_static: f64,
    /// Stribeck velocity
    #[variable(vr = 15, causality = parameter, variability = tunable, start = 0.01, unit = "m/s", min = 1.0e-06, max = 10.0)]
    pub v_stribeck: f64,

    // ---- brake ------------------------------------------------------------
    /// Brake holding force (static)
    #[variable(vr = 16, name = "F_brake_hold", causality = parameter, variability = tunable, start = 900.0, unit = "N", min = 0.0, max = 1000000.0)]
    pub f_brake_hold: f64,
    /// Brake force while the slide slides through the engaged brake (<= holding force)
    #[variable(vr = 17, name = "F_brake_slip", causality = parameter, variability = tunable, start = 900.0, unit = "N", min = 0.0, max = 1000000.0)]
    pub f_brake_slip: f64,
    /// Brake engagement time after the brake valve vents
    #[variable(vr = 18, causality = parameter, variability = tunable, start = 0.02, unit = "s", min = 1.0e-06, max = 10.0)]
    pub t_brake_engage: f64,
    /// Brake release time after the brake valve pressurises
    #[variable(vr = 19, causality = parameter, variability = tunable, start = 0.02, unit = "s", min = 1.0e-06, max = 10.0)]
    pub t_brake_release: f64,

    // ---- air and flow -----------------------------------------------------
    /// Meter-out throttle section behind the exhaust edge of chamber 1
    #[variable(vr = 20, causality = parameter, variability = tunable, start = 2e-6, unit = "m2", min = 1.0e-10, max = 0.001)]
    pub section_throttle_1: f64,
    /// Meter-out throttle section behind the exhaust edge of chamber 2
    #[variable(vr = 21, causality = parameter, variability = tunable, start = 2e-6, unit = "m2", min = 1.0e-10, max = 0.001)]
    pub section_throttle_2: f64,
    /// Choked-flow constant K of eq. 11 [sqrt(K).s/m]
    #[variable(vr = 22, name = "K", causality = parameter, start = 0.04042, min = 0.0001, max = 1.0)]
    pub k: f64,
    /// Critical pressure ratio b (eq. 12)
    #[variable(vr = 23, causality = parameter, start = 0.528, unit = "1", min = 0.01, max = 0.99)]
    pub b: f64,
    /// Pressure ratio where the laminar (linear) branch of the flow function starts
    #[variable(vr = 24, causality = parameter, start = 0.999, unit = "1", min = 0.01, max = 0.99999)]
    pub b_lam: f64,
    /// Subsonic flow function: 0 = paper eq. 12 (Saint-Venant, needs b >= critical ratio), 1 = ISO 6358 ellipse (any b)
    #[variable(vr = 25, causality = parameter, start = 0, min = 0, max = 1)]
    pub flow_law: i32,
    /// Adiabatic exponent chi
    #[variable(vr = 26, causality = parameter, start = 1.4, unit = "1", min = 1.01, max = 2.0)]
    pub chi: f64,
    /// Gas constant of air
    #[variable(vr = 27, name = "R", causality = parameter, start = 287.0, unit = "J/(kg.K)", min = 1.0, max = 10000.0)]
    pub r: f64,
    /// Air temperature T_a (the same along the whole flow path, as in the paper)
    #[variable(vr = 28, name = "T_a", causality = parameter, start = 293.0, unit = "K", min = 100.0, max = 1000.0)]
    pub t_a: f64,
    /// Atmospheric pressure P_0 behind the exhaust throttles
    #[variable(vr = 29, name = "P_0", causality = parameter, start = 1.013e5, unit = "Pa", min = 1000.0, max = 1000000.0)]
    pub p_0: f64,

    // ---- initial state ----------------------------------------------------
    /// Initial slide position (0 = blind end of chamber 1)
    #[variable(vr = 30, causality = parameter, start = 0.0, unit = "m", min = 0.0, max = 10.0)]
    pub y_start: f64,
    /// Initial slide velocity
    #[variable(vr = 31, causality = parameter, start = 0.0, unit = "m/s", min = -100.0, max = 100.0)]
    pub v_start: f64,
    /// Initial pressure in chamber 1 (default: supply, as after the pressure-centre rest position)
    #[variable(vr = 32, name = "P1_start", causality = parameter, start = 7e5, unit = "Pa", min = 1000.0, max = 10000000.0)]
    pub p1_start: f64,
    /// Initial pressure in chamber 2
    #[variable(vr = 33, name = "P2_start", causality = parameter, start = 7e5, unit = "Pa", min = 1000.0, max = 10000000.0)]
    pub p2_start: f64,

    // ---- outputs ----------------------------------------------------------
    /// Slide position
    #[variable(vr = 34, causality = output, unit = "m", depends_on = [])]
    pub y: f64,
    /// Slide velocity
    #[variable(vr = 35, causality = output, unit = "m/s", depends_on = [])]
    pub v: f64,
    /// Slide acceleration (at the end of the step, with that step's inputs)
    #[variable(vr = 36, causality = output, unit = "m/s2", depends_on = [])]
    pub a: f64,
    /// Pressure in chamber 1 (absolute)
    #[variable(vr = 37, name = "P1", causality = output, unit = "Pa", depends_on = [])]
    pub p1: f64,
    /// Pressure in chamber 2 (absolute)
    #[variable(vr = 38, name = "P2", causality = output, unit = "Pa", depends_on = [])]
    pub p2: f64,
    /// Net mass flow into chamber 1
    #[variable(vr = 39, causality = output, unit = "kg/s", depends_on = [])]
    pub qm1: f64,
    /// Net mass flow into chamber 2
    #[variable(vr = 40, causality = output, unit = "kg/s", depends_on = [])]
    pub qm2: f64,
    /// The brake holds (engaged)
    #[variable(vr = 41, causality = output, depends_on = [])]
    pub brake_engaged: bool,
    /// Friction and brake force on the slide (viscous + dry), +y positive
    #[variable(vr = 42, name = "F_friction", causality = output, unit = "N", depends_on = [])]
    pub f_friction: f64,

    // ---- locals (diagnostics) ----------------------------------------------
    /// Air mass in chamber 1
    #[variable(vr = 43, causality = local, unit = "kg")]
    pub m1: f64,
    /// Air mass in chamber 2
    #[variable(vr = 44, causality = local, unit = "kg")]
    pub m2: f64,
    /// Air temperature in chamber 1 (P V / (m R): adiabatic compression heats it)
    #[variable(vr = 45, name = "T1", causality = local, unit = "K")]
    pub t1: f64,
    /// Air temperature in chamber 2
    #[variable(vr = 46, name = "T2", causality = local, unit = "K")]
    pub t2: f64,
    /// Brake chamber pressure, normalised (0 vented .. 1 pressurised)
    #[variable(vr = 47, causality = local, unit = "1")]
    pub brake_pressure: f64,
    /// Pressure between the exhaust edge of chamber 1 and its throttle
    #[variable(vr = 48, name = "P_exhaust_1", causality = local, unit = "Pa")]
    pub p_exhaust_1: f64,
    /// Pressure between the exhaust edge of chamber 2 and its throttle
    #[variable(vr = 49, name = "P_exhaust_2", causality = local, unit = "Pa")]
    pub p_exhaust_2: f64,
    /// Motion mode: 0 free, 1 stuck, 2 at the lower stop, 3 at the upper stop, 4 sliding +, 5 sliding -
    #[variable(vr = 50, causality = local, variability = discrete)]
    pub motion_mode: i32,

    // ---- plant refinements (all off by default: the paper's model) ---------
    // (value references after the scaled states 51..=64)
    /// Chamber energy balance: 0 = paper eqs. 13-14, air in and out at T_a, no wall heat (default); 1 = energy equation: outflow at the chamber temperature, flow scaled by sqrt(T_a/T_upstream), wall heat hA_wall (T_wall - T)
    #[variable(vr = 65, causality = parameter, start = 0, min = 0, max = 1)]
    pub thermal_model: i32,
    /// Wall heat-transfer coefficient times area hA of each chamber (thermal_model = 1). Assumption: h ~ 25 W/(m2.K) over the ~0.02 m2 wall of a 25 mm chamber at half stroke; relaxation time m c_v / hA ~ 1.6 s at 7 bar
    #[variable(vr = 66, name = "hA_wall", causality = parameter, start = 0.5, unit = "W/K", min = 0.0, max = 1000.0)]
    pub h_a_wall: f64,
    /// Wall temperature T_wall the chamber air exchanges heat with (thermal_model = 1). Assumption: the room, T_a
    #[variable(vr = 67, name = "T_wall", causality = parameter, start = 293.0, unit = "K", min = 100.0, max = 1000.0)]
    pub t_wall: f64,
    /// Tubing volume between valve port and chamber 1, added to its dead volume (0 = valve on the cylinder, default). E.g. 1 m of 4 mm bore tube: 1.26e-5 m3
    #[variable(vr = 68, name = "V_tube_1", causality = parameter, start = 0.0, unit = "m3", min = 0.0, max = 1.0)]
    pub v_tube_1: f64,
    /// Tubing volume between valve port and chamber 2 (0 = none, default)
    #[variable(vr = 69, name = "V_tube_2", causality = parameter, start = 0.0, unit = "m3", min = 0.0, max = 1.0)]
    pub v_tube_2: f64,
    /// ISO 6358-1:2013 subsonic index m of the flow function (flow_law = 1): (1 - ((x - b)/(1 - b))^2)^m; 0.5 = the classical ellipse (default)
    #[variable(vr = 70, name = "m_iso", causality = parameter, start = 0.5, unit = "1", min = 0.1, max = 1.0)]
    pub m_iso: f64,
    /// Critical pressure ratio of the meter-out throttles; 0 = the valve edges' b (default). Catalogue flow controls: b ~ 0.2-0.5 (needs flow_law = 1 below 0.528)
    #[variable(vr = 71, causality = parameter, start = 0.0, unit = "1", min = 0.0, max = 0.99)]
    pub b_throttle: f64,
    /// ISO 6358 sonic conductance C of the meter-out throttle of chamber 1 (catalogue value); 0 = use section_throttle_1 (default). Replaces the section by S = C rho_0 sqrt(T_0)/K (ISO 8778 air: S [mm2] = 5.02 C [dm3/(s.bar)])
    #[variable(vr = 72, name = "C_throttle_1", causality = parameter, variability = tunable, start = 0.0, unit = "m3/(s.Pa)", min = 0.0, max = 1e-5)]
    pub c_throttle_1: f64,
    /// ISO 6358 sonic conductance C of the meter-out throttle of chamber 2; 0 = use section_throttle_2 (default)
    #[variable(vr = 73, name = "C_throttle_2", causality = parameter, variability = tunable, start = 0.0, unit = "m3/(s.Pa)", min = 0.0, max = 1e-5)]
    pub c_throttle_2: f64,
    /// Brake force rise time from pad contact to full force, linear in the venting brake pressure; 0 = full force at once (default). Assumption: a few ms for a clamping unit
    #[variable(vr = 74, causality = parameter, variability = tunable, start = 0.0, unit = "s", min = 0.0, max = 10.0)]
    pub t_brake_rise: f64,
    /// Slide travel after the brake engages before its pads bite (jaw clearance and compliance); 0 = bites at once (default)
    #[variable(vr = 75, causality = parameter, variability = tunable, start = 0.0, unit = "m", min = 0.0, max = 0.1)]
    pub brake_travel: f64,

    /// The laws with their constants (the flow function's ln/exp terms
    /// included), derived from the parameters when they are set, not on
    /// every right-hand side. Zero until initialization.
    params: Params,
    modes: Modes,
    integrator: Integrator,
    /// The inputs over the step, when the host gave their derivatives.
    ramps: InputRamps,
    /// The inputs at the communication point, as the outputs and their
    /// derivatives see them: those at the end of the last step until the
    /// host sets new ones.
    seen: Inputs,
}

/// Value references of the inputs (the order of the table above).
mod vr {
    pub const SECTIONS: [u32; 4] = [0, 1, 2, 3];
    pub const BRAKE_OPENING: u32 = 4;
    pub const F_R: u32 = 5;
    pub const P_A: u32 = 6;
    pub const Y: u32 = 34;
    pub const V: u32 = 35;
    pub const A: u32 = 36;
    pub const P1: u32 = 37;
    pub const P2: u32 = 38;
    pub const QM1: u32 = 39;
    pub const QM2: u32 = 40;
    pub const F_FRICTION: u32 = 42;
}

/// Half-width of the directional difference for the output derivatives
/// that have no closed form: far below the ~1 ms over which the valve's
/// sections move, far above the rounding of the states.
const DERIVATIVE_DT: f64 = 1e-7;

impl Cylinder {
    /// The laws as initialization (or the last parameter change) derived
    /// them: lets a host couple the same equations without FMI (the
    /// monolithic reference of `reference/`).
    pub fn params(&self) -> Params {
        self.params
    }

    /// The laws for the present parameter values.
    fn derive_params(&self) -> Params {
        let shape = if self.flow_law == 1 {
            Shape::Iso6358
        } else {
            Shape::SaintVenant
        };
        let law = |b| {
            FlowLaw::new(shape, self.k, b, self.b_lam, self.chi, self.t_a).with_exponent(self.m_iso)
        };
        let throttle = |section, conductance: f64| {
            if conductance > 0.0 {
                section_of_conductance(conductance, self.k)
            } else {
                section
            }
        };
        Params {
            geometry: Geometry {
                area: self.s_p,
                stroke: self.stroke,
                dead_volume: self.v_p0,
                tube_volume: [self.v_tube_1, self.v_tube_2],
            },
            air: Air {
                chi: self.chi,
                r: self.r,
                t_a: self.t_a,
            },
            law: law(self.b),
            throttle_law: law(self.throttle_b()),
            thermal: Thermal {
                // validate refused any other code
                model: ThermalModel::from_code(self.thermal_model).unwrap_or_default(),
                h_a: self.h_a_wall,
                t_wall: self.t_wall,
            },
            p_0: self.p_0,
            throttle: [
                throttle(self.section_throttle_1, self.c_throttle_1),
                throttle(self.section_throttle_2, self.c_throttle_2),
            ],
            slide: Slide {
                mass: self.m_r,
                c_eta: self.c_eta,
                stroke: self.stroke,
            },
            friction: Friction {
                enabled: self.friction_on,
                coulomb: self.f_coulomb,
                breakaway: self.f_static,
                stribeck_velocity: self.v_stribeck,
            },
            brake: Brake {
                holding: self.f_brake_hold,
                sliding: self.f_brake_slip,
                t_engage: self.t_brake_engage,
                t_release: self.t_brake_release,
                rise_time: self.t_brake_rise,
                engagement_travel: self.brake_travel,
            },
        }
    }

    /// The throttles' critical ratio: their own, or the edges' b.
    fn throttle_b(&self) -> f64 {
        if self.b_throttle > 0.0 {
            self.b_throttle
        } else {
            self.b
        }
    }

    pub fn inputs(&self) -> Inputs {
        Inputs {
            supply: [self.section_supply_1, self.section_supply_2],
            exhaust: [self.section_1_exhaust, self.section_2_exhaust],
            brake_opening: self.brake_opening,
            f_r: self.f_r,
            p_a: self.p_a,
        }
    }

    /// The inputs the right-hand side sees at `t` of the step: the held
    /// values moved along the host's derivatives (none given: the held
    /// values themselves). An extrapolated section or opening is kept in
    /// its physical range.
    pub fn inputs_at(&self, t: f64) -> Inputs {
        let r = &self.ramps;
        if r.is_constant() {
            return self.inputs();
        }
        let held = self.inputs();
        let [s1, e1, s2, e2] = vr::SECTIONS;
        let section = |vr, a: f64| r.at(vr, a, t).max(0.0);
        Inputs {
            supply: [section(s1, held.supply[0]), section(s2, held.supply[1])],
            exhaust: [section(e1, held.exhaust[0]), section(e2, held.exhaust[1])],
            brake_opening: r
                .at(vr::BRAKE_OPENING, held.brake_opening, t)
                .clamp(0.0, 1.0),
            f_r: r.at(vr::F_R, held.f_r, t),
            p_a: r.at(vr::P_A, held.p_a, t).max(1e4),
        }
    }

    /// The rate of change of the inputs `seen`, as the host gave it for
    /// the coming step (zero where it gave none).
    fn input_rates(&self) -> Inputs {
        let d = |vr| self.ramps.given(vr, 1);
        let [s1, e1, s2, e2] = vr::SECTIONS;
        Inputs {
            supply: [d(s1), d(s2)],
            exhaust: [d(e1), d(e2)],
            brake_opening: d(vr::BRAKE_OPENING),
            f_r: d(vr::F_R),
            p_a: d(vr::P_A),
        }
    }

    pub fn state(&self) -> State {
        State {
            y: self.y,
            v: self.v,
            p: [self.p1, self.p2],
            m: [self.m1, self.m2],
            brake: self.brake_pressure,
        }
    }

    fn set_state(&mut self, s: &State) {
        self.y = s.y;
        self.v = s.v;
        [self.p1, self.p2] = s.p;
        [self.m1, self.m2] = s.m;
        self.brake_pressure = s.brake;
    }

    pub fn modes(&self) -> Modes {
        self.modes
    }

    /// Internal solver steps and events so far (for benchmarks and tests).
    pub fn integrator_steps(&self) -> (u64, u64) {
        (self.integrator.steps, self.integrator.events)
    }

    /// The integrator's memory and statistics (for benchmarks).
    pub fn integrator_stats(&self) -> &Integrator {
        &self.integrator
    }

    /// Outputs and diagnostics from the state, with the inputs `u` of the
    /// same instant.
    fn update_outputs(&mut self, u: Inputs) {
        self.seen = u;
        // Borrowed, not copied: the laws are a few hundred bytes, and this
        // runs at every communication point, at rest too.
        let (p, s) = (&self.params, self.state());
        let out = p.outputs(&u, &self.modes, &s);
        [self.qm1, self.qm2] = out.flows.net;
        self.p_exhaust_1 = out.flows.exhaust[0].p_mid;
        self.p_exhaust_2 = out.flows.exhaust[1].p_mid;
        self.a = out.a;
        self.f_friction = out.f_friction;
        let vol = p.geometry.volumes(s.y);
        self.t1 = p.air.temperature(s.p[0], vol[0], s.m[0]);
        self.t2 = p.air.temperature(s.p[1], vol[1], s.m[1]);
        self.brake_engaged = self.modes.brake_engaged;
        self.motion_mode = self.modes.motion.code();
    }
}

/// One scaled state (the solver's variable: the physical one divided by
/// `SCALE`) as a model variable, with its derivative; value references
/// after the cylinder's own (51 ..= 64).
const fn scaled_state(
    name: &'static str,
    vr: u32,
    description: &'static str,
    derivative: &'static str,
    depends_on: &'static [u32],
) -> ContinuousState {
    ContinuousState {
        state: vr,
        added: Some(ContinuousState::local(name, vr, description, Some("1"))),
        derivative: ContinuousState::derivative(derivative, vr + 7, "", Some("1/s")),
        depends_on: Some(depends_on),
    }
}

/// The solver's state vector, in the order of `State::to_scaled`.
const CONTINUOUS_STATES: &[ContinuousState] = &[
    scaled_state("x_y", 51, "Position y / 0.1 m", "der(x_y)", &[52]),
    // Eq. 15: the chamber pressures and the load drive, the velocity
    // brakes; the brake state only with a force rise time (t_brake_rise
    // > 0: the force follows the venting pressure; its engagement is a
    // mode).
    scaled_state(
        "x_v",
        52,
        "Velocity v / (1 m/s)",
        "der(x_v)",
        &[52, 53, 54, 57, vr::F_R],
    ),
    // Eq. 13: the volume (y) and its rate (v), the pressure and the net
    // flow through the supply (from P_a) and exhaust edges; the air mass
    // too with the energy equation (thermal_model = 1: T = P V/(m R)).
    scaled_state(
        "x_P1",
        53,
        "Chamber pressure P1 / 1e5 Pa",
        "der(x_P1)",
        &[51, 52, 53, 55, vr::SECTIONS[0], vr::SECTIONS[1], vr::P_A],
    ),
    scaled_state(
        "x_P2",
        54,
        "Chamber pressure P2 / 1e5 Pa",
        "der(x_P2)",
        &[51, 52, 54, 56, vr::SECTIONS[2], vr::SECTIONS[3], vr::P_A],
    ),
    // The net mass flows (eqs. 10-12) at the chamber's pressure; with the
    // energy equation at its temperature too (y, P, m).
    scaled_state(
        "x_m1",
        55,
        "Air mass in chamber 1 / 1e-4 kg",
        "der(x_m1)",
        &[51, 53, 55, vr::SECTIONS[0], vr::SECTIONS[1], vr::P_A],
    ),
    scaled_state(
        "x_m2",
        56,
        "Air mass in chamber 2 / 1e-4 kg",
        "der(x_m2)",
        &[51, 54, 56, vr::SECTIONS[2], vr::SECTIONS[3], vr::P_A],
    ),
    scaled_state(
        "x_brake",
        57,
        "Brake chamber state",
        "der(x_brake)",
        &[57, vr::BRAKE_OPENING],
    ),
];

/// What `initialize` reads besides the parameters: y, the pressures and
/// masses start from their parameters; the brake chamber at the brake
/// valve's opening (and the brake engaged or not from it); the motion
/// mode, so v, a and the friction, from the drive (the load F_r) against
/// the static limit (friction and brake); the flows from the sections
/// and P_a at the start pressures.
fn initial_inputs(v: u32) -> &'static [u32] {
    const S: [u32; 4] = vr::SECTIONS;
    const B: u32 = vr::BRAKE_OPENING;
    const F: u32 = vr::F_R;
    const P: u32 = vr::P_A;
    match v {
        vr::Y | vr::P1 | vr::P2 | 51 | 53 | 54 | 55 | 56 => &[],
        vr::V | vr::A | vr::F_FRICTION | 52 | 58 | 59 => &[B, F],
        vr::QM1 | 62 => &[S[0], S[1], P],
        vr::QM2 | 63 => &[S[2], S[3], P],
        41 | 57 | 64 => &[B],
        60 => &[S[0], S[1], B, F, P],
        61 => &[S[2], S[3], B, F, P],
        // Anything else (none today): all inputs.
        _ => &[S[0], S[1], S[2], S[3], B, F, P],
    }
}

/// Model exchange drives the same system as the co-simulation step: the
/// motion and brake modes switch at the indicators' events, and at any
/// event the modes are brought up to date with the inputs first, as where
/// a co-simulation step begins.
impl ModelExchange for Cylinder {
    fn continuous(&mut self) -> &mut dyn OdeModel {
        self
    }

    fn update_outputs(&mut self, _t: f64) {
        self.update_outputs(self.inputs());
    }

    fn event_update(&mut self, cx: &StepContext, t: f64) -> Result<EventAction, ModelError> {
        let (p, u) = (self.params, self.inputs());
        let (mut s, mut modes) = (self.state(), self.modes);
        p.settle(&u, &mut modes, &mut s);
        if modes != self.modes {
            cx.log_event(|| {
                format!(
                    "t = {t}: mode {:?} -> {modes:?} after new inputs",
                    self.modes
                )
            });
        }
        self.modes = modes;
        self.set_state(&s);
        Ok(EventAction::Continue)
    }
}

impl Model for Cylinder {
    fn validate(&self) -> Result<(), ModelError> {
        // The declared min/max first: the description and the model
        // accept the same values.
        declared_bounds(self)?;
        positive("S_P", self.s_p)?;
        positive("stroke", self.stroke)?;
        positive("V_P0", self.v_p0)?;
        positive("m_r", self.m_r)?;
        non_negative("c_eta", self.c_eta)?;
        non_negative("F_coulomb", self.f_coulomb)?;
        if !(self.f_static >= self.f_coulomb && self.f_static.is_finite()) {
            // Kinetic above static would break away into deceleration and
            // stick again at once: a Zeno chatter.
            return Err(ModelError::parameter(
                "F_static",
                self.f_static,
                "must be finite and >= F_coulomb",
            ));
        }
        positive("v_stribeck", self.v_stribeck)?;
        non_negative("F_brake_hold", self.f_brake_hold)?;
        if !(self.f_brake_slip >= 0.0 && self.f_brake_slip <= self.f_brake_hold) {
            return Err(ModelError::parameter(
                "F_brake_slip",
                self.f_brake_slip,
                "must be in [0, F_brake_hold]",
            ));
        }
        positive("t_brake_engage", self.t_brake_engage)?;
        positive("t_brake_release", self.t_brake_release)?;
        positive("section_throttle_1", self.section_throttle_1)?;
        positive("section_throttle_2", self.section_throttle_2)?;
        positive("K", self.k)?;
        if !(self.chi > 1.0 && self.chi.is_finite()) {
            return Err(ModelError::parameter(
                "chi",
                self.chi,
                "must be > 1 (adiabatic exponent)",
            ));
        }
        if !(self.b > 0.0 && self.b < 1.0) {
            return Err(ModelError::parameter("b", self.b, "must be in (0, 1)"));
        }
        if !(self.b_lam > self.b && self.b_lam < 1.0) {
            return Err(ModelError::parameter(
                "b_lam",
                self.b_lam,
                "must be in (b, 1)",
            ));
        }
        let b_crit = critical_ratio(self.chi);
        for (name, b) in [("b", self.b), ("b_throttle", self.throttle_b())] {
            if self.flow_law == 0 && b < b_crit - 1e-3 {
                return Err(ModelError::parameter(
                    name,
                    b,
                    &format!("eq. 12 (flow_law = 0) rises above 1 below its critical ratio {b_crit:.4}: use flow_law = 1 (ISO 6358) for such b"),
                ));
            }
        }
        if !(self.b_throttle == 0.0 || (self.b_throttle > 0.0 && self.b_throttle < self.b_lam)) {
            return Err(ModelError::parameter(
                "b_throttle",
                self.b_throttle,
                "must be 0 (the edges' b) or in (0, b_lam)",
            ));
        }
        if ThermalModel::from_code(self.thermal_model).is_none() {
            return Err(ModelError::parameter(
                "thermal_model",
                self.thermal_model,
                "must be 0 (paper eqs. 13-14) or 1 (energy equation)",
            ));
        }
        non_negative("hA_wall", self.h_a_wall)?;
        positive("T_wall", self.t_wall)?;
        non_negative("V_tube_1", self.v_tube_1)?;
        non_negative("V_tube_2", self.v_tube_2)?;
        non_negative("C_throttle_1", self.c_throttle_1)?;
        non_negative("C_throttle_2", self.c_throttle_2)?;
        non_negative("t_brake_rise", self.t_brake_rise)?;
        non_negative("brake_travel", self.brake_travel)?;
        positive("R", self.r)?;
        positive("T_a", self.t_a)?;
        positive("P_0", self.p_0)?;
        if !(self.y_start >= 0.0 && self.y_start <= self.stroke) {
            return Err(ModelError::parameter(
                "y_start",
                self.y_start,
                "must be within the stroke [0, stroke]",
            ));
        }
        if !self.v_start.is_finite() {
            return Err(ModelError::parameter(
                "v_start",
                self.v_start,
                "must be finite",
            ));
        }
        positive("P1_start", self.p1_start)?;
        positive("P2_start", self.p2_start)?;
        Ok(())
    }

    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        self.params = self.derive_params();
        let (p, u) = (self.params, self.inputs());
        let vol = p.geometry.volumes(self.y_start);
        let pressures = [self.p1_start, self.p2_start];
        let mut s = State {
            y: self.y_start,
            v: self.v_start,
            p: pressures,
            // Air starts at T_a.
            m: [0, 1].map(|i| p.air.mass(pressures[i], vol[i], self.t_a)),
            // Assumption: the brake chamber starts in equilibrium with its valve.
            brake: self.brake_opening,
        };
        let engaged = Brake::engaged_at_rest(s.brake);
        let mut modes = Modes {
            motion: Motion::Free,
            brake_engaged: engaged,
            // Assumption: a brake engaged from the start has bitten.
            brake_bitten: engaged,
            brake_anchor: s.y,
        };
        p.settle(&u, &mut modes, &mut s);
        self.modes = modes;
        self.set_state(&s);
        // The persistent ROS34PW2 (fmu_export::ode): restarted only where
        // the modes or the laws jump.
        self.integrator = Integrator::with_method(Method::Rosenbrock34);
        self.update_outputs(u);
        Ok(())
    }

    /// The tunable parameters (friction, brake, throttles, c_eta) change
    /// the laws between steps.
    fn parameters_changed(&mut self) -> Result<(), ModelError> {
        self.params = self.derive_params();
        // New laws: the Jacobian and step size of the old ones are void.
        self.integrator.reset();
        Ok(())
    }

    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        // Inputs (and tunable parameters) may have jumped at this
        // communication point: bring the modes up to date first.
        let u = self.inputs();
        let (mut s, mut modes) = (self.state(), self.modes);
        self.params.settle(&u, &mut modes, &mut s);
        if modes != self.modes {
            cx.log_event(|| {
                format!(
                    "t = {t}: mode {:?} -> {:?} after new inputs",
                    self.modes, modes
                )
            });
            // A mode switched outside an event (the brake engaged or
            // released, the slide stuck): the dynamics jumped.
            self.integrator.reset();
        }
        self.modes = modes;
        self.set_state(&s);
        // Interpolated inputs make the right-hand side depend on t.
        self.integrator.set_inputs_vary(!self.ramps.is_constant());
        let outcome = ode::integrate(self, cx, t, h)?;
        let t_end = match outcome {
            StepOutcome::Completed => t + h,
            StepOutcome::Terminated { at, .. } => at,
        };
        self.update_outputs(self.inputs_at(t_end));
        Ok(outcome)
    }

    /// New inputs at the communication point: the output derivatives
    /// follow them.
    fn calculate_outputs(&mut self) {
        self.seen = self.inputs();
    }

    fn input_ramps(&mut self) -> Option<&mut InputRamps> {
        Some(&mut self.ramps)
    }

    /// Order 1: y' and v' and the pressures' rates are the state
    /// derivatives; a second order would need the jerk and the flows'
    /// rates, which the laws do not give in closed form.
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 1;

    const CONTINUOUS_STATES: &'static [ContinuousState] = CONTINUOUS_STATES;

    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        Some(InitialDependencies::ParametersAnd(initial_inputs(vr)))
    }

    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        Some(self)
    }

    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        if order != 1 {
            return None;
        }
        let (p, u, s) = (&self.params, &self.seen, self.state());
        let rate = p.derivatives(u, &self.modes, &s);
        match vr {
            vr::Y => Some(rate.y),
            vr::V => Some(rate.v),
            vr::P1 => Some(rate.p[0]),
            vr::P2 => Some(rate.p[1]),
            vr::A | vr::QM1 | vr::QM2 | vr::F_FRICTION => {
                // No closed form: the outputs' central difference along
                // the state's and the inputs' own rates, in the present
                // modes (d/dt out(x(t), u(t)) = dout/dx x' + dout/du u').
                let du = self.input_rates();
                let at = |e: f64| {
                    let x = State {
                        y: s.y + e * rate.y,
                        v: s.v + e * rate.v,
                        p: [0, 1].map(|i| s.p[i] + e * rate.p[i]),
                        m: [0, 1].map(|i| s.m[i] + e * rate.m[i]),
                        brake: s.brake + e * rate.brake,
                    };
                    let u = Inputs {
                        supply: [0, 1].map(|i| u.supply[i] + e * du.supply[i]),
                        exhaust: [0, 1].map(|i| u.exhaust[i] + e * du.exhaust[i]),
                        brake_opening: u.brake_opening + e * du.brake_opening,
                        f_r: u.f_r + e * du.f_r,
                        p_a: u.p_a + e * du.p_a,
                    };
                    let out = p.outputs(&u, &self.modes, &x);
                    match vr {
                        vr::A => out.a,
                        vr::QM1 => out.flows.net[0],
                        vr::QM2 => out.flows.net[1],
                        _ => out.f_friction,
                    }
                };
                Some((at(DERIVATIVE_DT) - at(-DERIVATIVE_DT)) / (2.0 * DERIVATIVE_DT))
            }
            _ => None,
        }
    }
}

impl OdeModel for Cylinder {
    fn n_states(&self) -> usize {
        N_STATES
    }

    fn n_events(&self) -> usize {
        N_EVENTS
    }

    fn states(&self, x: &mut [f64]) {
        self.state().to_scaled(x);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.set_state(&State::from_scaled(x));
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let s = State::from_scaled(x);
        self.params
            .derivatives(&self.inputs_at(t), &self.modes, &s)
            .to_scaled(dx);
    }

    fn event_indicators(&self, t: f64, x: &[f64], g: &mut [f64]) {
        let s = State::from_scaled(x);
        g.copy_from_slice(&self.params.indicators(&self.inputs_at(t), &self.modes, &s));
    }

    fn on_event(&mut self, cx: &StepContext, t: f64, x: &mut [f64], index: usize) -> EventAction {
        let mut s = State::from_scaled(x);
        let before = self.modes;
        let u = self.inputs_at(t);
        self.params.on_event(&u, &mut self.modes, &mut s, index);
        s.to_scaled(x);
        cx.log_event(|| {
            format!(
                "t = {t}: {} at y = {} m: {:?} -> {:?}",
                EVENT_NAMES[index], s.y, before, self.modes
            )
        });
        EventAction::Continue
    }

    /// The state vector is already scaled to order 1 (see
    /// [`crate::physics::system::SCALE`]), so the nominal of every
    /// component is 1: absolute tolerances rtol·(0.1 m, 1 m/s, 1e5 Pa,
    /// 1e-4 kg, 1).
    fn nominals(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }

    /// Time enters the derivatives and indicators only through the inputs:
    /// autonomous while they are held over the step. Input interpolation
    /// calls `integrator.set_inputs_vary` from its input ramps in do_step.
    fn autonomous(&self) -> bool {
        !self.integrator.inputs_vary()
    }

    fn integrator(&mut self) -> &mut Integrator {
        &mut self.integrator
    }
}
