//! The FMU: variables (the single source of the modelDescription), parameter
//! checks, and the hand-over to the physics in [`crate::physics`].

use fmu_export::checks::{declared_bounds, non_negative, positive};
use fmu_export::ode::{self, EventAction, OdeModel};
use fmu_export::{
    ContinuousState, FmuModel, InitialDependencies, Model, ModelError, ModelExchange, StepContext,
    StepOutcome,
};
use serde::{Deserialize, Serialize};

use crate::physics::electromagnet::Electromagnet;
use crate::physics::metering::Metering;
use crate::physics::spool::{Layout, Spool};
use crate::physics::valve::{Configuration, Valve as Physics, ValveParams};

/// The default design: the start value of every parameter.
const D: ValveParams = ValveParams::DEFAULT;

/// Solenoid directional valve (pneutronic DPa / DPf): electromagnet(s),
/// spool and metering edges; outputs the flow sections the cylinder needs.
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "valve",
    model_name = "Valve",
    stop_time = 0.1,
    step_size = 1e-4,
    tolerance = 1e-7
)]
pub struct Valve {
    // The coil voltages are discrete: the sampled controller holds them
    // between its samples, so a slope across a step would smear a
    // switching edge that the valve must see as a step.
    /// Voltage of coil 1 (5/3: supply to port 1 and port 2 to exhaust; 3/2: the only coil)
    #[variable(vr = 0, causality = input, variability = discrete, start = 0.0, unit = "V", min = 0.0, max = 30.0)]
    pub u1: f64,
    /// Voltage of coil 2 (5/3: supply to port 2 and port 1 to exhaust; unused by the 3/2 valve)
    #[variable(vr = 1, causality = input, variability = discrete, start = 0.0, unit = "V", min = 0.0, max = 30.0)]
    pub u2: f64,

