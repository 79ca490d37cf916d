//! A scripted plant for the controller tests: not physics, a kinematic
//! stand-in that reacts to the Table 1 signals the way the real slide does,
//! with a stopping behaviour the test chooses.
//!
//! - brake clamped (u3 = 0): the slide stops at once;
//! - AR (u1, u3): accelerates at `a_ar` up to `v_ar`;
//! - AL (u3 only): decelerates uniformly to rest at `stop(y_f, trial, y)`
//!   (for a run begun within 10 mm of y_r: that of the same run from y_r,
//!   moved by the offset),
//!   fixed when AL begins (`y_f` = the controller's braking start: "the stop
//!   position is y_f + d", d unknown to the controller);
//! - RR (u2, u3): retracts at `v_rr`; when the brake clamps after RR the
//!   slide goes on at that speed for `brake_delay` before it stops (the
//!   brake valve's release and the brake's response);
//! - the piezo stage adds `gain · (u_a - 5 V)` behind a first-order lag;
//! - the reading carries uniform noise of ± `noise` counts.

#![allow(dead_code)]

use controller::bec::retract::Retract;
use controller::bec::{Bec, Note, Phase, Settings, Signals};

pub const RES: f64 = 0.025e-3;

/// The controller's y_r in these tests (the default).
const RETRACT_TO: f64 = 0.2;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Mode {
    Held,
    Ar,
    Al { stop: f64, decel: f64 },
    Rr,
}

pub struct Plant {
    pub slide: f64,
    pub v: f64,
    mode: Mode,
    pub v_ar: f64,
    pub a_ar: f64,
    pub v_rr: f64,
    /// Time the slide still travels at its speed after the brake clamps
    /// out of RR [s].
    pub brake_delay: f64,
    /// What is left of that travel [s].
    coasting: f64,
    /// Where the last AR began [m].
    ar_start: f64,
    /// Where the AL coast ends, from the controller's y_f, the trial and
    /// the slide position where AL began.
    pub stop: Box<dyn Fn(f64, u32, f64) -> f64>,
    /// The slide does not move in AR / RR at all (stall).
    pub stuck_ar: bool,
    pub stuck_rr: bool,
    /// Piezo stage [m/V] and its lag [s].
    pub gain: f64,
    pub tau_piezo: f64,
    pub x: f64,
    /// Noise amplitude in counts (uniform in ±noise).
    pub noise: f64,
    rng: u64,
}

