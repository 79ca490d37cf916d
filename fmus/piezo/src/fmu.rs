//! The FMU glue: variables, parameter checks, and the hand-over of the
//! SEP system (`physics::sep`) to the export layer's integrator.

use fmu_export::checks::{declared_bounds, non_negative, positive};
use fmu_export::ode::{self, Integrator, Method, OdeModel};
use fmu_export::{
    ContinuousState, FmuModel, InitialDependencies, InputRamps, Model, ModelError, ModelExchange,
    StepContext, StepOutcome,
};
use serde::{Deserialize, Serialize};

use crate::physics::amplifier::Amplifier;
use crate::physics::hysteresis::{BoucWen, Kind, PrandtlIshlinskii};
use crate::physics::sep::{Hysteresis, Sep};
use crate::physics::stack::Stack;
use crate::physics::stage::{Stage, Stops};

/// Piezoelectric compensator SEP (pneutronic): E-472 amplifier, P-287 lever-amplified stack with Bouc-Wen or Prandtl-Ishlinskii hysteresis, leaf-spring stage on the pneumatic slide (eqs. 16-18).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "piezo",
    model_name = "Piezo",
    stop_time = 0.05,
    step_size = 1e-4,
    tolerance = 1e-6
)]
pub struct Piezo {
    // ---- inputs ----
    /// Amplifier control voltage (0..10 V, 5 V nominal)
    // Discrete: the sampled controller holds it between its samples, so a
    // slope across a step would be an interpolation of a staircase.
    #[variable(vr = 0, causality = input, variability = discrete, start = 0.0, unit = "V", min = 0.0, max = 10.0)]
    pub u: f64,
    /// Position of the pneumatic slide the stage rides on
    #[variable(vr = 1, causality = input, start = 0.0, unit = "m", min = -10.0, max = 10.0)]
    pub y_base: f64,
    /// Acceleration of the pneumatic slide
    #[variable(vr = 2, causality = input, start = 0.0, unit = "m/s2", min = -100000.0, max = 100000.0)]
    pub a_base: f64,

    // ---- amplifier ----
    /// Amplifier voltage gain (E-472: 100 V/V)
    #[variable(vr = 3, causality = parameter, start = 100.0, unit = "1", min = 0.001, max = 100000.0)]
    pub gain: f64,
    /// Lower output rail of the amplifier
    #[variable(vr = 4, name = "V_amp_min", causality = parameter, start = 0.0, unit = "V", min = -10000.0, max = 10000.0)]
    pub v_amp_min: f64,
    /// Upper output rail of the amplifier
    #[variable(vr = 5, name = "V_amp_max", causality = parameter, start = 1000.0, unit = "V", min = -10000.0, max = 10000.0)]
    pub v_amp_max: f64,
    /// Small-signal bandwidth of the amplifier (first-order pole)
    #[variable(vr = 6, causality = parameter, start = 2000.0, unit = "Hz", min = 0.001, max = 100000000.0)]
    pub bandwidth: f64,
    /// Output current limit of the amplifier (slew rate I_max/C_s)
    #[variable(vr = 7, name = "I_max", causality = parameter, start = 0.02, unit = "A", min = 1.0e-06, max = 100.0)]
    pub i_max: f64,