    /// 0 = 5/3 pressure-centre double solenoid (DPa), 1 = 3/2 single solenoid spring return (DPf)
    #[variable(vr = 2, causality = parameter, variability = fixed, start = D.configuration as i32, min = 0, max = 1)]
    pub configuration: i32,
    /// Nominal (port) diameter d_n (eq. 4, 9)
    #[variable(vr = 3, causality = parameter, variability = fixed, start = D.metering.nominal_diameter, unit = "m", min = 0.0001, max = 0.05)]
    pub d_n: f64,
    /// Spool diameter d_s (eqs. 5, 6, 9)
    #[variable(vr = 4, causality = parameter, variability = fixed, start = D.metering.spool_diameter, unit = "m", min = 0.0001, max = 0.1)]
    pub d_s: f64,
    /// Land length l_s; exhaust edges open after the overlap (l_s + l_a)/2 (eq. 6)
    #[variable(vr = 5, causality = parameter, variability = fixed, start = D.metering.land_length, unit = "m", min = 0.0, max = 0.05)]
    pub l_s: f64,
    /// Port (annulus) length l_a of the overlap (l_s + l_a)/2 (eq. 6)
    #[variable(vr = 6, causality = parameter, variability = fixed, start = D.metering.port_length, unit = "m", min = 0.0, max = 0.05)]
    pub l_a: f64,
    /// Spool stroke z_max from the rest position to each end stop
    #[variable(vr = 7, causality = parameter, variability = fixed, start = D.spool.stroke, unit = "m", min = 1.0e-05, max = 0.05)]
    pub z_max: f64,
    /// Coil resistance R (eq. 3)
    #[variable(vr = 8, name = "R", causality = parameter, variability = fixed, start = D.magnet.resistance, unit = "Ohm", min = 0.01, max = 100000.0)]
    pub r: f64,
    /// Number of turns N of each coil (eqs. 2, 3)
    #[variable(vr = 9, name = "N", causality = parameter, variability = fixed, start = D.magnet.turns, unit = "1", min = 1.0, max = 1000000.0)]
    pub n: f64,
    /// Pole face area A (eqs. 1, 2)
    #[variable(vr = 10, name = "A", causality = parameter, variability = fixed, start = D.magnet.pole_area, unit = "m2", min = 1.0e-08, max = 0.01)]
    pub a: f64,
    /// Air gap d with the spool at rest (eq. 2); must exceed z_max
    #[variable(vr = 11, causality = parameter, variability = fixed, start = D.magnet.air_gap, unit = "m", min = 1.0e-05, max = 0.1)]
    pub d: f64,
    /// Magnetic core length l_c (eq. 2)
    #[variable(vr = 12, causality = parameter, variability = fixed, start = D.magnet.core_length, unit = "m", min = 0.0, max = 1.0)]
    pub l_c: f64,
    /// Relative permeability of the core below saturation mu_r (eq. 2, Fig. 8)
    #[variable(vr = 13, causality = parameter, variability = fixed, start = D.magnet.mu_r, unit = "1", min = 1.0, max = 1000000.0)]
    pub mu_r: f64,
    /// Relative permeability of the core in the saturation zone of Fig. 8 (1: saturated iron is like air)
    #[variable(vr = 14, causality = parameter, variability = fixed, start = D.magnet.mu_r_sat, unit = "1", min = 1.0, max = 1000000.0)]
    pub mu_r_sat: f64,
    /// Saturation flux density B_s referred to the pole area (Fig. 8)
    #[variable(vr = 15, name = "B_s", causality = parameter, variability = fixed, start = D.magnet.b_sat, unit = "T", min = 0.01, max = 10.0)]
    pub b_s: f64,
    /// Eddy-current coefficient alpha (eq. 3)
    #[variable(vr = 16, causality = parameter, variability = fixed, start = D.magnet.eddy, unit = "1", min = 0.0, max = 100.0)]
    pub alpha: f64,
    /// Mass of armature and spool m_r (eq. 1)
    #[variable(vr = 17, causality = parameter, variability = fixed, start = D.spool.mass, unit = "kg", min = 1.0e-05, max = 10.0)]
    pub m_r: f64,
    /// Return (centring) spring preload F_0,arc (eq. 1)
    #[variable(vr = 18, name = "F_0_arc", causality = parameter, variability = fixed, start = D.spool.preload, unit = "N", min = 0.0, max = 10000.0)]
    pub f_0_arc: f64,
    /// Return (centring) spring rate k_arc (eq. 1)
    #[variable(vr = 19, causality = parameter, variability = fixed, start = D.spool.rate, unit = "N/m", min = 0.0, max = 10000000.0)]
    pub k_arc: f64,
    /// Coulomb friction of the spool F_fe, also its static friction (eq. 1)
    #[variable(vr = 20, name = "F_fe", causality = parameter, variability = fixed, start = D.spool.friction, unit = "N", min = 0.0, max = 1000.0)]
    pub f_fe: f64,
    /// Viscous friction coefficient of the spool
    #[variable(vr = 21, causality = parameter, variability = fixed, start = D.spool.viscous, unit = "N.s/m", min = 0.0, max = 10000.0)]
    pub c_fe: f64,

    /// Nominal opening z_n = d_n^2/(4 d_s) (eq. 9)
    #[variable(vr = 22, causality = calculatedParameter, variability = fixed, unit = "m")]
    pub z_n: f64,
    /// Overlap (l_s + l_a)/2 before an exhaust edge opens (eq. 6)
    #[variable(vr = 23, causality = calculatedParameter, variability = fixed, unit = "m")]
    pub overlap: f64,
    /// Nominal section pi d_n^2/4 (eq. 4): the largest value of every section
    #[variable(vr = 24, causality = calculatedParameter, variability = fixed, unit = "m2")]
    pub section_nominal: f64,
    /// Pull-in flux phi_0 = sqrt(2 mu0 A (F_0,arc + F_fe)): the spool moves above it
    #[variable(vr = 25, causality = calculatedParameter, variability = fixed, unit = "Wb")]
    pub phi_0: f64,
    /// Coil time constant 1/q at z = 0 (eq. 20)
    #[variable(vr = 26, causality = calculatedParameter, variability = fixed, unit = "s")]
    pub tau_coil: f64,

