//! The BEC program: one call of [`Bec::sample`] per sample instant, with the
//! transducer reading of that instant (paper, Figs. 3 and 4).
//!
//! ```text
//!  Reference --rest--> AR --y >= y_f,k--> AL --rest--> S --measure ε_k-->
//!     |                 ^                               |  |ε_k| <= ε_p and within the piezo range
//!     | (start beyond   |                               |      -> Piezo --|ε| <= ε_piezo for t_settle--> Done
//!     |  y_f: home)     |                               |  else: learn y_f,k+1 (eq. 32)
//!     +--> RR --stop predicted at y_r--> S --rest--> (next trial) -> RR
//!  Piezo --saturated with |ε| > ε_piezo for a while--> learn, RR (another pneumatic trial)
//!  any phase: overshoot past y_limit, stall, timeout, trials > max -> Failed
//!  learning: y_f clamped at y_r + one count twice in a row -> Failed (infeasible)
//! ```
//!
//! The first trial starts from the movement origin (where the slide rests
//! at power-up), the next ones from y_r (paper, section 2: the dynamics from
//! the blind end differ, y_r gives almost the same kinetic energy at y_f).

use serde::{Deserialize, Serialize};

use super::braking_start;
use super::learning::{Learning, LearningGains, Rule};
use super::piezo_pi::{PiGains, PiezoPi};
use super::quantiser;
use super::recent_counts::RecentCounts;
use super::retract::{Braking, Retract, ACCEL_SPAN, SPEED_SPAN};
use super::signals::{table1, Phase, Signals};
use super::standstill::{Direction, Progress, Standstill};

/// Slowest switch from which the plant's slope is estimated [m/s] (A): a
/// slide barely under way at y_f coasts a few counts.
const MIN_SWITCH_SPEED: f64 = 0.1;

/// Steepest plant slope believed for the first step (A): the secant's
/// upper bound (a slope of 5 is noise, not a slide).
const MAX_PHYSICS_SLOPE: f64 = 5.0;

/// The data of eq. 31 for a first guess of y_f.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoastData {
    pub m_r: f64,
    pub c_eta: f64,
    pub f_resist: f64,
    pub v_f: f64,
    /// Release time of the directional valve [s]: from the AL command until
    /// its spool has closed the supply edge, the slide still drives on at
    /// about v_f (see [`braking_start::braking_start`]).
    pub t_release: f64,
}

/// Everything the program is configured with (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Sample period [s].
    pub ts: f64,
    /// Transducer resolution [m].
    pub resolution: f64,
    /// Target y_p [m].
    pub y_p: f64,
    /// Retract (reference) position y_r [m].
    pub y_r: f64,
    /// Initial braking start y_f,0 [m] (used when `eq31` is None).
    pub y_f0: f64,
    /// Compute y_f,0 from eq. 31 with these data instead.
    pub eq31: Option<CoastData>,
    /// Position the load must never pass (just short of the stroke end) [m].
    pub y_limit: f64,
    /// Pneumatic error band ε_p [m].
    pub eps_p: f64,
    /// Final error band ε_piezo [m].
    pub eps_piezo: f64,
    /// Largest error the piezo can correct from its nominal input [m].
    pub piezo_range: f64,
    pub learning: LearningGains,
    pub pi: PiGains,
    /// Coil voltage of the valve solenoids [V].
    pub u_coil: f64,
    /// Most trials (AR runs) before giving up.
    pub max_trials: u32,
    /// Rest = the count stays within `rest_band` for this long [s].
    pub t_standstill: f64,
    /// Spread of the count still taken as rest [m] (default one count: the
    /// flicker of a position resting on a count edge; see [`Standstill`]).
    pub rest_band: f64,
    /// Shortest stay in S (brake engaging) [s].
    pub t_brake: f64,
    /// |ε| <= ε_piezo must hold this long for Done [s].
    pub t_settle: f64,
    /// Piezo saturated with |ε| > ε_piezo this long: back to pneumatics [s].
    pub t_piezo_saturation: f64,
    /// AR/RR without a new extreme of the position this long: stall [s].
    pub t_stall: f64,
    /// No phase lasts longer [s].
    pub t_timeout: f64,
    /// Switch AR -> AL at the sample nearest the crossing of y_f (see
    /// [`Bec::crosses_y_f`]) instead of the first sample past it.
    pub predictive_switch: bool,
    /// Time the AR -> AL switch with a timer at the predicted crossing of
    /// y_f (see [`Bec::timer`]) instead of at a sample.
    pub timer_switch: bool,
    /// Fixed offset d_r of the retract's stopping distance [m] (see
    /// [`super::retract`]).
    pub d_rr_coast0: f64,
    /// First guess of the retract's dead time t_d [s]: the slide goes on
    /// with its speed and acceleration this long past the RR braking
    /// command (learned from every retract after).
    pub t_rr_speed: f64,
    /// Gross error a pneumatic trial must land within to go to the piezo
    /// while trials up to `trials_gross` remain [m] (the paper's 0.2 mm);
    /// after them the piezo's range suffices.
    pub eps_gross: f64,
    /// The last trial that must land within `eps_gross`.
    pub trials_gross: u32,
}