    // ---- stack (eqs. 16-17) ----
    /// Stack capacitance (catalogue, free actuator)
    #[variable(vr = 8, name = "C_s", causality = parameter, start = 0.3e-6, unit = "F", min = 1.0e-12, max = 0.01)]
    pub c_s: f64,
    /// Actuator stiffness beta of eq. 16 (0.13 N/um)
    #[variable(vr = 9, causality = parameter, start = 1.3e5, unit = "N/m", min = 1.0, max = 10000000000.0)]
    pub beta: f64,
    /// Free stroke of the actuator at V_nominal, rising from rest (P-287: 700 um)
    #[variable(vr = 10, causality = parameter, start = 700e-6, unit = "m", min = 1.0e-07, max = 0.01)]
    pub stroke: f64,
    /// Voltage of the nominal stroke (P-287: 1000 V)
    #[variable(vr = 11, name = "V_nominal", causality = parameter, start = 1000.0, unit = "V", min = 1.0, max = 10000.0)]
    pub v_nominal: f64,
    /// Hysteresis model: 0 Bouc-Wen, 1 Prandtl-Ishlinskii, 2 none (linear)
    #[variable(vr = 12, causality = parameter, start = 0, min = 0, max = 2)]
    pub hysteresis: i32,
    /// Bouc-Wen alpha (share of the hysteretic part)
    #[variable(vr = 13, causality = parameter, start = 0.35, unit = "1", min = 0.001, max = 0.999)]
    pub bw_alpha: f64,
    /// Bouc-Wen beta
    #[variable(vr = 14, causality = parameter, start = 0.002, unit = "1/V", min = 0.0, max = 1.0)]
    pub bw_beta: f64,
    /// Bouc-Wen gamma
    #[variable(vr = 15, causality = parameter, start = 0.002, unit = "1/V", min = -1.0, max = 1.0)]
    pub bw_gamma: f64,
    /// Number of Prandtl-Ishlinskii play operators (widths 0, step, 2 step, ...)
    #[variable(vr = 16, causality = parameter, start = 10, min = 1, max = 1000)]
    pub pi_operators: i32,
    /// Width step of the play operators
    #[variable(vr = 17, causality = parameter, start = 50.0, unit = "V", min = 0.001, max = 10000.0)]
    pub pi_threshold_step: f64,
    /// Weight of each play operator of non-zero width relative to the linear one
    #[variable(vr = 18, causality = parameter, start = 0.1, unit = "1", min = 0.0, max = 100.0)]
    pub pi_weight_ratio: f64,
    /// Creep on (logarithmic, Kelvin-Voigt chain 0.1..100 s)
    #[variable(vr = 19, causality = parameter, start = false)]
    pub creep: bool,
    /// Creep per decade of time (PI: 0.01-0.02)
    #[variable(vr = 20, causality = parameter, start = 0.015, unit = "1", min = 0.0, max = 0.5)]
    pub creep_per_decade: f64,

    // ---- stage (eq. 18) ----
    /// Moving mass of the stage (plate and carried part)
    #[variable(vr = 21, causality = parameter, start = 0.5, unit = "kg", min = 0.0001, max = 100.0)]
    pub m: f64,
    /// Damping of the elastic guide and return spring
    #[variable(vr = 22, causality = parameter, start = 25.0, unit = "N.s/m", min = 0.0, max = 1000000.0)]
    pub c: f64,
    /// Stiffness of the leaf springs L1-L4 and return spring (keep below beta/10)
    #[variable(vr = 23, causality = parameter, start = 1300.0, unit = "N/m", min = 0.0, max = 1000000000.0)]
    pub k: f64,
    /// Payload carried on the stage, moving with it (A: the paper's load sits on the stage; 1-10 kg)
    #[variable(vr = 35, causality = parameter, start = 0.0, unit = "kg", min = 0.0, max = 10.0)]
    pub m_payload: f64,
    /// Lower end of the stage's travel relative to the slide: a stop (A: 0.1 mm below the rest position at 0 V)
    #[variable(vr = 36, causality = parameter, start = -0.1e-3, unit = "m", min = -0.01, max = 0.0)]
    pub x_stop_min: f64,
    /// Upper end of the stage's travel: a stop (A: 0.1 mm beyond the 0.7 mm stroke)
    #[variable(vr = 37, causality = parameter, start = 0.8e-3, unit = "m", min = 0.0, max = 0.01)]
    pub x_stop_max: f64,
    /// Contact stiffness of the stops (A: a steel stop behind a thin elastomer pad, 77 times beta)
    #[variable(vr = 38, causality = parameter, start = 1.0e7, unit = "N/m", min = 1.0, max = 1.0e10)]
    pub k_stop: f64,
    /// Contact damping of the stops (A: restitution about 0.6 at 3.5 kg moving)
    #[variable(vr = 39, causality = parameter, start = 2000.0, unit = "N.s/m", min = 0.0, max = 1.0e7)]
    pub c_stop: f64,