    /// Flow section supply -> port 1 (3/2: supply -> port)
    #[variable(vr = 27, causality = output, unit = "m2", depends_on = [])]
    pub section_supply_1: f64,
    /// Flow section port 1 -> exhaust (3/2: port -> exhaust)
    #[variable(vr = 28, causality = output, unit = "m2", depends_on = [])]
    pub section_1_exhaust: f64,
    /// Flow section supply -> port 2 (3/2: 0)
    #[variable(vr = 29, causality = output, unit = "m2", depends_on = [])]
    pub section_supply_2: f64,
    /// Flow section port 2 -> exhaust (3/2: 0)
    #[variable(vr = 30, causality = output, unit = "m2", depends_on = [])]
    pub section_2_exhaust: f64,
    /// section_supply_1 / section_nominal (3/2: 1 = port pressurised)
    #[variable(vr = 31, causality = output, unit = "1", depends_on = [])]
    pub opening: f64,
    /// Spool position (positive towards coil 1)
    #[variable(vr = 32, causality = output, unit = "m", depends_on = [])]
    pub z: f64,
    /// Current of coil 1
    #[variable(vr = 33, causality = output, unit = "A", depends_on = [])]
    pub i1: f64,
    /// Current of coil 2
    #[variable(vr = 34, causality = output, unit = "A", depends_on = [])]
    pub i2: f64,
    /// Magnetic flux of coil 1
    #[variable(vr = 35, causality = output, unit = "Wb", depends_on = [])]
    pub phi1: f64,
    /// Magnetic flux of coil 2
    #[variable(vr = 36, causality = output, unit = "Wb", depends_on = [])]
    pub phi2: f64,

    /// Spool velocity
    #[variable(vr = 37, causality = local, unit = "m/s")]
    pub v_spool: f64,
    /// Net magnetic force on the spool (positive towards coil 1)
    #[variable(vr = 38, name = "F_magnetic", causality = local, unit = "N")]
    pub f_magnetic: f64,

    // ---- catalogue rating (value reference after the derivatives 39..=42)
    /// ISO 6358 sonic conductance C of a fully open edge (catalogue value); 0 = the geometric section pi d_n^2/4 of eq. 4 (default). The sections are scaled to S = C rho_0 sqrt(T_0)/K (ISO 8778 air, K = 0.04042): S [mm2] = 5.02 C [dm3/(s.bar)]; the paper's 4 mm port is C = 2.5e-8 m3/(s.Pa). Pair with the cylinder's flow_law = 1 and the catalogue b
    #[variable(vr = 43, name = "C_edge", causality = parameter, variability = fixed, start = 0.0, unit = "m3/(s.Pa)", min = 0.0, max = 1e-5)]
    pub c_edge: f64,

    physics: Physics,
}

impl Valve {
    fn params(&self) -> ValveParams {
        let configuration = if self.configuration == 1 {
            Configuration::ThreeTwo
        } else {
            Configuration::FiveThree
        };
        ValveParams {
            configuration,
            magnet: Electromagnet {
                resistance: self.r,
                turns: self.n,
                pole_area: self.a,
                air_gap: self.d,
                core_length: self.l_c,
                mu_r: self.mu_r,
                mu_r_sat: self.mu_r_sat,
                b_sat: self.b_s,
                eddy: self.alpha,
            },
            spool: Spool {
                layout: match configuration {
                    Configuration::FiveThree => Layout::Centred,
                    Configuration::ThreeTwo => Layout::SpringReturn,
                },
                mass: self.m_r,
                preload: self.f_0_arc,
                rate: self.k_arc,
                friction: self.f_fe,
                viscous: self.c_fe,
                stroke: self.z_max,
            },
            metering: Metering {
                nominal_diameter: self.d_n,
                spool_diameter: self.d_s,
                land_length: self.l_s,
                port_length: self.l_a,
                conductance: self.c_edge,
            },
        }
    }

    /// The valve's physics (states, modes, parameters) as `initialize` and
    /// `do_step` left it: lets a host couple the same equations without FMI
    /// (the monolithic reference of `reference/`).
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// Outputs from the physics state.
    fn publish(&mut self) {
        let p = &self.physics;
        let s = p.sections();
        let [i1, i2] = p.currents();
        self.section_supply_1 = s.supply_1;
        self.section_1_exhaust = s.exhaust_1;
        self.section_supply_2 = s.supply_2;
        self.section_2_exhaust = s.exhaust_2;
        self.opening = s.supply_1 / p.params.metering.nominal_section();
        self.z = p.z;
        self.v_spool = p.v;
        self.i1 = i1;
        self.i2 = i2;
        self.phi1 = p.phi[0];
        self.phi2 = p.phi[1];
        self.f_magnetic = p.magnetic_force(p.phi);
    }

