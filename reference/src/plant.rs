//! The plant of the paper system as ONE ODE: the two valves, the cylinder
//! and the piezo compensator in one state vector, one stiff BDF
//! (`fmu_export::ode::integrate`) and one event locator for the events of
//! all parts. The equations are the model crates' own, called through
//! their physics modules; only the couplings live here:
//!
//! ```text
//! x = [ DPa: φ1 φ2 z v | DPf: φ1 φ2 z v | MPL: y v P1 P2 m1 m2 p_b (scaled) | SEP: V h x ẋ (creep) ]
//!
//! MPL sections   = DPa.sections_at(z_DPa)                 (eqs. 4-9)
//! brake opening  = DPf.sections_at(z_DPf).supply_1 / S_n  (3/2: port pressurised)
//! a              = dv/dt of MPL at (x, sections)           (eq. 15: from the same RHS evaluation)
//! SEP y_base = y, a_base = a                               (eq. 18, moving frame)
//! y_load         = y + x_SEP
//! ```
//!
//! In the co-simulation each of these couplings is a value held over a
//! communication step (Gauss-Seidel: the newest output of the instance
//! before); here they are continuous functions of the state, evaluated at
//! every right-hand side the solver asks for.

use cylinder::physics::system::{
    Inputs, Modes, Params, State, N_EVENTS as CYL_EVENTS, N_STATES as CYL_STATES,
};
use fmu_export::ode::{self, EventAction, Integrator, OdeModel};
use fmu_export::{ModelError, StepContext, StepOutcome};
use piezo::physics::sep::{Sep, X as SEP_X};
use valve::physics::valve::Valve;

use crate::startup::{Fmus, System};
use crate::Error;

/// States and event indicators of one valve (`valve::physics::valve`).
const VALVE_STATES: usize = 4;
const VALVE_EVENTS: usize = 3;

/// Where each part's states start in the state vector.
const DPA: usize = 0;
const DPF: usize = DPA + VALVE_STATES;
const MPL: usize = DPF + VALVE_STATES;
const SEP: usize = MPL + CYL_STATES;

/// Where each part's event indicators start.
const EV_DPF: usize = VALVE_EVENTS;
const EV_MPL: usize = 2 * VALVE_EVENTS;
const N_EVENTS: usize = EV_MPL + CYL_EVENTS;

/// (role, variable) at one end of a connection.
pub type End = (&'static str, &'static str);

/// What the plant computes inside its one ODE, and where the controller's
/// commands go, as connections between roles (the roles of the
/// `org.pneutronic.paper` annotation): the system must be wired exactly
/// so ([`check_couplings`]), or the reference would model another system.
pub const COUPLINGS: [(End, End); 12] = [
    (("controller", "u1"), ("valve", "u1")),
    (("controller", "u2"), ("valve", "u2")),
    (("controller", "u3"), ("brake", "u1")),
    (("controller", "u_a"), ("piezo", "u")),
    (
        ("valve", "section_supply_1"),
        ("cylinder", "section_supply_1"),
    ),
    (
        ("valve", "section_1_exhaust"),
        ("cylinder", "section_1_exhaust"),
    ),
    (
        ("valve", "section_supply_2"),
        ("cylinder", "section_supply_2"),
    ),
    (
        ("valve", "section_2_exhaust"),
        ("cylinder", "section_2_exhaust"),
    ),
    (("brake", "opening"), ("cylinder", "brake_opening")),
    (("cylinder", "y"), ("piezo", "y_base")),
    (("cylinder", "a"), ("piezo", "a_base")),
    (("piezo", "y_load"), ("controller", "y")),
];

/// The connections of `system` are [`COUPLINGS`], no more, no fewer.
pub fn check_couplings(system: &System) -> Result<(), Error> {
    let w = &system.wiring;
    let end = |(role, var): End| -> Result<String, Error> {
        Ok(format!("{}.{var}", w.nodes[system.instance(role)?].name))
    };
    let expected: Vec<(String, String)> = COUPLINGS
        .iter()
        .map(|&(a, b)| Ok((end(a)?, end(b)?)))
        .collect::<Result<_, Error>>()?;
    let wired: Vec<(String, String)> = w
        .links
        .iter()
        .map(|l| (system.name(l.from), system.name(l.to)))
        .collect();
    if let Some((a, b)) = expected.iter().find(|c| !wired.contains(c)) {
        return Err(Error::new(format!(
            "the system does not connect {a} -> {b}, a coupling of the monolithic plant"
        )));
    }
    if let Some((a, b)) = wired.iter().find(|c| !expected.contains(c)) {
        return Err(Error::new(format!(
            "the system connects {a} -> {b}, which the monolithic plant does not model"
        )));
    }
    Ok(())
}

