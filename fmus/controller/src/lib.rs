//! Electronic control block BEC (paper, sections 2 and 4): iterative
//! learning of the braking start for the pneumatic gross positioning
//! (Figs. 3-4, Table 1, eq. 32) and a PI loop on the piezo amplifier input
//! for the fine positioning, as an FMI 2.0 co-simulation FMU.
//!
//! - [`bec`]: the program itself, plain Rust (state machine, learning law,
//!   PI, standstill detection, transducer quantisation, eq. 31);
//! - [`clock`]: which sample instants fall in a communication step;
//! - this file: the FMU variables and the thin glue to the export layer;
//! - `fmu/`: the shell crate that exports it as the FMU (`export_fmu!`);
//!   this crate itself is a plain library, linkable next to the others.
//!
//! Discrete time: the program runs at t_k = t0 + k·T_s. A `doStep(t, h)`
//! runs every sample instant in [t, t + h) with the input `y` set before the
//! call (zero-order hold); the outputs after the call are those of the last
//! sample.
//!
//! A sample instant runs when its input arrives: at a communication point
//! t that is a sample instant not yet taken, setting `y` runs that sample
//! provisionally, from the program's state before it, and the outputs
//! answer the y just set (direct feedthrough, declared: every output
//! depends on `y`). Setting `y` again re-runs it from the same state (the
//! last value wins); the `doStep` from t commits it. Until `y` is set at t
//! the outputs stay those of the previous sample (the left limit), so a
//! host that reads the outputs after a step and sets the inputs before the
//! next sees what it saw before. Jacobi hosts that pass feedthrough at the
//! communication point get the command of y(t) for [t, t + h), as a
//! Gauss-Seidel host stepping the controller first does.

pub mod bec;
pub mod clock;

use fmu_export::ode::{EventAction, Integrator, OdeModel};
use fmu_export::{
    ContinuousState, FmuModel, InitialDependencies, Model, ModelError, ModelExchange, StepContext,
    StepOutcome,
};
use serde::{Deserialize, Serialize};

use bec::learning::LearningGains;
use bec::piezo_pi::PiGains;
use bec::state_machine::CoastData;
use bec::{Bec, Note, Phase, Settings};
use clock::SampleClock;

/// The paper's experiment: the start value of every parameter the program
/// has a default for (the eq. 31 coast data exist only as FMU parameters).
const S: Settings = Settings::PAPER;

/// Electronic control block BEC: iterative learning of the braking start (pneumatic stage) and PI on the piezo amplifier input (pneutronic).
#[derive(FmuModel, Debug, Clone, Serialize, Deserialize)]
#[fmu(
    model_identifier = "controller",
    model_name = "BEC controller",
    stop_time = 1.0,
    step_size = 1e-3
)]
pub struct Controller {
    // ---- input ---------------------------------------------------------
    /// Load position from the transducer Tp (quantised inside to `resolution`)
    #[variable(vr = 0, causality = input, start = 0.0, unit = "m", min = -1.0, max = 1.0)]
    pub y: f64,