    // ---- calculated parameters ----
    /// Bouc-Wen piezoelectric gain d calibrated to the stroke (0 unless hysteresis = 0)
    #[variable(vr = 24, causality = calculatedParameter, unit = "m/V")]
    pub d_bw: f64,
    /// Weight p_0 of the linear Prandtl-Ishlinskii operator calibrated to the stroke (0 unless hysteresis = 1)
    #[variable(vr = 25, causality = calculatedParameter, unit = "m/V")]
    pub pi_p0: f64,
    /// Static stage displacement at V_nominal: stroke*beta/(beta+k)
    #[variable(vr = 26, causality = calculatedParameter, unit = "m")]
    pub x_static: f64,
    /// Small-signal resonance with the payload, sqrt((k+beta)/(m+m_payload))/(2 pi)
    #[variable(vr = 27, causality = calculatedParameter, unit = "Hz")]
    pub f_stage: f64,
    /// Damping ratio of that resonance, c/(2 sqrt((k+beta)(m+m_payload)))
    #[variable(vr = 40, causality = calculatedParameter, unit = "1")]
    pub zeta_stage: f64,

    // ---- outputs ----
    /// Stage displacement relative to the slide
    #[variable(vr = 28, causality = output, unit = "m", depends_on = [])]
    pub x: f64,
    /// Load position y_base + x
    #[variable(vr = 29, causality = output, unit = "m", depends_on = [y_base])]
    pub y_load: f64,
    /// Amplifier output (stack) voltage
    #[variable(vr = 30, name = "V_amp", causality = output, unit = "V", depends_on = [])]
    pub v_amp: f64,
    /// Stack current (eq. 17)
    #[variable(vr = 31, causality = output, unit = "A", depends_on = [u])]
    pub i_stack: f64,
    /// Actuator force on the stage (eq. 16)
    #[variable(vr = 32, name = "F_a", causality = output, unit = "N", depends_on = [])]
    pub f_a: f64,

    // ---- locals ----
    /// Stage velocity relative to the slide
    #[variable(vr = 33, causality = local, unit = "m/s")]
    pub x_dot: f64,
    /// Free displacement of the actuator (hysteresis + creep)
    #[variable(vr = 34, causality = local, unit = "m")]
    pub y_free: f64,

    /// The SEP system derived from the parameters by `initialize` (all of
    /// them are fixed, so once per run). Zero until then.
    sep: Sep,
    states: Vec<f64>,
    /// Prandtl-Ishlinskii operator outputs at the last communication point.
    memory: Vec<f64>,
    integrator: Integrator,
    /// `y_base` and `a_base` over the step, when the host gave their
    /// derivatives.
    ramps: InputRamps,
    /// `a_base` as the outputs' derivatives see it: at the end of the last
    /// step, until the host sets a new one.
    a_base_seen: f64,
}

mod model_exchange;

/// Value references the ramps, the output derivatives and the model
/// exchange states use.
mod vr {
    pub const U: u32 = 0;
    pub const Y_BASE: u32 = 1;
    pub const A_BASE: u32 = 2;
    pub const X: u32 = 28;
    pub const Y_LOAD: u32 = 29;
    pub const V_AMP: u32 = 30;
    pub const I_STACK: u32 = 31;
    pub const F_A: u32 = 32;
    pub const X_DOT: u32 = 33;
}

/// Half-width of the directional difference for the output derivatives
/// without a closed form: far below the stage's period (~1 ms) and the
/// amplifier's time constant.
const DERIVATIVE_DT: f64 = 1e-8;

impl Piezo {
    /// The integrator's memory and statistics (for benchmarks).
    pub fn integrator_stats(&self) -> &Integrator {
        &self.integrator
    }

    fn kind(&self) -> Result<Kind, ModelError> {
        Kind::from_index(self.hysteresis).ok_or_else(|| {
            ModelError::parameter(
                "hysteresis",
                self.hysteresis,
                "must be 0 (Bouc-Wen), 1 (Prandtl-Ishlinskii) or 2 (none)",
            )
        })
    }