impl Plant {
    /// A slide at `y0` that stops at y_f + d.
    pub fn new(y0: f64, d: f64) -> Self {
        Self {
            slide: y0,
            v: 0.0,
            mode: Mode::Held,
            v_ar: 0.8,
            a_ar: 10.0,
            v_rr: 0.5,
            // The controller's first guess of the retract's stopping
            // distance at 0.5 m/s fits this slide: its trials start at y_r.
            brake_delay: Retract::T0,
            coasting: 0.0,
            ar_start: y0,
            stop: Box::new(move |y_f, _, _| y_f + d),
            stuck_ar: false,
            stuck_rr: false,
            gain: 70e-6,
            tau_piezo: 1e-3,
            x: 0.0,
            noise: 0.0,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }

    /// A slide at `y0` whose coast is `d` long from wherever AL began: the
    /// switch scatter of the sampling shows in the stop.
    pub fn physical(y0: f64, d: f64) -> Self {
        let mut p = Self::new(y0, d);
        p.stop = Box::new(move |_, _, at| at + d);
        p
    }

    pub fn with_noise(mut self, counts: f64, seed: u64) -> Self {
        self.noise = counts;
        self.rng ^= seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1;
        self
    }

    fn uniform(&mut self) -> f64 {
        // xorshift64*: a deterministic generator is all a test needs
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        let r = self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (r >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// The load position (true).
    pub fn load(&self) -> f64 {
        self.slide + self.x
    }

    /// The transducer input (with noise).
    pub fn reading(&mut self) -> f64 {
        let n = self.noise * RES * self.uniform();
        self.load() + n
    }

    /// Advance by `dt` under the signals `s`; `y_f`, `trial`: the controller's.
    pub fn step(&mut self, s: Signals, y_f: f64, trial: u32, dt: f64) {
        let (u1, u2, u3) = (s.u1 > 12.0, s.u2 > 12.0, s.u3 > 12.0);
        let mode = match (u1, u2, u3) {
            (_, _, false) => Mode::Held,
            (true, false, true) => Mode::Ar,
            (false, true, true) => Mode::Rr,
            (false, false, true) => match self.mode {
                m @ Mode::Al { .. } => m,
                _ => {
                    // A run begun next to y_r (after a retract) stops where
                    // the same run from y_r would, moved by the offset: the
                    // stop depends on the run from rest, not on where it
                    // lies. (The first run, from the origin, is as scripted.)
                    let offset = self.ar_start - RETRACT_TO;
                    let offset = if offset.abs() < 0.01 { offset } else { 0.0 };
                    let stop = (self.stop)(y_f - offset, trial, self.slide - offset) + offset;
                    let gap = stop - self.slide;
                    let decel = if gap > 0.0 {
                        self.v * self.v / (2.0 * gap)
                    } else {
                        f64::INFINITY
                    };
                    Mode::Al { stop, decel }
                }
            },
            (true, true, true) => Mode::Held,
        };
        if mode == Mode::Ar && self.mode != Mode::Ar {
            self.ar_start = self.slide;
        }
        if mode == Mode::Held && self.mode == Mode::Rr {
            self.coasting = self.brake_delay;
        }
        self.mode = mode;
        match mode {
            Mode::Held if self.coasting > 0.0 => {
                let t = self.coasting.min(dt);
                self.slide += self.v * t;
                self.coasting -= t;
                if self.coasting <= 0.0 {
                    self.v = 0.0;
                }
            }
            Mode::Held => self.v = 0.0,
            Mode::Ar if self.stuck_ar => self.v = 0.0,
            Mode::Ar => {
                let v_next = (self.v + self.a_ar * dt).min(self.v_ar);
                self.slide += 0.5 * (self.v + v_next) * dt;
                self.v = v_next;
            }
            Mode::Al { stop, decel } => {
                let v_next = (self.v - decel * dt).max(0.0);
                if v_next == 0.0 {
                    self.slide = self.slide.max(stop);
                } else {
                    self.slide += 0.5 * (self.v + v_next) * dt;
                }
                self.v = v_next;
            }
            Mode::Rr if self.stuck_rr => self.v = 0.0,
            Mode::Rr => {
                self.v = -self.v_rr;
                self.slide -= self.v_rr * dt;
            }
        }
        let target = self.gain * (s.u_a - 5.0);
        self.x = target + (self.x - target) * (-dt / self.tau_piezo).exp();
    }
}

/// One sample of a closed-loop run.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    pub t: f64,
    pub phase: Phase,
    pub trial: u32,
    pub signals: Signals,
    pub y_f: f64,
    pub epsilon: f64,
    pub lambda: f64,
    pub load: f64,
}

pub struct Run {
    pub rows: Vec<Row>,
    pub notes: Vec<Note>,
    /// The slide position at each AR -> AL switch (a sample's, or the
    /// braking timer's instant).
    pub switches: Vec<f64>,
    pub bec: Bec,
    pub plant: Plant,
}

impl Run {
    /// The phases in order, repeats removed.
    pub fn phases(&self) -> Vec<Phase> {
        let mut out: Vec<Phase> = Vec::new();
        for r in &self.rows {
            if out.last() != Some(&r.phase) {
                out.push(r.phase);
            }
        }
        out
    }

    /// (ε_k, λ after the update) at every learning update, in order.
    pub fn warnings(&self) -> Vec<&str> {
        self.notes
            .iter()
            .filter_map(|n| match n {
                Note::Warning(m) => Some(m.as_str()),
                _ => None,
            })
            .collect()
    }

    pub fn last(&self) -> &Row {
        self.rows.last().unwrap()
    }
}

/// Close the loop sample by sample until Done/Failed or `t_max`.
pub fn run(settings: Settings, mut plant: Plant, t_max: f64) -> Run {
    let ts = settings.ts;
    let mut bec = Bec::new(settings, plant.reading());
    let (mut rows, mut notes, mut switches) = (Vec::new(), Vec::new(), Vec::new());
    let n = (t_max / ts).round() as u64;
    for k in 0..n {
        let y = plant.reading();
        let before = bec.phase();
        notes.extend(bec.sample(y));
        if before == Phase::Ar && bec.phase() == Phase::Al {
            switches.push(plant.slide);
        }
        rows.push(Row {
            t: k as f64 * ts,
            phase: bec.phase(),
            trial: bec.trial(),
            signals: bec.signals(),
            y_f: bec.y_f(),
            epsilon: bec.epsilon(),
            lambda: bec.lambda(),
            load: plant.load(),
        });
        if bec.phase().is_terminal() {
            break;
        }
        // The braking timer fires at its instant, between two samples.
        let mut left = ts;
        if let Some(after) = bec.timer() {
            plant.step(bec.signals(), bec.y_f(), bec.trial(), after);
            let before = bec.phase();
            notes.extend(bec.fire_timer());
            if before == Phase::Ar && bec.phase() == Phase::Al {
                switches.push(plant.slide);
            }
            left -= after;
        }
        plant.step(bec.signals(), bec.y_f(), bec.trial(), left);
    }
    Run {
        rows,
        notes,
        switches,
        bec,
        plant,
    }
}