    /// The rates of the states (fluxes, spool position and velocity) at
    /// the communication point, with the coil voltages set now.
    fn state_rates(&self) -> ([f64; 4], [f64; 4]) {
        let p = &self.physics;
        let (mut x, mut dx) = ([0.0; 4], [0.0; 4]);
        p.states(&mut x);
        // The inputs set since the step, without a copy of the physics
        // (its integrator memory is on the heap).
        p.derivatives_with([self.u1, self.u2], &x, &mut dx);
        (x, dx)
    }

    /// The second time derivatives of the states along their trajectory
    /// from `x` moving at `dx`: the rates' change along `dx` (a central
    /// difference over ±[`SECOND_DERIVATIVE_DT`]), except the spool
    /// position's, which is its acceleration `dx[3]` exactly.
    fn state_accelerations(&self, x: &[f64; 4], dx: &[f64; 4]) -> [f64; 4] {
        let p = &self.physics;
        let e = SECOND_DERIVATIVE_DT;
        let rates_at = |sign: f64| {
            let moved: [f64; 4] = std::array::from_fn(|k| x[k] + sign * e * dx[k]);
            let mut r = [0.0; 4];
            p.derivatives_with([self.u1, self.u2], &moved, &mut r);
            r
        };
        let (ahead, behind) = (rates_at(1.0), rates_at(-1.0));
        let mut ddx: [f64; 4] = std::array::from_fn(|k| (ahead[k] - behind[k]) / (2.0 * e));
        ddx[2] = dx[3];
        ddx
    }

    /// The third time derivatives of the states: the rates' second
    /// difference along the state's quadratic path (over
    /// ±[`THIRD_DERIVATIVE_DT`]), the spool position's its acceleration's
    /// rate `ddx[3]`.
    fn state_jerks(&self, x: &[f64; 4], dx: &[f64; 4], ddx: &[f64; 4]) -> [f64; 4] {
        let p = &self.physics;
        let e = THIRD_DERIVATIVE_DT;
        let rates_at = |s: f64| {
            let moved: [f64; 4] = std::array::from_fn(|k| x[k] + s * dx[k] + 0.5 * s * s * ddx[k]);
            let mut r = [0.0; 4];
            p.derivatives_with([self.u1, self.u2], &moved, &mut r);
            r
        };
        let (ahead, behind) = (rates_at(e), rates_at(-e));
        let mut dddx: [f64; 4] =
            std::array::from_fn(|k| (ahead[k] - 2.0 * dx[k] + behind[k]) / (e * e));
        dddx[2] = ddx[3];
        dddx
    }
}

/// Value references of the outputs.
mod vr {
    pub const SECTIONS: [u32; 4] = [27, 28, 29, 30];
    pub const OPENING: u32 = 31;
    pub const Z: u32 = 32;
    pub const I: [u32; 2] = [33, 34];
    pub const PHI: [u32; 2] = [35, 36];
    pub const V_SPOOL: u32 = 37;
}

/// The states as model variables for model exchange: the fluxes, the
/// spool's position (outputs) and velocity (a local), in the order of the
/// physics' state vector; their derivatives get value references after
/// the valve's own (39 ..= 42).
const CONTINUOUS_STATES: &[ContinuousState] = &[
    ContinuousState {
        state: vr::PHI[0],
        added: None,
        derivative: ContinuousState::derivative(
            "der(phi1)",
            39,
            "Rate of the magnetic flux of coil 1",
            Some("V"),
        ),
        depends_on: Some(&[vr::PHI[0], vr::Z]),
    },
    ContinuousState {
        state: vr::PHI[1],
        added: None,
        derivative: ContinuousState::derivative(
            "der(phi2)",
            40,
            "Rate of the magnetic flux of coil 2",
            Some("V"),
        ),
        depends_on: Some(&[vr::PHI[1], vr::Z]),
    },
    ContinuousState {
        state: vr::Z,
        added: None,
        derivative: ContinuousState::derivative("der(z)", 41, "Spool velocity", Some("m/s")),
        depends_on: Some(&[vr::V_SPOOL]),
    },
    ContinuousState {
        state: vr::V_SPOOL,
        added: None,
        derivative: ContinuousState::derivative(
            "der(v_spool)",
            42,
            "Spool acceleration",
            Some("m/s2"),
        ),
        depends_on: Some(&[vr::PHI[0], vr::PHI[1], vr::Z, vr::V_SPOOL]),
    },
];