    // ---- parameters: scenario (paper, section 4) -------------------------
    /// Sample period of the controller (A: PIC24 loop)
    #[variable(vr = 1, name = "T_s", causality = parameter, start = S.ts, unit = "s", min = 1e-6, max = 1.0)]
    pub t_s: f64,
    /// Transducer resolution (paper: 0.025 mm)
    #[variable(vr = 2, causality = parameter, start = S.resolution, unit = "m", min = 1e-9, max = 0.01)]
    pub resolution: f64,
    /// Target position y_p (paper: 250 mm)
    #[variable(vr = 3, causality = parameter, start = S.y_p, unit = "m", min = -1.0, max = 1.0)]
    pub y_p: f64,
    /// Retract (reference) position y_r of the trials after the first (paper: 200 mm)
    #[variable(vr = 4, causality = parameter, start = S.y_r, unit = "m", min = -1.0, max = 1.0)]
    pub y_r: f64,
    /// Initial braking start y_f,0 (paper: 220 mm); unused if y_f0_from_eq31
    #[variable(vr = 5, causality = parameter, start = S.y_f0, unit = "m", min = -1.0, max = 1.0)]
    pub y_f0: f64,
    /// Compute y_f,0 from the AL coast (eq. 31, re-derived) with m_r, c_eta, F_resist, v_f
    #[variable(vr = 6, causality = parameter, start = S.eq31.is_some())]
    pub y_f0_from_eq31: bool,
    /// eq. 31: moving mass (A, parameters.md: 3 kg)
    #[variable(vr = 7, causality = parameter, start = 3.0, unit = "kg", min = 0.001, max = 10000.0)]
    pub m_r: f64,
    /// eq. 31: viscous friction coefficient (A, parameters.md: 60 N.s/m)
    #[variable(vr = 8, causality = parameter, start = 60.0, unit = "N.s/m", min = 0.0, max = 100000.0)]
    pub c_eta: f64,
    /// eq. 31: constant resistance F during the AL coast (A: Coulomb friction 20 N)
    #[variable(vr = 9, name = "F_resist", causality = parameter, start = 20.0, unit = "N", min = 0.0, max = 100000.0)]
    pub f_resist: f64,
    /// eq. 31: speed at the end of AR (A, parameters.md: ~0.8 m/s)
    #[variable(vr = 10, causality = parameter, start = 0.8, unit = "m/s", min = 0.0001, max = 10.0)]
    pub v_f: f64,
    /// The load must never pass this position (just short of the 0.5 m stroke end, A): Failed
    #[variable(vr = 11, causality = parameter, start = S.y_limit, unit = "m", min = -1.0, max = 1.0)]
    pub y_limit: f64,

    // ---- parameters: error bands ---------------------------------------
    /// Pneumatic error band eps_p (paper, experiment: 1 mm; simulation: 0.25 mm)
    #[variable(vr = 12, causality = parameter, start = S.eps_p, unit = "m", min = 1.0e-09, max = 0.1)]
    pub eps_p: f64,
    /// Final error band eps_piezo of the true position: Done when the measured error is within eps_piezo - resolution/2 (0 counts at the default, one transducer count, the finest band Tp can verify; paper: final error 0.05 mm)
    #[variable(vr = 13, causality = parameter, start = S.eps_piezo, unit = "m", min = 1.0e-09, max = 0.1)]
    pub eps_piezo: f64,
    /// Largest error the piezo corrects from its nominal input: half its 700 um stroke (paper)
    #[variable(vr = 14, causality = parameter, start = S.piezo_range, unit = "m", min = 1.0e-09, max = 0.01)]
    pub piezo_range: f64,

    // ---- parameters: learning (eq. 32) -----------------------------------
    /// Initial convergence factor lambda_0 of eq. 32 (A)
    #[variable(vr = 15, causality = parameter, start = S.learning.lambda0, unit = "1", min = 0.001, max = 1000.0)]
    pub lambda0: f64,
    /// lambda is multiplied by this while the sign of eps stays (paper: lambda > 1; A: 1.5)
    #[variable(vr = 16, causality = parameter, start = S.learning.grow, unit = "1", min = 1.0, max = 100.0)]
    pub lambda_grow: f64,
    /// lambda is multiplied by this when the sign of eps alternates (paper: lambda < 1; A: 0.5)
    #[variable(vr = 17, causality = parameter, start = S.learning.shrink, unit = "1", min = 0.001, max = 1.0)]
    pub lambda_shrink: f64,
    /// Lower bound of lambda (A)
    #[variable(vr = 18, causality = parameter, start = S.learning.lambda_min, unit = "1", min = 0.001, max = 1000.0)]
    pub lambda_min: f64,
    /// Upper bound of lambda (A)
    #[variable(vr = 19, causality = parameter, start = S.learning.lambda_max, unit = "1", min = 0.001, max = 1000.0)]
    pub lambda_max: f64,
    /// Use a secant estimate of the plant slope once two trials allow it (DESIGN.md option)
    #[variable(vr = 20, causality = parameter, start = S.learning.secant)]
    pub secant: bool,