    /// The SEP system for the present parameters.
    fn build(&self) -> Result<Sep, ModelError> {
        let hysteresis = match self.kind()? {
            Kind::BoucWen => {
                let bw = BoucWen::calibrated(
                    self.bw_alpha,
                    self.bw_beta,
                    self.bw_gamma,
                    self.stroke,
                    self.v_nominal,
                );
                if !(bw.d > 0.0 && bw.d.is_finite()) {
                    return Err(ModelError::parameter(
                        "bw_alpha",
                        self.bw_alpha,
                        "with this bw_beta/bw_gamma the Bouc-Wen loop leaves no stroke (calibrated d <= 0)",
                    ));
                }
                Hysteresis::BoucWen(bw)
            }
            Kind::PrandtlIshlinskii => {
                Hysteresis::PrandtlIshlinskii(PrandtlIshlinskii::calibrated(
                    self.pi_operators as usize,
                    self.pi_threshold_step,
                    self.pi_weight_ratio,
                    self.stroke,
                    self.v_nominal,
                ))
            }
            Kind::None => Hysteresis::Linear {
                d: self.stroke / self.v_nominal,
            },
        };
        Ok(Sep {
            amplifier: Amplifier::new(
                self.gain,
                self.v_amp_min,
                self.v_amp_max,
                self.bandwidth,
                self.i_max,
                self.c_s,
            ),
            stack: Stack::new(self.beta, self.stroke, self.v_nominal, self.c_s),
            stage: Stage {
                m: self.m + self.m_payload,
                c: self.c,
                k: self.k,
                stops: Stops {
                    x_min: self.x_stop_min,
                    x_max: self.x_stop_max,
                    k_stop: self.k_stop,
                    c_stop: self.c_stop,
                },
            },
            hysteresis,
            creep: self.creep.then_some(self.creep_per_decade),
        })
    }

    /// The SEP system built by `initialize`: lets a host couple the same
    /// equations without FMI (the monolithic reference of `reference/`),
    /// with [`Self::memory`] and the states of `OdeModel`.
    pub fn system(&self) -> &Sep {
        &self.sep
    }

    /// The Prandtl-Ishlinskii operator outputs committed at the last
    /// communication point (empty for the other hysteresis models).
    pub fn memory(&self) -> &[f64] {
        &self.memory
    }

    /// The slide's position and acceleration at `t` of the step.
    fn base_at(&self, t: f64) -> (f64, f64) {
        (
            self.ramps.at(vr::Y_BASE, self.y_base, t),
            self.ramps.at(vr::A_BASE, self.a_base, t),
        )
    }

    /// The outputs at an instant where the slide is at `(y_base, a_base)`.
    fn update_outputs_at(&mut self, (y_base, a_base): (f64, f64)) {
        self.a_base_seen = a_base;
        let o = self.sep.outputs(&self.states, self.u, &self.memory);
        self.x = o.x;
        self.x_dot = o.x_dot;
        self.y_load = y_base + o.x;
        self.v_amp = o.v_amp;
        self.i_stack = o.i_stack;
        self.f_a = o.f_a;
        self.y_free = o.y_free;
    }
}