/// The commands the controller holds over a sample period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Commands {
    /// DPa coils [V].
    pub u1: f64,
    pub u2: f64,
    /// DPf coil [V].
    pub u3: f64,
    /// Piezo amplifier input [V].
    pub u_a: f64,
}

impl From<controller::bec::Signals> for Commands {
    fn from(s: controller::bec::Signals) -> Self {
        Self {
            u1: s.u1,
            u2: s.u2,
            u3: s.u3,
            u_a: s.u_a,
        }
    }
}

/// The monolithic plant.
#[derive(Debug, Clone)]
pub struct Plant {
    pub dpa: Valve,
    pub dpf: Valve,
    /// Cylinder parameters, state (SI) and modes.
    pub mpl: Params,
    pub mpl_state: State,
    pub mpl_modes: Modes,
    /// The cylinder's unconnected inputs (their FMU start values).
    pub f_r: f64,
    pub p_a: f64,
    pub sep: Sep,
    pub sep_states: Vec<f64>,
    /// Prandtl-Ishlinskii memory (committed at the end of every period, as
    /// the FMU commits it at every communication point).
    pub sep_memory: Vec<f64>,
    /// Piezo amplifier input [V].
    pub u_a: f64,
    /// Piezo stroke and nominal voltage, for the state nominals.
    sep_stroke: f64,
    sep_v_nominal: f64,
    integrator: Integrator,
}

/// What follows from the states of the valves and the cylinder.
struct Coupled {
    inputs: Inputs,
    state: State,
    rate: State,
}

impl Plant {
    /// From initialized FMU structs (see [`Fmus::initialize`]): the same
    /// physics values, states and modes each FMU's `initialize` computed.
    pub fn from_fmus(f: &Fmus) -> Self {
        let sep = f.sep.system().clone();
        let mut sep_states = vec![0.0; sep.n_states()];
        OdeModel::states(&f.sep, &mut sep_states);
        let mpl_inputs = f.mpl.inputs();
        Self {
            dpa: f.dpa.physics().clone(),
            dpf: f.dpf.physics().clone(),
            mpl: f.mpl.params(),
            mpl_state: f.mpl.state(),
            mpl_modes: f.mpl.modes(),
            f_r: mpl_inputs.f_r,
            p_a: mpl_inputs.p_a,
            sep,
            sep_states,
            sep_memory: f.sep.memory().to_vec(),
            u_a: f.sep.u,
            sep_stroke: f.sep.stroke,
            sep_v_nominal: f.sep.v_nominal,
            integrator: Integrator::default(),
        }
    }

    /// The cylinder's inputs from the valve states in `x`.
    fn cylinder_inputs(&self, x: &[f64]) -> Inputs {
        let s = self.dpa.sections_at(x[DPA + 2]);
        let brake =
            self.dpf.sections_at(x[DPF + 2]).supply_1 / self.dpf.params.metering.nominal_section();
        Inputs {
            supply: [s.supply_1, s.supply_2],
            exhaust: [s.exhaust_1, s.exhaust_2],
            brake_opening: brake,
            f_r: self.f_r,
            p_a: self.p_a,
        }
    }

    fn coupled(&self, x: &[f64]) -> Coupled {
        let inputs = self.cylinder_inputs(x);
        let state = State::from_scaled(&x[MPL..SEP]);
        let rate = self.mpl.derivatives(&inputs, &self.mpl_modes, &state);
        Coupled {
            inputs,
            state,
            rate,
        }
    }