    // ---- parameters: piezo PI ------------------------------------------
    /// Proportional gain of the piezo PI (loop gain 0.35 at the stage resonance: 70 um/V times Q = 10)
    #[variable(vr = 21, causality = parameter, start = S.pi.kp, unit = "V/m", min = 0.0, max = 1000000000.0)]
    pub kp_piezo: f64,
    /// Integral gain of the piezo PI (crossover 2.2 Hz, closed-loop time constant ~74 ms)
    #[variable(vr = 22, causality = parameter, start = S.pi.ki, unit = "V/(m.s)", min = 1.0e-06, max = 1000000000000.0)]
    pub ki_piezo: f64,
    /// Nominal amplifier input, mid-travel of the piezo (paper, Table 1)
    #[variable(vr = 23, causality = parameter, start = S.pi.u0, unit = "V", min = -100.0, max = 100.0)]
    pub u_a_nominal: f64,
    /// Lowest amplifier input (PI E-472: 0..10 V)
    #[variable(vr = 24, causality = parameter, start = S.pi.u_min, unit = "V", min = -100.0, max = 100.0)]
    pub u_a_min: f64,
    /// Highest amplifier input (PI E-472: 0..10 V)
    #[variable(vr = 25, causality = parameter, start = S.pi.u_max, unit = "V", min = -100.0, max = 100.0)]
    pub u_a_max: f64,

    // ---- parameters: signals, limits and timing -------------------------
    /// Coil voltage of the valve solenoids (paper, Table 1: 24 V)
    #[variable(vr = 26, causality = parameter, start = S.u_coil, unit = "V", min = 0.1, max = 30.0)]
    pub u_coil: f64,
    /// Most trials (AR runs) before Failed (A)
    #[variable(vr = 27, causality = parameter, start = S.max_trials, min = 1, max = 1000)]
    pub max_trials: i32,
    /// Rest = the count stays within rest_band this long (A)
    #[variable(vr = 28, causality = parameter, start = S.t_standstill, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_standstill: f64,
    /// Spread of the quantised position still taken as rest (A: one count, the flicker of a position on a count edge)
    #[variable(vr = 29, causality = parameter, start = S.rest_band, unit = "m", min = 0.0, max = 0.01)]
    pub rest_band: f64,
    /// Shortest stay in S, brake engaging (A: brake response 20 ms + margin)
    #[variable(vr = 30, causality = parameter, start = S.t_brake, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_brake: f64,
    /// |eps| <= eps_piezo must hold this long before Done (A)
    #[variable(vr = 31, causality = parameter, start = S.t_settle, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_settle: f64,
    /// Piezo saturated with |eps| > eps_piezo this long: back to a pneumatic trial (A)
    #[variable(vr = 32, causality = parameter, start = S.t_piezo_saturation, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_piezo_saturation: f64,
    /// AR/RR without advancing this long is a stall: Failed (A)
    #[variable(vr = 33, causality = parameter, start = S.t_stall, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_stall: f64,
    /// No phase may last longer: Failed (A)
    #[variable(vr = 34, causality = parameter, start = S.t_timeout, unit = "s", min = 1.0e-06, max = 10000.0)]
    pub t_timeout: f64,
    /// Start AL at the sample nearest the crossing of y_f (speed from the last two counts) instead of the first past it
    #[variable(vr = 35, causality = parameter, start = S.predictive_switch)]
    pub predictive_switch: bool,