/// Model exchange drives the same physics as the co-simulation step: the
/// coil voltages are discrete inputs, so they change only at events,
/// where the spool's mode is made consistent with them as at the start
/// of a co-simulation step.
impl ModelExchange for Valve {
    fn continuous(&mut self) -> &mut dyn OdeModel {
        self.physics.u = [self.u1, self.u2];
        &mut self.physics
    }

    fn update_outputs(&mut self, _t: f64) {
        self.publish();
    }

    fn event_update(&mut self, _cx: &StepContext, _t: f64) -> Result<EventAction, ModelError> {
        self.physics.u = [self.u1, self.u2];
        self.physics.make_consistent();
        Ok(EventAction::Continue)
    }
}

/// Half-width of the directional difference of the currents (the only
/// outputs without a closed-form rate): far below the coil's time constant
/// (~10 ms) and the spool's travel time.
const DERIVATIVE_DT: f64 = 1e-8;

/// Half-width of the differences behind the second derivatives: a second
/// difference over 1e-8 s would lose every digit to rounding (its error
/// grows as ε/δ²); 1 µs is still a thousandth of the coil's and the
/// spool's time scales (truncation ~1e-6 relative).
const SECOND_DERIVATIVE_DT: f64 = 1e-6;

/// Half-width of the differences behind the third derivatives (rounding
/// grows as ε/δ³ there): 10 µs, a hundredth of the time scales.
const THIRD_DERIVATIVE_DT: f64 = 1e-5;

impl Model for Valve {
    fn validate(&self) -> Result<(), ModelError> {
        // The declared min/max first: the description and the model
        // accept the same values.
        declared_bounds(self)?;
        if !(0..=1).contains(&self.configuration) {
            return Err(ModelError::parameter(
                "configuration",
                self.configuration,
                "must be 0 (5/3) or 1 (3/2)",
            ));
        }
        for (name, value) in [
            ("d_n", self.d_n),
            ("d_s", self.d_s),
            ("z_max", self.z_max),
            ("R", self.r),
            ("N", self.n),
            ("A", self.a),
            ("d", self.d),
            ("mu_r", self.mu_r),
            ("mu_r_sat", self.mu_r_sat),
            ("B_s", self.b_s),
            ("m_r", self.m_r),
        ] {
            positive(name, value)?;
        }
        for (name, value) in [
            ("l_s", self.l_s),
            ("l_a", self.l_a),
            ("l_c", self.l_c),
            ("alpha", self.alpha),
            ("F_0_arc", self.f_0_arc),
            ("k_arc", self.k_arc),
            ("F_fe", self.f_fe),
            ("c_fe", self.c_fe),
            ("C_edge", self.c_edge),
        ] {
            non_negative(name, value)?;
        }
        if self.mu_r_sat > self.mu_r {
            return Err(ModelError::parameter(
                "mu_r_sat",
                self.mu_r_sat,
                "the saturation zone cannot be steeper than the linear zone (mu_r)",
            ));
        }
        if self.z_max >= self.d {
            return Err(ModelError::parameter(
                "z_max",
                self.z_max,
                &format!("the stroke must stay below the air gap d = {} m", self.d),
            ));
        }
        let m = self.params().metering;
        if m.overlap() >= self.z_max {
            return Err(ModelError::parameter(
                "l_s",
                self.l_s,
                &format!("the overlap (l_s + l_a)/2 = {} m is beyond the stroke z_max = {} m: the exhaust would never open", m.overlap(), self.z_max),
            ));
        }
        if m.nominal_opening() > self.z_max {
            return Err(ModelError::parameter(
                "d_n",
                self.d_n,
                &format!("the nominal opening d_n^2/(4 d_s) = {} m exceeds the stroke z_max = {} m: the supply edge could not close", m.nominal_opening(), self.z_max),
            ));
        }
        Ok(())
    }

    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        let params = self.params();
        self.physics = Physics::new(params);
        self.physics.u = [self.u1, self.u2];
        self.z_n = params.metering.nominal_opening();
        self.overlap = params.metering.overlap();
        self.section_nominal = params.metering.nominal_section();
        self.phi_0 = params.pull_in_flux();
        self.tau_coil = 1.0 / params.magnet.q();
        self.publish();
        Ok(())
    }

    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        self.physics.u = [self.u1, self.u2];
        self.physics.make_consistent();
        let outcome = ode::integrate(&mut self.physics, cx, t, h)?;
        self.publish();
        Ok(outcome)
    }

    /// Order 1: the sections' rates are dA/dz times the spool velocity
    /// (exact, the edges are linear), z' = v, the fluxes' rates come from
    /// eq. 3. Order 2: the sections' dA/dz times the spool's acceleration
    /// (d²A/dz² is zero off the edges' corners; on a corner, the side the
    /// spool moves into), z'' = the acceleration of eq. 1, the fluxes' and
    /// currents' from differences along the trajectory. A host that
    /// follows a section opening from zero with its end tangent alone
    /// misses the spool's acceleration there; the second order carries it.
    /// Order 3 likewise, with the acceleration's rate: a host can then give
    /// the piece after such a kink the quadratic of the right integral.
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 3;

    const CONTINUOUS_STATES: &'static [ContinuousState] = CONTINUOUS_STATES;

    /// `initialize` starts the valve de-energised at rest from its
    /// parameters alone (`Physics::new`); the coil voltages enter only the
    /// flux rates (eq. 3), each its own coil's.
    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        Some(match vr {
            39 => InitialDependencies::ParametersAnd(&[0]),
            40 => InitialDependencies::ParametersAnd(&[1]),
            _ => InitialDependencies::ParametersAnd(&[]),
        })
    }

    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        Some(self)
    }

    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        match order {
            1 => self.output_rate(vr),
            2 => self.output_acceleration(vr),
            3 => self.output_jerk(vr),
            _ => None,
        }
    }
}