    /// The full state vector now.
    pub fn state_vector(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.n_states()];
        self.states(&mut x);
        x
    }

    /// Load position y_load = y + x [m].
    pub fn y_load(&self) -> f64 {
        self.mpl_state.y + self.sep_states[SEP_X]
    }

    /// Slide acceleration a [m/s²] at the present state (what the cylinder
    /// FMU reports as `a`).
    pub fn acceleration(&self) -> f64 {
        self.coupled(&self.state_vector()).rate.v
    }

    /// The cylinder inputs at the present state (what DPa and DPf would
    /// hand to the cylinder FMU).
    pub fn cylinder_inputs_now(&self) -> Inputs {
        self.cylinder_inputs(&self.state_vector())
    }

    /// One sample period: apply the commands, bring the modes up to date
    /// with them (as each FMU's `do_step` does at a communication point),
    /// integrate `[t, t + h]` as one system, commit the piezo's memory.
    pub fn advance(
        &mut self,
        cx: &StepContext,
        t: f64,
        h: f64,
        c: Commands,
    ) -> Result<StepOutcome, ModelError> {
        self.dpa.u = [c.u1, c.u2];
        // DPf's u2 is no coupling: it keeps the value it was initialized
        // with (its start value, or a --set).
        self.dpf.u[0] = c.u3;
        self.u_a = c.u_a;
        self.dpa.make_consistent();
        self.dpf.make_consistent();
        let inputs = self.cylinder_inputs_now();
        self.mpl
            .settle(&inputs, &mut self.mpl_modes, &mut self.mpl_state);
        let outcome = ode::integrate(self, cx, t, h)?;
        self.sep.commit(&self.sep_states, &mut self.sep_memory);
        Ok(outcome)
    }

    /// Internal solver steps and events so far.
    pub fn solver_stats(&self) -> (u64, u64) {
        (self.integrator.steps, self.integrator.events)
    }
}

impl OdeModel for Plant {
    fn n_states(&self) -> usize {
        SEP + self.sep_states.len()
    }

    fn n_events(&self) -> usize {
        N_EVENTS
    }

    fn states(&self, x: &mut [f64]) {
        self.dpa.states(&mut x[DPA..DPF]);
        self.dpf.states(&mut x[DPF..MPL]);
        self.mpl_state.to_scaled(&mut x[MPL..SEP]);
        x[SEP..].copy_from_slice(&self.sep_states);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.dpa.set_states(&x[DPA..DPF]);
        self.dpf.set_states(&x[DPF..MPL]);
        self.mpl_state = State::from_scaled(&x[MPL..SEP]);
        self.sep_states.copy_from_slice(&x[SEP..]);
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.dpa.derivatives(t, &x[DPA..DPF], &mut dx[DPA..DPF]);
        self.dpf.derivatives(t, &x[DPF..MPL], &mut dx[DPF..MPL]);
        let c = self.coupled(x);
        c.rate.to_scaled(&mut dx[MPL..SEP]);
        // The stage rides on the slide: its base accelerates with dv/dt of
        // this very evaluation (y_base enters only y_load, not the RHS).
        self.sep.derivatives(
            &x[SEP..],
            self.u_a,
            c.rate.v,
            &self.sep_memory,
            &mut dx[SEP..],
        );
    }

    fn event_indicators(&self, t: f64, x: &[f64], g: &mut [f64]) {
        self.dpa.event_indicators(t, &x[DPA..DPF], &mut g[..EV_DPF]);
        self.dpf
            .event_indicators(t, &x[DPF..MPL], &mut g[EV_DPF..EV_MPL]);
        let inputs = self.cylinder_inputs(x);
        let state = State::from_scaled(&x[MPL..SEP]);
        g[EV_MPL..].copy_from_slice(&self.mpl.indicators(&inputs, &self.mpl_modes, &state));
    }

    fn on_event(&mut self, cx: &StepContext, t: f64, x: &mut [f64], index: usize) -> EventAction {
        match index {
            i if i < EV_DPF => self.dpa.on_event(cx, t, &mut x[DPA..DPF], i),
            i if i < EV_MPL => self.dpf.on_event(cx, t, &mut x[DPF..MPL], i - EV_DPF),
            i => {
                let Coupled {
                    inputs, mut state, ..
                } = self.coupled(x);
                self.mpl
                    .on_event(&inputs, &mut self.mpl_modes, &mut state, i - EV_MPL);
                state.to_scaled(&mut x[MPL..SEP]);
                self.mpl_state = state;
                EventAction::Continue
            }
        }
    }

    fn nominals(&self, nominal: &mut [f64]) {
        self.dpa.nominals(&mut nominal[DPA..DPF]);
        self.dpf.nominals(&mut nominal[DPF..MPL]);
        // The cylinder's state vector is already scaled to order 1.
        nominal[MPL..SEP].fill(1.0);
        self.sep
            .nominals(self.sep_stroke, self.sep_v_nominal, &mut nominal[SEP..]);
    }

    fn integrator(&mut self) -> &mut Integrator {
        &mut self.integrator
    }
}