    // ---- outputs (Table 1 and the learning state) -----------------------
    /// Solenoid 1 of the 5/3 valve DPa
    #[variable(vr = 36, causality = output, variability = discrete, unit = "V", depends_on = [y])]
    pub u1: f64,
    /// Solenoid 2 of the 5/3 valve DPa
    #[variable(vr = 37, causality = output, variability = discrete, unit = "V", depends_on = [y])]
    pub u2: f64,
    /// Solenoid of the brake valve DPf (on = brake released)
    #[variable(vr = 38, causality = output, variability = discrete, unit = "V", depends_on = [y])]
    pub u3: f64,
    /// Piezo amplifier input (5 V nominal, PI output in the piezo phase)
    #[variable(vr = 39, causality = output, variability = discrete, unit = "V", depends_on = [y])]
    pub u_a: f64,
    /// Phase: 0 Reference, 1 AR, 2 AL, 3 S, 4 RR, 5 Piezo, 6 Done, 7 Failed
    #[variable(vr = 40, causality = output, depends_on = [y])]
    pub phase: i32,
    /// Trials (AR runs) started so far, k
    #[variable(vr = 41, causality = output, depends_on = [y])]
    pub trial: i32,
    /// Braking start y_f,k of the current (or next) trial
    #[variable(vr = 42, causality = output, variability = discrete, unit = "m", depends_on = [y])]
    pub y_f: f64,
    /// Gross error eps_k = y_p - y_k of the last trial (0 before the first)
    #[variable(vr = 43, causality = output, variability = discrete, unit = "m", depends_on = [y])]
    pub epsilon: f64,
    /// Positioned (phase Done)
    #[variable(vr = 44, causality = output, depends_on = [y])]
    pub done: bool,
    /// Convergence factor lambda of the last learning update
    #[variable(vr = 45, causality = output, variability = discrete, unit = "1", depends_on = [y])]
    pub lambda: f64,
    /// Quantised load position the controller works with
    #[variable(vr = 46, causality = output, variability = discrete, unit = "m", depends_on = [y])]
    pub y_q: f64,

    // ---- parameters: piezo PI, the notch at the loaded stage's resonance --
    /// Resonance of the loaded piezo stage the PI's notch takes out: the piezo FMU's f_stage (0: no notch)
    #[variable(vr = 47, causality = parameter, start = S.pi.f_stage, unit = "Hz", min = 0.0, max = 100000.0)]
    pub f_piezo_stage: f64,
    /// Damping ratio of that resonance: the piezo FMU's zeta_stage
    #[variable(vr = 48, causality = parameter, start = S.pi.zeta_stage, unit = "1", min = 0.0, max = 0.999)]
    pub zeta_piezo_stage: f64,
    // ---- parameters added after the outputs (value references kept) ------
    /// eq. 31: release time of the 5/3 valve, travelled at v_f before the coast (A: valve FMU, 24 V off, spool past its overlap: ~28 ms; 0..0.2 s)
    #[variable(vr = 49, causality = parameter, start = 0.028, unit = "s", min = 0.0, max = 0.2)]
    pub t_release: f64,
    /// Brake (AR -> AL, and RR -> S) by a timer at the crossing predicted from the last samples: exact with a host that takes the FMU state and redoes a step (algorithm adaptive) or in model exchange, else at the nearest communication point
    #[variable(vr = 51, causality = parameter, start = S.timer_switch)]
    pub timer_switch: bool,
    /// Fixed offset d_r of the retract's stopping distance D = d_r + v*t_d + a*t_d^2/2 past the RR braking point (v, a: backward speed and acceleration at the command; A: 0, the dead time explains the stops measured over 1-10 kg; -0.2..0.2 m)
    #[variable(vr = 50, causality = parameter, start = S.d_rr_coast0, unit = "m", min = -0.2, max = 0.2)]
    pub d_rr_coast0: f64,
    /// First guess of the retract's dead time t_d (valve and brake: the slide goes on with its speed and acceleration this long past the RR braking command), learned from each retract (A: measured in the paper system at 3 kg, 7 bar: 41.1 ms; 38-46 ms over 1-10 kg; 0..0.5 s)
    #[variable(vr = 52, causality = parameter, start = S.t_rr_speed, unit = "s", min = 0.0, max = 0.5)]
    pub t_rr_speed: f64,
    /// Gross error a pneumatic trial must land within to go to the piezo while trials up to trials_gross remain (paper: 0.2 mm gross error; later trials need only the piezo's range; (0, eps_p])
    #[variable(vr = 53, causality = parameter, start = S.eps_gross, unit = "m", min = 1.0e-09, max = 0.1)]
    pub eps_gross: f64,
    /// The last trial that must land within eps_gross (A: 4, so that the paper's 5 trials hold when a trial misses it)
    #[variable(vr = 54, causality = parameter, start = S.trials_gross, min = 0, max = 1000)]
    pub trials_gross: i32,