impl Valve {
    /// The first time derivative of output `vr`.
    fn output_rate(&self, vr: u32) -> Option<f64> {
        let p = &self.physics;
        let (x, dx) = self.state_rates();
        let (z, dz) = (x[2], dx[2]);
        let rates = p.sections_rate_at(z, dz);
        let [s1, e1, s2, e2] = vr::SECTIONS;
        match vr {
            _ if vr == s1 => Some(rates.supply_1),
            _ if vr == e1 => Some(rates.exhaust_1),
            _ if vr == s2 => Some(rates.supply_2),
            _ if vr == e2 => Some(rates.exhaust_2),
            vr::OPENING => Some(rates.supply_1 / p.params.metering.nominal_section()),
            vr::Z => Some(dz),
            _ if vr == vr::PHI[0] => Some(dx[0]),
            _ if vr == vr::PHI[1] => Some(dx[1]),
            _ if vr::I.contains(&vr) => {
                let k = usize::from(vr == vr::I[1]);
                let current = |e: f64| {
                    let g = p.gaps(z + e * dz);
                    p.params.magnet.current(x[k] + e * dx[k], g[k])
                };
                Some((current(DERIVATIVE_DT) - current(-DERIVATIVE_DT)) / (2.0 * DERIVATIVE_DT))
            }
            _ => None,
        }
    }