impl Settings {
    /// The paper's experiment (section 4; `parameters.md`): the only place
    /// these numbers are written, the FMU's start values are read from here.
    pub const PAPER: Self = Self {
        ts: PiGains::DEFAULT.ts,
        resolution: 0.025e-3,
        y_p: 0.25,
        y_r: 0.2,
        y_f0: 0.22,
        eq31: None,
        y_limit: 0.49,
        eps_p: 1e-3,
        eps_piezo: 0.025e-3,
        piezo_range: 0.35e-3,
        learning: LearningGains::DEFAULT,
        pi: PiGains::DEFAULT,
        u_coil: 24.0,
        max_trials: 10,
        t_standstill: 0.03,
        rest_band: 0.025e-3,
        t_brake: 0.05,
        t_settle: 0.1,
        t_piezo_saturation: 0.1,
        t_stall: 0.5,
        t_timeout: 5.0,
        predictive_switch: true,
        timer_switch: true,
        d_rr_coast0: Retract::D0,
        t_rr_speed: Retract::T0,
        eps_gross: 0.2e-3,
        trials_gross: 4,
    };
}

impl Default for Settings {
    fn default() -> Self {
        Self::PAPER
    }
}

/// A parameter refused by [`Settings::validate`]: (name, value, why), the
/// name being the FMU variable's.
pub type Refusal = (&'static str, f64, String);

impl Settings {
    /// The braking start of the first trial.
    pub fn y_f_start(&self) -> f64 {
        match self.eq31 {
            None => self.y_f0,
            Some(c) => braking_start::braking_start(
                self.y_p,
                c.m_r,
                c.c_eta,
                c.f_resist,
                c.v_f,
                c.t_release,
            ),
        }
    }

    /// The rest band in whole counts.
    pub fn rest_band_counts(&self) -> i64 {
        (self.rest_band / self.resolution).round() as i64
    }

    /// Samples in a duration (at least one).
    pub fn samples(&self, t: f64) -> u64 {
        ((t / self.ts).round() as u64).max(1)
    }

    // `!(a < b)` on purpose: it refuses NaN too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), Refusal> {
        let positive = |name: &'static str, v: f64| -> Result<(), Refusal> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((name, v, "must be > 0".into()))
            }
        };
        positive("T_s", self.ts)?;
        positive("resolution", self.resolution)?;
        positive("eps_p", self.eps_p)?;
        positive("eps_piezo", self.eps_piezo)?;
        positive("piezo_range", self.piezo_range)?;
        positive("u_coil", self.u_coil)?;
        for (name, t) in [
            ("t_standstill", self.t_standstill),
            ("t_brake", self.t_brake),
            ("t_settle", self.t_settle),
            ("t_piezo_saturation", self.t_piezo_saturation),
            ("t_stall", self.t_stall),
            ("t_timeout", self.t_timeout),
        ] {
            positive(name, t)?;
            if t / self.ts > 1e9 {
                return Err((
                    name,
                    t,
                    format!("is more than 1e9 samples of T_s = {}", self.ts),
                ));
            }
        }
        if !(self.d_rr_coast0.is_finite() && self.d_rr_coast0.abs() <= 0.2) {
            return Err((
                "d_rr_coast0",
                self.d_rr_coast0,
                "must lie in [-0.2, 0.2] m".into(),
            ));
        }
        if !(self.t_rr_speed.is_finite() && (0.0..=0.5).contains(&self.t_rr_speed)) {
            return Err((
                "t_rr_speed",
                self.t_rr_speed,
                "must lie in [0, 0.5] s (0 and d_rr_coast0 = 0: brake the retract at y_r)".into(),
            ));
        }
        if self.samples(self.t_standstill) < 2 {
            return Err((
                "t_standstill",
                self.t_standstill,
                format!("must span at least 2 samples of T_s = {}", self.ts),
            ));
        }
        if !(self.rest_band >= 0.0 && self.rest_band / self.resolution < 1e6) {
            return Err((
                "rest_band",
                self.rest_band,
                "must be >= 0 (0: the count must not change at all)".into(),
            ));
        }
        if !(self.eps_gross.is_finite() && self.eps_gross > 0.0 && self.eps_gross <= self.eps_p) {
            return Err((
                "eps_gross",
                self.eps_gross,
                format!("must lie in (0, eps_p = {}] m", self.eps_p),
            ));
        }
        if self.eps_piezo >= self.eps_p {
            return Err((
                "eps_piezo",
                self.eps_piezo,
                format!("must be below eps_p = {}", self.eps_p),
            ));
        }
        if !(self.y_r < self.y_p) {
            return Err((
                "y_r",
                self.y_r,
                format!(
                    "the retract position must lie before the target y_p = {}",
                    self.y_p
                ),
            ));
        }
        if !(self.y_p < self.y_limit) {
            return Err((
                "y_limit",
                self.y_limit,
                format!("must lie beyond the target y_p = {}", self.y_p),
            ));
        }
        if let Some(c) = self.eq31 {
            positive("m_r", c.m_r)?;
            if !(c.v_f.is_finite() && c.v_f > 0.0) {
                return Err(("v_f", c.v_f, "must be > 0".into()));
            }
            if !(c.t_release.is_finite() && c.t_release >= 0.0) {
                return Err(("t_release", c.t_release, "must be >= 0".into()));
            }
            if !(c.c_eta >= 0.0 && c.f_resist >= 0.0 && c.c_eta + c.f_resist > 0.0) {
                return Err((
                    "c_eta",
                    c.c_eta,
                    format!(
                        "c_eta and F_resist (= {}) must be >= 0 and not both 0",
                        c.f_resist
                    ),
                ));
            }
        }
        let y_f = self.y_f_start();
        if !(self.y_r < y_f && y_f < self.y_p) {
            let (name, v) = match self.eq31 {
                Some(c) => ("v_f", c.v_f),
                None => ("y_f0", self.y_f0),
            };
            return Err((
                name,
                v,
                format!(
                    "the braking start y_f,0 = {y_f} must lie between y_r = {} and y_p = {}",
                    self.y_r, self.y_p
                ),
            ));
        }
        let l = &self.learning;
        for (name, v) in [
            ("lambda0", l.lambda0),
            ("lambda_min", l.lambda_min),
            ("lambda_max", l.lambda_max),
            ("lambda_grow", l.grow),
            ("lambda_shrink", l.shrink),
        ] {
            positive(name, v)?;
        }
        if !(l.lambda_min <= l.lambda0 && l.lambda0 <= l.lambda_max) {
            return Err((
                "lambda0",
                l.lambda0,
                format!(
                    "must lie in [lambda_min, lambda_max] = [{}, {}]",
                    l.lambda_min, l.lambda_max
                ),
            ));
        }
        if l.grow < 1.0 {
            return Err((
                "lambda_grow",
                l.grow,
                "λ must grow while the sign of ε stays: needs >= 1".into(),
            ));
        }
        if l.shrink > 1.0 {
            return Err((
                "lambda_shrink",
                l.shrink,
                "λ must shrink when the sign of ε alternates: needs <= 1".into(),
            ));
        }
        let p = &self.pi;
        if !(p.kp.is_finite() && p.kp >= 0.0) {
            return Err(("kp_piezo", p.kp, "must be >= 0".into()));
        }
        positive("ki_piezo", p.ki)?;
        if !(p.u_min < p.u_max) {
            return Err((
                "u_a_max",
                p.u_max,
                format!("must exceed u_a_min = {}", p.u_min),
            ));
        }
        if !(p.u_min <= p.u0 && p.u0 <= p.u_max) {
            return Err((
                "u_a_nominal",
                p.u0,
                format!(
                    "must lie in [u_a_min, u_a_max] = [{}, {}]",
                    p.u_min, p.u_max
                ),
            ));
        }
        if self.max_trials < 1 {
            return Err(("max_trials", self.max_trials as f64, "must be >= 1".into()));
        }
        Ok(())
    }
}