    bec: Bec,
    clock: SampleClock,
    /// The communication point reached [s]: where a sample may run
    /// provisionally when `y` is set (see the crate documentation).
    now: f64,
    /// The last step's size [s] and whether its host could redo it: what
    /// the provisional sample takes the next step to be, for a braking
    /// timer that step would fire at its start.
    last_h: f64,
    last_roll_back: bool,
    /// Unused: the controller has no continuous states (see its
    /// `OdeModel`), but the trait hands out an integrator.
    integrator: Integrator,
}

impl Controller {
    /// The program's settings from the parameters.
    pub fn settings(&self) -> Settings {
        Settings {
            ts: self.t_s,
            resolution: self.resolution,
            y_p: self.y_p,
            y_r: self.y_r,
            y_f0: self.y_f0,
            eq31: self.y_f0_from_eq31.then_some(CoastData {
                m_r: self.m_r,
                c_eta: self.c_eta,
                f_resist: self.f_resist,
                v_f: self.v_f,
                t_release: self.t_release,
            }),
            y_limit: self.y_limit,
            eps_p: self.eps_p,
            eps_piezo: self.eps_piezo,
            piezo_range: self.piezo_range,
            learning: LearningGains {
                lambda0: self.lambda0,
                grow: self.lambda_grow,
                shrink: self.lambda_shrink,
                lambda_min: self.lambda_min,
                lambda_max: self.lambda_max,
                secant: self.secant,
            },
            pi: PiGains {
                kp: self.kp_piezo,
                ki: self.ki_piezo,
                ts: self.t_s,
                u0: self.u_a_nominal,
                u_min: self.u_a_min,
                u_max: self.u_a_max,
                f_stage: self.f_piezo_stage,
                zeta_stage: self.zeta_piezo_stage,
            },
            u_coil: self.u_coil,
            max_trials: self.max_trials.max(0) as u32,
            t_standstill: self.t_standstill,
            rest_band: self.rest_band,
            t_brake: self.t_brake,
            t_settle: self.t_settle,
            t_piezo_saturation: self.t_piezo_saturation,
            t_stall: self.t_stall,
            t_timeout: self.t_timeout,
            predictive_switch: self.predictive_switch,
            timer_switch: self.timer_switch,
            d_rr_coast0: self.d_rr_coast0,
            t_rr_speed: self.t_rr_speed,
            eps_gross: self.eps_gross,
            trials_gross: self.trials_gross.max(0) as u32,
        }
    }

    fn publish(&mut self) {
        // Taken out and put back (no copy): `publish_from` writes `self`.
        let b = std::mem::take(&mut self.bec);
        self.publish_from(&b);
        self.bec = b;
    }

    /// The outputs of the program in state `b`.
    fn publish_from(&mut self, b: &Bec) {
        let s = b.signals();
        (self.u1, self.u2, self.u3, self.u_a) = (s.u1, s.u2, s.u3, s.u_a);
        self.phase = b.phase().code();
        self.trial = b.trial() as i32;
        self.y_f = b.y_f();
        self.epsilon = b.epsilon();
        self.done = b.phase() == Phase::Done;
        self.lambda = b.lambda();
        self.y_q = b.y_q();
    }
}