impl Model for Piezo {
    // Negated comparisons on purpose: a NaN parameter must fail them.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn validate(&self) -> Result<(), ModelError> {
        // The declared min/max first: the description and the model
        // accept the same values.
        declared_bounds(self)?;
        positive("gain", self.gain)?;
        if !(self.v_amp_max > self.v_amp_min) {
            return Err(ModelError::parameter(
                "V_amp_max",
                self.v_amp_max,
                "must be above V_amp_min",
            ));
        }
        positive("bandwidth", self.bandwidth)?;
        positive("I_max", self.i_max)?;
        positive("C_s", self.c_s)?;
        positive("beta", self.beta)?;
        positive("stroke", self.stroke)?;
        positive("V_nominal", self.v_nominal)?;
        let stack = Stack::new(self.beta, self.stroke, self.v_nominal, self.c_s);
        if !(stack.blocked_capacitance() > 0.0) {
            return Err(ModelError::parameter(
                "C_s",
                self.c_s,
                &format!("must exceed the motional capacitance beta*(stroke/V_nominal)^2 = {:e} F (eq. 17)", self.c_s - stack.blocked_capacitance()),
            ));
        }
        match self.kind()? {
            Kind::BoucWen => {
                if !(self.bw_alpha > 0.0 && self.bw_alpha < 1.0) {
                    return Err(ModelError::parameter(
                        "bw_alpha",
                        self.bw_alpha,
                        "must be in (0, 1)",
                    ));
                }
                if !(self.bw_beta + self.bw_gamma > 0.0 && self.bw_beta.is_finite()) {
                    return Err(ModelError::parameter(
                        "bw_beta",
                        self.bw_beta,
                        "bw_beta + bw_gamma must be > 0 (bounded loop)",
                    ));
                }
                if !(self.bw_gamma.abs() <= self.bw_beta) {
                    return Err(ModelError::parameter(
                        "bw_gamma",
                        self.bw_gamma,
                        "|bw_gamma| must not exceed bw_beta (clockwise loop)",
                    ));
                }
            }
            Kind::PrandtlIshlinskii => {
                if !(1..=1000).contains(&self.pi_operators) {
                    return Err(ModelError::parameter(
                        "pi_operators",
                        self.pi_operators,
                        "must be in 1..1000",
                    ));
                }
                positive("pi_threshold_step", self.pi_threshold_step)?;
                non_negative("pi_weight_ratio", self.pi_weight_ratio)?;
            }
            Kind::None => {}
        }
        if !(self.creep_per_decade >= 0.0 && self.creep_per_decade < 1.0) {
            return Err(ModelError::parameter(
                "creep_per_decade",
                self.creep_per_decade,
                "must be in [0, 1)",
            ));
        }
        positive("m", self.m)?;
        non_negative("c", self.c)?;
        non_negative("k", self.k)?;
        non_negative("m_payload", self.m_payload)?;
        if !(self.x_stop_min < 0.0) {
            return Err(ModelError::parameter(
                "x_stop_min",
                self.x_stop_min,
                "must be below 0, the stage's rest position at 0 V",
            ));
        }
        if !(self.x_stop_max > 0.0) {
            return Err(ModelError::parameter(
                "x_stop_max",
                self.x_stop_max,
                "must be above 0, the stage's rest position at 0 V",
            ));
        }
        positive("k_stop", self.k_stop)?;
        non_negative("c_stop", self.c_stop)?;
        self.build().map(|_| ())
    }

    /// The system, states and memory of a restored state are the ones
    /// these parameters give: the integrator and the play operators index
    /// them by the sizes the system implies.
    fn check_restored(&self) -> Result<(), ModelError> {
        let sep = self.build()?;
        let (states, memory) = sep.initial(self.u, self.a_base);
        if self.sep != sep || self.states.len() != states.len() || self.memory.len() != memory.len()
        {
            return Err(ModelError::new(format!(
                "the restored system does not follow from its parameters ({} states and {} operator memories, these parameters give {} and {})",
                self.states.len(),
                self.memory.len(),
                states.len(),
                memory.len()
            )));
        }
        Ok(())
    }

    fn initialize(&mut self, _cx: &StepContext, _t0: f64) -> Result<(), ModelError> {
        let sep = self.build()?;
        let (states, memory) = sep.initial(self.u, self.a_base);
        // Informative only: 0 for the model not chosen.
        (self.d_bw, self.pi_p0) = match &sep.hysteresis {
            Hysteresis::BoucWen(bw) => (bw.d, 0.0),
            Hysteresis::PrandtlIshlinskii(pi) => (0.0, pi.weights[0]),
            Hysteresis::Linear { .. } => (0.0, 0.0),
        };
        self.x_static = sep.stage.static_displacement(self.beta, self.stroke, 0.0);
        self.f_stage = sep.stage.natural_frequency(self.beta);
        self.zeta_stage = sep.stage.damping_ratio(self.beta);
        self.states = states;
        self.memory = memory;
        self.sep = sep;
        // The persistent ROS34PW2 (fmu_export::ode).
        self.integrator = Integrator::with_method(Method::Rosenbrock34);
        self.update_outputs_at((self.y_base, self.a_base));
        Ok(())
    }

    /// y_load = y_base + x is direct feedthrough: a new slide position is
    /// visible at once, without a step (and i_stack follows u). Only called
    /// after initialization, when an input changed between steps.
    fn calculate_outputs(&mut self) {
        self.update_outputs_at((self.y_base, self.a_base));
    }

    /// The calculated parameters come from the parameters alone; the
    /// outputs from the initial equilibrium at the inputs (`initial(u,
    /// a_base)`, y_load = y_base + x).
    /// y_load also adds the slide's position; the states and their
    /// derivatives follow from u and a_base alone.
    fn initial_dependencies(vr: u32) -> Option<InitialDependencies> {
        Some(if (24..=27).contains(&vr) || vr == 40 {
            InitialDependencies::ParametersAnd(&[])
        } else if vr == vr::Y_LOAD {
            InitialDependencies::ParametersAnd(&[vr::U, vr::Y_BASE, vr::A_BASE])
        } else {
            InitialDependencies::ParametersAnd(&[vr::U, vr::A_BASE])
        })
    }

    const CONTINUOUS_STATES: &'static [ContinuousState] = model_exchange::CONTINUOUS_STATES;

    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        Some(self)
    }

    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        // The amplifier command is held between the controller's samples:
        // where it switched, the dynamics jumped.
        self.integrator.reset_on_jump([self.u]);
        // Interpolated inputs make the right-hand side depend on t.
        self.integrator.set_inputs_vary(!self.ramps.is_constant());
        let outcome = ode::integrate(self, cx, t, h)?;
        self.sep.commit(&self.states, &mut self.memory);
        let t_end = match outcome {
            StepOutcome::Completed => t + h,
            StepOutcome::Terminated { at, .. } => at,
        };
        // With the slide's ramp, y_load at the end of the step is where
        // the slide is then, not where it was at the start.
        self.update_outputs_at(self.base_at(t_end));
        Ok(outcome)
    }

    fn input_ramps(&mut self) -> Option<&mut InputRamps> {
        Some(&mut self.ramps)
    }

    /// Order 1: x' and V_amp' are states' derivatives; the second order
    /// would need the stage's jerk and the hysteresis' curvature.
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 1;

    /// y_load' = y_base' + x', with y_base' the derivative the host gave
    /// for the coming step, else 0: this FMU does not know how the slide
    /// moves unless told.
    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        if order != 1 {
            return None;
        }
        let s = &self.states;
        let n = s.len();
        // Stack scratch: a host asks for derivatives at every communication
        // point (the interpolating algorithms), which must not allocate.
        let mut rate = [0.0; ode::MAX_N];
        self.sep
            .derivatives(s, self.u, self.a_base_seen, &self.memory, &mut rate[..n]);
        let moved = |e: f64| {
            let mut x = [0.0; ode::MAX_N];
            for (xi, (si, d)) in x.iter_mut().zip(s.iter().zip(&rate[..n])) {
                *xi = si + e * d;
            }
            self.sep.outputs(&x[..n], self.u, &self.memory)
        };
        let central = |f: fn(&crate::physics::sep::Outputs) -> f64| {
            (f(&moved(DERIVATIVE_DT)) - f(&moved(-DERIVATIVE_DT))) / (2.0 * DERIVATIVE_DT)
        };
        use crate::physics::sep::{V, XDOT};
        match vr {
            vr::X => Some(s[XDOT]),
            vr::Y_LOAD => Some(s[XDOT] + self.ramps.given(vr::Y_BASE, 1)),
            vr::V_AMP => Some(rate[V]),
            // No closed form: the central difference along the states' own
            // rates (u is held: it is discrete).
            vr::I_STACK => Some(central(|o| o.i_stack)),
            vr::F_A => Some(central(|o| o.f_a)),
            _ => None,
        }
    }
}

impl OdeModel for Piezo {
    fn n_states(&self) -> usize {
        self.sep.n_states()
    }

    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.states);
    }

    fn set_states(&mut self, x: &[f64]) {
        self.states.copy_from_slice(x);
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let (_, a_base) = self.base_at(t);
        self.sep.derivatives(x, self.u, a_base, &self.memory, dx);
    }

    /// The clearances to the stops: the contact force switches on there.
    fn n_events(&self) -> usize {
        self.sep.n_events()
    }

    fn event_indicators(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        self.sep.event_indicators(x, g);
    }

    fn nominals(&self, nominal: &mut [f64]) {
        self.sep.nominals(self.stroke, self.v_nominal, nominal);
    }

    /// Analytic (`Sep::jacobian`): the Rosenbrock step's matrix and the
    /// state part of `fmi2GetDirectionalDerivative`.
    fn jacobian(&self, _t: f64, x: &[f64], jac: &mut [f64]) -> bool {
        self.sep.jacobian(x, self.u, &self.memory, jac);
        true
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