/// A line for the log.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    /// A phase change or a decision (debug category logEvents).
    Event(String),
    /// Why the program gave up (always delivered).
    Warning(String),
}

/// What the S phase leads to once the slide is at rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
enum AfterStop {
    /// End of a trial: measure ε_k and decide.
    #[default]
    Measure,
    /// Back at y_r: start the next trial.
    NextTrial,
}

/// The program state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Bec {
    settings: Settings,
    phase: Phase,
    /// Trials (AR runs) started so far.
    trial: u32,
    /// Braking start of the current / next trial [m].
    y_f: f64,
    /// Gross error of the last trial ε_k = y_p - y_k [m].
    epsilon: f64,
    /// PI output, used in Piezo and held in Done [V].
    u_a: f64,
    /// Last transducer count.
    count: i64,
    /// The count of the sample before (speed estimate for the switch).
    prev_count: i64,
    /// The counts of the last samples, newest last (speed estimates).
    history: RecentCounts,
    /// The retract's braking point, learned (see [`super::retract`]).
    retract: Retract,
    /// The last update clamped y_f to its lower bound, y_r + one count.
    clamped_low: bool,
    /// The braking timer: fires this long after the last sample [s].
    timer: Option<f64>,
    /// For a timer set in RR: where the slide will be when it fires, and
    /// its speed and acceleration.
    retract_timer: Option<Braking>,
    /// How far the current trial started past y_r [m] (0 for a trial not
    /// begun by a retract): its braking point is y_f + shift.
    ///
    /// Why: the stop depends on the run from rest to the braking point,
    /// far more than on where that run lies (the kinetic energy at y_f is
    /// made by the run; paper, section 2). A start δ off y_r with the same
    /// y_f changes the run by -δ and the stop by -δ·dc/dL (c the coast, L
    /// the run; measured 1.5-2.5 with friction off); the same run moved
    /// by δ stops δ off. The learning law then sees the plant, not the
    /// retract's scatter: it learns from ε_k + shift, the error the same
    /// run from y_r would have had (the stop moved with the run).
    shift: f64,
    /// The forward speed and acceleration the counts gave at the last
    /// AR -> AL switch [m/s, m/s²]: the plant's slope for the first update.
    at_switch: Option<(f64, f64)>,
    /// The plant's slope g = dy_s/dy_f estimated from the first trial.
    slope: Option<f64>,
    /// The learned y_f and the error it was learned from (ε + shift) of
    /// the last update [m, m].
    last_update: Option<(f64, f64)>,
    learning: Learning,
    pi: PiezoPi,
    /// Samples taken in the current phase.
    in_phase: u64,
    rest: Standstill,
    progress: Progress,
    settle: u64,
    saturated: u64,
    after_stop: AfterStop,
    failure: Option<String>,
}