impl Model for Controller {
    fn validate(&self) -> Result<(), ModelError> {
        // The declared min/max first: the description and the model
        // accept the same values.
        fmu_export::checks::declared_bounds(self)?;
        let settings = self.settings();
        settings
            .validate()
            .and_then(|_| settings.pi.validate())
            .map_err(|(name, value, why)| ModelError::parameter(name, value, &why))
    }

    fn initialize(&mut self, _cx: &StepContext, t0: f64) -> Result<(), ModelError> {
        self.bec = Bec::new(self.settings(), self.y);
        self.clock = SampleClock::new(t0, self.t_s);
        self.now = t0;
        (self.last_h, self.last_roll_back) = (self.t_s, false);
        self.publish();
        Ok(())
    }

    fn do_step(&mut self, cx: &StepContext, t: f64, h: f64) -> Result<StepOutcome, ModelError> {
        let end = t + h;
        // The provisional sample at t (if any) is committed here by
        // running it again from the same state with the same y: the
        // program is deterministic, so it lands exactly where it did.
        self.now = end;
        (self.last_h, self.last_roll_back) = (h, cx.host_may_roll_back());
        loop {
            if self.step_timer(cx, t, h) {
                break;
            }
            if self.bec.phase().is_terminal() {
                // Done and Failed change nothing but the reading of y,
                // the same for the rest of this step: skip the samples
                // (a long step then costs nothing).
                let rest = self.clock.take_until(end);
                self.sample(cx, rest);
                break;
            }
            match self.clock.take_one_until(end) {
                Some(k) => self.sample(cx, k..k + 1),
                None => break,
            }
        }
        self.publish();
        Ok(StepOutcome::Completed)
    }

    /// `y` was set between steps: if the communication point is a sample
    /// instant not yet taken, the outputs answer that sample run with this
    /// y; else they stay those of the last sample.
    fn calculate_outputs(&mut self) {
        if let Some(b) = self.provisional_sample() {
            self.publish_from(&b);
        }
    }

    /// No continuous states.
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[];

    /// `initialize` builds the controller from its settings and the
    /// position y it sees at t0 (`Bec::new`).
    fn initial_dependencies(_vr: u32) -> Option<InitialDependencies> {
        Some(InitialDependencies::ParametersAnd(&[0]))
    }

    fn model_exchange(&mut self) -> Option<&mut dyn ModelExchange> {
        Some(self)
    }
}

impl Controller {
    /// The braking timer's instant [s], if armed.
    fn timer_at(&self) -> Option<f64> {
        self.bec.timer().map(|after| self.clock.last_time() + after)
    }

    /// The braking timer in the step [t, t + h): fire it if it is due at
    /// the step's start, or, for a host that cannot step to it, if the
    /// step's start is the communication point nearest to it; for a host
    /// that can (it may set this step's start state back), end the step
    /// early at the instant (fmi2Discard, FMI 2.0 section 4.2.3): the host
    /// steps to it and the next step fires it at its start. True: the
    /// step ends here.
    fn step_timer(&mut self, cx: &StepContext, t: f64, h: f64) -> bool {
        let Some(at) = self.timer_at() else {
            return false;
        };
        let tol = self.clock.tolerance();
        let roll_back = cx.host_may_roll_back();
        let action = timer_action(at, t, h, roll_back, tol);
        if action == TimerAction::Fire {
            for note in self.bec.fire_timer() {
                if let Note::Event(m) = note {
                    cx.log_event(|| format!("t = {at} s: {m}"));
                }
            }
            return false;
        }
        if action == TimerAction::EndStep {
            self.now = at;
            cx.end_step_early(
                at,
                format!(
                    "the braking timer fires at t = {at} s (AR -> AL, y_f = {} m)",
                    self.bec.y_f()
                ),
            );
            return true;
        }
        false
    }