    /// The third time derivative of output `vr`.
    fn output_jerk(&self, vr: u32) -> Option<f64> {
        let p = &self.physics;
        let (x, dx) = self.state_rates();
        let ddx = self.state_accelerations(&x, &dx);
        let dddx = self.state_jerks(&x, &dx, &ddx);
        let slopes = p.sections_slope_at(x[2], dx[2], ddx[2]);
        let [s1, e1, s2, e2] = vr::SECTIONS;
        match vr {
            _ if vr == s1 => Some(slopes.supply_1 * dddx[2]),
            _ if vr == e1 => Some(slopes.exhaust_1 * dddx[2]),
            _ if vr == s2 => Some(slopes.supply_2 * dddx[2]),
            _ if vr == e2 => Some(slopes.exhaust_2 * dddx[2]),
            vr::OPENING => Some(slopes.supply_1 * dddx[2] / p.params.metering.nominal_section()),
            vr::Z => Some(dddx[2]),
            _ if vr == vr::PHI[0] => Some(dddx[0]),
            _ if vr == vr::PHI[1] => Some(dddx[1]),
            _ if vr::I.contains(&vr) => {
                // The current along the state's cubic Taylor path.
                let k = usize::from(vr == vr::I[1]);
                let e = THIRD_DERIVATIVE_DT;
                let current = |s: f64| {
                    let at = |j: usize| {
                        x[j] + s * dx[j] + 0.5 * s * s * ddx[j] + s * s * s * dddx[j] / 6.0
                    };
                    p.params.magnet.current(at(k), p.gaps(at(2))[k])
                };
                Some(
                    (current(2.0 * e) - 2.0 * current(e) + 2.0 * current(-e) - current(-2.0 * e))
                        / (2.0 * e * e * e),
                )
            }
            _ => None,
        }
    }

    /// The second time derivative of output `vr`.
    fn output_acceleration(&self, vr: u32) -> Option<f64> {
        let p = &self.physics;
        let (x, dx) = self.state_rates();
        let ddx = self.state_accelerations(&x, &dx);
        let (z, dz, ddz) = (x[2], dx[2], ddx[2]);
        let accelerations = p.sections_acceleration_at(z, dz, ddz);
        let [s1, e1, s2, e2] = vr::SECTIONS;
        match vr {
            _ if vr == s1 => Some(accelerations.supply_1),
            _ if vr == e1 => Some(accelerations.exhaust_1),
            _ if vr == s2 => Some(accelerations.supply_2),
            _ if vr == e2 => Some(accelerations.exhaust_2),
            vr::OPENING => Some(accelerations.supply_1 / p.params.metering.nominal_section()),
            vr::Z => Some(ddz),
            _ if vr == vr::PHI[0] => Some(ddx[0]),
            _ if vr == vr::PHI[1] => Some(ddx[1]),
            _ if vr::I.contains(&vr) => {
                // The current along the state's quadratic Taylor path.
                let k = usize::from(vr == vr::I[1]);
                let e = SECOND_DERIVATIVE_DT;
                let current = |s: f64| {
                    let at = |j: usize| x[j] + s * dx[j] + 0.5 * s * s * ddx[j];
                    p.params.magnet.current(at(k), p.gaps(at(2))[k])
                };
                Some((current(e) - 2.0 * current(0.0) + current(-e)) / (e * e))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_export::ModelVariables;

    fn valve() -> Valve {
        Valve::start()
    }

    #[test]
    fn the_start_values_are_the_default_design() {
        // The start values are read from ValveParams::DEFAULT; params() must
        // put each one back where it came from (a parameter wired to the
        // wrong law fails here).
        let v = valve();
        v.validate().unwrap();
        assert_eq!(v.params(), ValveParams::default());
    }

    #[test]
    fn non_physical_parameters_are_refused_by_name() {
        type Edit = fn(&mut Valve);
        let cases: [(&str, Edit); 13] = [
            ("R", |v| v.r = 0.0),
            ("N", |v| v.n = -1.0),
            ("A", |v| v.a = 0.0),
            ("d", |v| v.d = -1e-3),
            ("d_n", |v| v.d_n = 0.0),
            ("d_s", |v| v.d_s = -6e-3),
            ("z_max", |v| v.z_max = 0.0),
            ("m_r", |v| v.m_r = 0.0),
            ("F_fe", |v| v.f_fe = -0.1),
            ("configuration", |v| v.configuration = 2),
            ("z_max", |v| v.z_max = 3.5e-3), // beyond the air gap d
            ("l_s", |v| v.l_s = 3.0e-3),     // overlap (l_s + l_a)/2 beyond the stroke
            ("d_n", |v| v.d_n = 8.0e-3),     // z_n beyond the stroke
        ];
        for (name, edit) in cases {
            let mut v = valve();
            edit(&mut v);
            let e = v.validate().expect_err(name);
            assert!(
                e.0.starts_with(&format!("parameter {name} = ")),
                "{name}: {e}"
            );
        }
    }
}