impl Bec {
    /// The program at power-up, in Reference; `settings` must be valid.
    pub fn new(settings: Settings, y: f64) -> Self {
        let mut b = Self {
            y_f: settings.y_f_start(),
            u_a: settings.pi.u0,
            learning: Learning::new(&settings.learning),
            count: quantiser::count(y, settings.resolution),
            prev_count: quantiser::count(y, settings.resolution),
            retract: Retract::new(settings.d_rr_coast0, settings.t_rr_speed),
            settings,
            ..Self::default()
        };
        b.phase = Phase::Reference;
        b
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    pub fn phase(&self) -> Phase {
        self.phase
    }
    pub fn trial(&self) -> u32 {
        self.trial
    }
    /// The braking point of the current (or next) trial [m]: the learned
    /// y_f moved by the trial's start offset from y_r (see [`Self::shift`]).
    pub fn y_f(&self) -> f64 {
        self.y_f + self.shift * self.shift_factor()
    }

    /// How much of a trial's start offset δ its braking point moves by.
    ///
    /// The stop from a start y_r + δ braking at y_f + β is, to first
    /// order, y_s(y_f) + β + c'·(β - δ) (c' = dc/dL, the coast's growth
    /// with the run, = g - 1 for the plant's slope g). β = δ keeps the run
    /// and moves the stop by δ; β = δ·(g - 1)/g keeps the stop. With g
    /// estimated (the first update's), that is the factor, and the
    /// learning sees ε as it is; without, the run is kept and the learning
    /// sees ε + δ, the error the same run from y_r would have had.
    fn shift_factor(&self) -> f64 {
        self.slope.map_or(1.0, |g| (g - 1.0) / g)
    }

    /// The error the learning sees for the trial's error ε (see
    /// [`Self::shift_factor`]).
    fn learned_error(&self) -> f64 {
        match self.slope {
            Some(_) => self.epsilon,
            None => self.epsilon + self.shift,
        }
    }
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    pub fn lambda(&self) -> f64 {
        self.learning.lambda
    }
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
    /// The quantised position of the last sample [m].
    pub fn y_q(&self) -> f64 {
        quantiser::position(self.count, self.settings.resolution)
    }

    /// The commands of the current phase (Table 1).
    pub fn signals(&self) -> Signals {
        let u_a = match self.phase {
            Phase::Piezo | Phase::Done => self.u_a,
            _ => self.settings.pi.u0,
        };
        table1(self.phase, self.settings.u_coil, u_a)
    }

    /// One sample instant with the transducer input `y` [m].
    pub fn sample(&mut self, y: f64) -> Vec<Note> {
        let mut notes = Vec::new();
        self.prev_count = self.count;
        self.count = quantiser::count(y, self.settings.resolution);
        self.history.push(self.count);
        if self.phase.is_terminal() {
            return notes;
        }
        // A timer the host did not fire before this sample is late: it
        // fires now, before the sample is looked at.
        if self.timer.is_some() {
            notes.extend(self.fire_timer());
        }
        self.in_phase += 1;
        let s = &self.settings;
        let y_q = self.y_q();
        if y_q > s.y_limit {
            let why = format!("overshoot: the load reached y = {y_q} m, past y_limit = {} m (stroke end), in phase {:?}", s.y_limit, self.phase);
            self.fail(&mut notes, why);
            return notes;
        }
        if self.in_phase > s.samples(s.t_timeout) {
            let why = format!(
                "timeout: phase {:?} lasted longer than t_timeout = {} s (trial {}, y = {y_q} m)",
                self.phase, s.t_timeout, self.trial
            );
            self.fail(&mut notes, why);
            return notes;
        }
        let (n_rest, n_stall, band) = (
            s.samples(s.t_standstill),
            s.samples(s.t_stall),
            s.rest_band_counts(),
        );
        match self.phase {
            Phase::Reference => {
                if self.rest.push(self.count, n_rest, band) {
                    if y_q >= self.y_f {
                        notes.push(Note::Event(format!(
                            "start position y = {y_q} m is not before y_f = {} m: retracting to y_r first",
                            self.y_f
                        )));
                        self.enter(Phase::Rr, &mut notes);
                    } else {
                        self.start_trial(&mut notes);
                    }
                }
            }
            Phase::Ar => {
                let timed = s.timer_switch.then(|| self.crossing_in());
                if self.crosses_y_f() {
                    self.enter(Phase::Al, &mut notes);
                } else if let Some(Some(after)) = timed {
                    self.timer = Some(after);
                } else if self.progress.push(self.count, Direction::Forward) >= n_stall {
                    let why = format!(
                        "stall in AR: no advance for t_stall = {} s at y = {y_q} m, y_f = {} m never reached (trial {})",
                        s.t_stall, self.y_f, self.trial
                    );
                    self.fail(&mut notes, why);
                }
            }
            Phase::Al => {
                if self.rest.push(self.count, n_rest, band) {
                    self.after_stop = AfterStop::Measure;
                    self.enter(Phase::S, &mut notes);
                }
            }
            Phase::S => {
                let at_rest = self.rest.push(self.count, n_rest, band);
                if at_rest && self.in_phase >= s.samples(s.t_brake) {
                    match self.after_stop {
                        AfterStop::Measure => self.measure(&mut notes),
                        AfterStop::NextTrial => {
                            if let Some(t) = self.retract.stopped_at(y_q) {
                                notes.push(Note::Event(format!(
                                    "retract stopped at y = {y_q} m ({} m from y_r): t_d -> {t} s",
                                    y_q - s.y_r
                                )));
                            }
                            self.shift = y_q - s.y_r;
                            self.start_trial(&mut notes)
                        }
                    }
                }
            }
            Phase::Rr => {
                let here = Braking {
                    y: y_q,
                    v: self.speed_back(),
                    a: self.accel_back(),
                };
                let step = (self.prev_count - self.count) as f64 * s.resolution;
                let timed = s
                    .timer_switch
                    .then(|| self.retract.crossing_in(&here, step, s.y_r, s.ts));
                let due = match timed {
                    Some(_) => self.retract.brake_now(here, s.y_r, 0.0),
                    None => self.retract.brake_now(here, s.y_r, s.ts),
                };
                if due {
                    self.after_stop = AfterStop::NextTrial;
                    self.enter(Phase::S, &mut notes);
                } else if let Some(Some(after)) = timed {
                    self.timer = Some(after);
                    self.retract_timer = Some(Braking {
                        y: y_q - step * after / s.ts,
                        ..here
                    });
                } else if self.progress.push(self.count, Direction::Backward) >= n_stall {
                    let why = format!("stall in RR: no retraction for t_stall = {} s at y = {y_q} m, y_r = {} m never reached", s.t_stall, s.y_r);
                    self.fail(&mut notes, why);
                }
            }
            Phase::Piezo => self.piezo_sample(&mut notes),
            Phase::Done | Phase::Failed => unreachable!("terminal phases return early"),
        }
        notes
    }

    /// Is this the sample to start AL at?
    ///
    /// Fig. 4 switches when y >= y_f. Sampled, that is the first sample past
    /// y_f: the switch lands anywhere in [y_f, y_f + v·T_s) (0.8 mm at
    /// 0.8 m/s and 1 ms, as much as ε_p and more than the piezo's range), a
    /// trial-to-trial scatter the learning cannot remove. With
    /// `predictive_switch` the BEC switches at the sample *nearest* the
    /// crossing: now, if the position predicted half a sample ahead from the
    /// last count difference is past y_f. The scatter halves to ±v·T_s/2
    /// and is centred on y_f. A slide at rest predicts nothing, so this
    /// never switches earlier than half a sample of travel.
    fn crosses_y_f(&self) -> bool {
        let (y_q, y_f) = (self.y_q(), self.y_f());
        if self.settings.timer_switch || !self.settings.predictive_switch {
            return y_q >= y_f;
        }
        let step = (self.count - self.prev_count).max(0) as f64 * self.settings.resolution;
        y_q + 0.5 * step >= y_f
    }

    /// The braking timer: the AR -> AL switch is due this long [s] after
    /// the last sample (less than a sample period), None if not armed.
    ///
    /// With `timer_switch` the PIC24's timer does what the sampled test
    /// cannot: at each AR sample the crossing of y_f is predicted from the
    /// last count difference (the speed over the last period; the
    /// acceleration over one period moves the prediction by less than a
    /// count), and if it falls before the next sample the timer is set to
    /// it. The stop no longer scatters by v·T_s: what is left is the
    /// count's quantisation of the position (±res/2) and of the speed
    /// (±1 count in v·T_s), about ±0.03 mm at 0.55 m/s and 1 ms.
    ///
    /// Who fires it: the FMU at that instant if its host can step to it
    /// (fmi2Discard at the instant, for a host that rolls back), else at
    /// the communication point nearest to it; the reference at the instant.
    pub fn timer(&self) -> Option<f64> {
        self.timer
    }

    /// The braking timer fires: AR -> AL now (nothing if none is armed).
    pub fn fire_timer(&mut self) -> Vec<Note> {
        let mut notes = Vec::new();
        if let Some(after) = self.timer.take() {
            let braked = self.retract_timer.take();
            match (self.phase, braked) {
                (Phase::Ar, _) => {
                    notes.push(Note::Event(format!(
                        "braking timer: {after} s after the sample at y = {} m",
                        self.y_q()
                    )));
                    self.enter(Phase::Al, &mut notes);
                }
                (Phase::Rr, Some(b)) => {
                    notes.push(Note::Event(format!(
                        "retract braking timer: {after} s after the sample, at y = {} m",
                        b.y
                    )));
                    self.retract.brake_at(b);
                    self.after_stop = AfterStop::NextTrial;
                    self.enter(Phase::S, &mut notes);
                }
                _ => {}
            }
        }
        notes
    }

    /// When y_f will be crossed, if before the next sample: the time after
    /// this sample [s], from the last count difference.
    fn crossing_in(&self) -> Option<f64> {
        let step = (self.count - self.prev_count) as f64 * self.settings.resolution;
        if step <= 0.0 {
            return None;
        }
        let after = self.settings.ts * (self.y_f() - self.y_q()) / step;
        (after < self.settings.ts).then_some(after.max(0.0))
    }

    /// The backward speed [m/s] (> 0 retracting) from the counts of the
    /// last samples: their mean over up to [`SPEED_SPAN`] sample periods.
    fn speed_back(&self) -> f64 {
        let n = self.history.len();
        if n < 2 {
            return 0.0;
        }
        let first = n.saturating_sub(SPEED_SPAN + 1);
        let span = (n - 1 - first) as f64 * self.settings.ts;
        (self.history[first] - self.history[n - 1]) as f64 * self.settings.resolution / span
    }

    /// The backward acceleration [m/s²] (> 0 speeding up while retracting)
    /// from the second difference of the counts [`ACCEL_SPAN`] periods
    /// apart; 0 until that many samples of backward motion are in (a
    /// window that holds the start from rest would read the start's speed
    /// step as an acceleration still going on).
    fn accel_back(&self) -> f64 {
        self.accel(-1)
    }

    /// The acceleration along `direction` (+1 forward, -1 backward) [m/s²],
    /// as [`Self::accel_back`] says.
    fn accel(&self, direction: i64) -> f64 {
        let n = self.history.len();
        if n < ACCEL_SPAN + 1 {
            return 0.0;
        }
        let window = &self.history[n - 1 - ACCEL_SPAN..];
        if window.windows(2).any(|w| (w[1] - w[0]) * direction <= 0) {
            return 0.0;
        }
        let half = ACCEL_SPAN / 2;
        let (old, mid, new) = (
            self.history[n - 1 - ACCEL_SPAN],
            self.history[n - 1 - half],
            self.history[n - 1],
        );
        let h = half as f64 * self.settings.ts;
        (direction * (new - 2 * mid + old)) as f64 * self.settings.resolution / (h * h)
    }

    /// The plant's slope dy_s/dy_f for the first update, from the coast
    /// `coast` [m] of the trial and the speed and acceleration at its
    /// switch (see [`super::learning`]); None when the slide was not
    /// under way.
    fn physics_slope(&self, coast: f64) -> Option<f64> {
        let (v, a) = self.at_switch?;
        (v > MIN_SWITCH_SPEED && coast > 0.0)
            .then(|| (1.0 + coast * a.max(0.0) / (v * v)).clamp(1.0, MAX_PHYSICS_SLOPE))
    }

    /// Comparisons of errors with bands tolerate float fuzz (errors are
    /// whole counts off y_p).
    fn within(&self, e: f64, band: f64) -> bool {
        e.abs() <= band + 1e-6 * self.settings.resolution
    }

    fn enter(&mut self, phase: Phase, notes: &mut Vec<Note>) {
        if self.phase == Phase::Ar && phase == Phase::Al {
            self.at_switch = Some((-self.speed_back(), self.accel(1)));
        }
        self.timer = None;
        self.retract_timer = None;
        let y_q = self.y_q();
        notes.push(Note::Event(format!(
            "{:?} -> {phase:?} at y = {y_q} m (trial {}, y_f = {} m)",
            self.phase,
            self.trial,
            self.y_f()
        )));
        self.phase = phase;
        self.in_phase = 0;
        self.rest.reset();
        self.progress.reset();
        self.settle = 0;
        self.saturated = 0;
        if phase == Phase::Rr {
            self.retract.begin();
        }
        if phase == Phase::Piezo {
            self.pi = PiezoPi::default();
            self.u_a = self.settings.pi.u0;
        }
    }

    fn fail(&mut self, notes: &mut Vec<Note>, why: String) {
        notes.push(Note::Warning(format!("positioning failed: {why}")));
        self.failure = Some(why);
        self.phase = Phase::Failed;
        self.u_a = self.settings.pi.u0;
    }

    fn start_trial(&mut self, notes: &mut Vec<Note>) {
        self.trial += 1;
        self.enter(Phase::Ar, notes);
    }

    /// End of a trial, at rest with the brake clamped (Fig. 4).
    fn measure(&mut self, notes: &mut Vec<Note>) {
        let s = &self.settings;
        let (y_q, eps) = (self.y_q(), s.y_p - self.y_q());
        self.epsilon = eps;
        notes.push(Note::Event(format!(
            "trial {}: at rest at y = {y_q} m, ε = {eps} m",
            self.trial
        )));
        if self.within(eps, s.eps_p) {
            // While trials remain, a trial must land within ε_gross (the
            // paper's 0.2 mm) too: with the stops repeating to ±0.1 mm the
            // next one usually does, for one trial more.
            let band = if self.trial <= s.trials_gross {
                s.piezo_range.min(s.eps_gross)
            } else {
                s.piezo_range
            };
            if self.within(eps, band) {
                self.enter(Phase::Piezo, notes);
                return;
            }
            if self.within(eps, s.piezo_range) {
                notes.push(Note::Event(format!(
                    "|ε| within the piezo's range but beyond eps_gross = {} m in trial {} <= trials_gross = {}: another trial",
                    s.eps_gross, self.trial, s.trials_gross
                )));
                self.learn_and_retract(notes);
                return;
            }
            notes.push(Note::Event(format!(
                "|ε| <= eps_p = {} m but beyond the piezo's range piezo_range = {} m: another trial",
                s.eps_p, s.piezo_range
            )));
        }
        self.learn_and_retract(notes);
    }

    /// Learn y_f,k+1 from ε_k and retract for the next trial, unless the
    /// trials are used up.
    fn learn_and_retract(&mut self, notes: &mut Vec<Note>) {
        let s = &self.settings;
        if self.trial >= s.max_trials {
            let why = format!(
                "no convergence: |ε| = {} m after max_trials = {} trials (y_f = {} m)",
                self.epsilon.abs(),
                s.max_trials,
                self.y_f
            );
            self.fail(notes, why);
            return;
        }
        let coast = s.y_p - self.epsilon - self.y_f();
        let slope = self.physics_slope(coast);
        let learned = self.learned_error();
        let s = &self.settings;
        let (raw, rule) =
            self.learning
                .update_with_slope(&s.learning, self.y_f, learned, s.resolution, slope);
        if self.slope.is_none() {
            self.slope = slope;
        }
        // The braking start stays between y_r (an AR must happen) and y_p
        // (the AL coast always goes forward, braking past y_p cannot help).
        let (lo, hi) = (s.y_r + s.resolution, s.y_p);
        let next = raw.clamp(lo, hi);
        // Braking one count after y_r already, the slide still overshot
        // and the law asks for an earlier start: no braking start between
        // y_r and y_p can work. (The upper bound needs no such test: braking
        // at y_p, the slide cannot stop short of it; a slide that does not
        // get there stalls in AR.)
        let low = raw < lo;
        if low && self.clamped_low {
            let why = self.infeasible();
            self.fail(notes, why);
            return;
        }
        // Braking one count after y_r the slide stopped short, braking at
        // the last y_f it overshot: the stop moves between them by more
        // than a slide's slope (the valve barely opens in so short a run),
        // and no braking start lands repeatably within ε_p.
        if let (true, Some((y_f_prev, eps_prev))) = (self.clamped_low, self.last_update) {
            let slope = (learned - eps_prev) / (y_f_prev - self.y_f);
            if learned > 0.0 && eps_prev < 0.0 && slope > MAX_PHYSICS_SLOPE {
                let why = self.too_steep(y_f_prev, eps_prev, slope);
                self.fail(notes, why);
                return;
            }
        }
        self.last_update = Some((self.y_f, learned));
        self.clamped_low = low;
        let how = match rule {
            Rule::Lambda => format!("λ = {}", self.learning.lambda),
            Rule::Secant { slope } => format!("secant, slope {slope}"),
            Rule::Physics { slope } => {
                format!("λ = 1/{slope}: the plant's slope from the first coast")
            }
        };
        let clamp_note = if next != raw {
            format!(", clamped from {raw} m to [{lo}, {hi}]")
        } else {
            String::new()
        };
        notes.push(Note::Event(format!(
            "learning (eq. 32): y_f {} m -> {next} m ({how}{clamp_note})",
            self.y_f
        )));
        self.y_f = next;
        self.shift = 0.0;
        self.enter(Phase::Rr, notes);
    }

    /// Why no braking start can work, after a trial at the lower clamp
    /// that still overshot.
    fn infeasible(&self) -> String {
        let s = &self.settings;
        let mm = |m: f64| format!("{:.3} mm", m * 1e3);
        format!(
            "infeasible: braking at y_f = {} (one count after y_r) the slide still stopped {} past y_p: \
             the coast after AL is longer than y_p - y_r = {}; move y_r back (away from y_p), \
             lower the supply pressure or the load mass",
            mm(self.y_f),
            mm(-self.epsilon),
            mm(s.y_p - s.y_r)
        )
    }

    /// Why no braking start can work, after a trial at the lower clamp
    /// that stopped short of y_p and one at `y_f_prev` that went `-eps_prev`
    /// past it: the stop moves `slope` m per m of braking start.
    fn too_steep(&self, y_f_prev: f64, eps_prev: f64, slope: f64) -> String {
        let s = &self.settings;
        let mm = |m: f64| format!("{:.3} mm", m * 1e3);
        format!(
            "infeasible: braking at y_f = {} (one count after y_r) the slide stopped {} short of y_p, \
             braking at {} it went {} past: the stop moves {slope:.1} mm per mm of braking start (more than \
             {MAX_PHYSICS_SLOPE}), no braking start lands repeatably within eps_p; \
             y_p - y_r = {} is too short a run: move y_r back (away from y_p)",
            mm(self.y_f),
            mm(self.epsilon),
            mm(y_f_prev),
            mm(-eps_prev),
            mm(s.y_p - s.y_r)
        )
    }

    /// The band the *measured* error must be in for Done, so that the
    /// true error is within ε_piezo: a reading of n counts says the true
    /// error is within (n ± 1/2) counts, so the measured error may be at
    /// most ε_piezo - res/2 (0 counts for ε_piezo = one count). Accepting
    /// |ε| <= ε_piezo measured would let the true error reach 1.5 counts.
    fn verified_band(&self) -> f64 {
        let s = &self.settings;
        (s.eps_piezo - 0.5 * s.resolution).max(0.0)
    }

    /// The count the piezo loop holds: the one nearest the target. A
    /// target between two counts (any y_p not a multiple of the
    /// resolution) cannot be read as zero error; a loop driving the
    /// measured error itself to zero hunts between the two counts beside
    /// it and never settles, although the nearer one is within the band.
    fn piezo_setpoint(&self) -> f64 {
        let s = &self.settings;
        quantiser::position(quantiser::count(s.y_p, s.resolution), s.resolution)
    }

    fn piezo_sample(&mut self, notes: &mut Vec<Note>) {
        let s = &self.settings;
        let e = s.y_p - self.y_q();
        let u = self.pi.step(&s.pi, self.piezo_setpoint() - self.y_q());
        self.u_a = u;
        let inside = self.within(e, self.verified_band());
        self.settle = if inside { self.settle + 1 } else { 0 };
        let stuck = !inside && self.pi.saturated();
        self.saturated = if stuck { self.saturated + 1 } else { 0 };
        if self.settle >= s.samples(s.t_settle) {
            notes.push(Note::Event(format!(
                "positioned: |ε| = {} m (measured) <= eps_piezo - resolution/2 = {} m held {} s, u_a = {u} V",
                e.abs(),
                self.verified_band(),
                s.t_settle
            )));
            self.enter(Phase::Done, notes);
        } else if self.saturated >= s.samples(s.t_piezo_saturation) {
            notes.push(Note::Event(format!("piezo saturated at u_a = {u} V with ε = {e} m: beyond its range, back to a pneumatic trial")));
            self.learn_and_retract(notes);
        }
    }
}