    /// The program after the sample due at the communication point, run
    /// from a copy with `y` as set now, or `None` if no sample is due
    /// there. As the step from here would, taken to be of the last step's
    /// size and host: a braking timer due at its start fires before the
    /// sample, one the sample arms fires after it if the step would fire
    /// it at once. The notes are logged when the step commits the sample.
    fn provisional_sample(&self) -> Option<Bec> {
        let tol = self.clock.tolerance();
        let at_sample = self.clock.next_time();
        if (at_sample - self.now).abs() > tol {
            return None;
        }
        let (h, roll_back) = (self.last_h, self.last_roll_back);
        let fires = |b: &Bec, last_sample: f64| {
            b.timer().is_some_and(|after| {
                timer_action(last_sample + after, self.now, h, roll_back, tol) == TimerAction::Fire
            })
        };
        let mut b = self.bec.clone();
        if fires(&b, self.clock.last_time()) {
            b.fire_timer();
        }
        b.sample(self.y);
        if fires(&b, at_sample) {
            b.fire_timer();
        }
        Some(b)
    }

    /// Run the program at the sample instants `due`, with `y` as held now.
    fn sample(&mut self, cx: &StepContext, due: std::ops::Range<u64>) {
        for k in due {
            let terminal = self.bec.phase().is_terminal();
            for note in self.bec.sample(self.y) {
                let tk = self.clock.time(k);
                match note {
                    Note::Event(m) => cx.log_event(|| format!("t = {tk} s: {m}")),
                    Note::Warning(m) => cx.warn(&format!("t = {tk} s: {m}")),
                }
            }
            if terminal {
                // Done and Failed change nothing but the reading of y, which
                // is the same for the rest of this step: skip the samples
                // (a long step then costs nothing).
                break;
            }
        }
    }
}

/// What a step from `t` of size `h` does with a braking timer due at
/// `at`: fire it at the step's start if it is due there (within `tol`),
/// or, for a host that cannot redo the step, if the start is the
/// communication point nearest to it; end the step at it for a host that
/// can; else leave it to a later step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TimerAction {
    Fire,
    EndStep,
    Later,
}

fn timer_action(at: f64, t: f64, h: f64, roll_back: bool, tol: f64) -> TimerAction {
    if at < t + tol || (!roll_back && at < t + 0.5 * h) {
        TimerAction::Fire
    } else if roll_back && at < t + h - tol {
        TimerAction::EndStep
    } else {
        TimerAction::Later
    }
}

/// Model exchange: the samples are time events at exactly t0 + k·T_s
/// (`nextEventTime`), where the program runs with `y` as the host set it.
impl ModelExchange for Controller {
    fn continuous(&mut self) -> &mut dyn OdeModel {
        self
    }

    fn event_update(&mut self, cx: &StepContext, t: f64) -> Result<EventAction, ModelError> {
        if self
            .timer_at()
            .is_some_and(|at| at <= t + self.clock.tolerance())
        {
            self.bec.fire_timer();
        }
        let due = self.clock.take_at(t);
        self.sample(cx, due);
        self.publish();
        Ok(EventAction::Continue)
    }

    /// The next sample, or the braking timer if it comes first (it
    /// always does when armed: it is set to fire before the next sample).
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        let sample = self.clock.next_time();
        Some(self.timer_at().map_or(sample, |at| at.min(sample)))
    }
}

/// A sampled program: no continuous states, no state events.
impl OdeModel for Controller {
    fn n_states(&self) -> usize {
        0
    }

    fn states(&self, _x: &mut [f64]) {}

    fn set_states(&mut self, _x: &[f64]) {}

    fn derivatives(&self, _t: f64, _x: &[f64], _dx: &mut [f64]) {}

    fn integrator(&mut self) -> &mut Integrator {
        &mut self.integrator
    }
}
