//! Drive the cylinder model in plain Rust (no FFI): build, initialize,
//! step, as the export layer would.
#![allow(dead_code)]

use cylinder::Cylinder;
use fmu_export::{Logger, Model, ModelVariables, StepContext, StepOutcome};

/// Nominal valve section, π·(4 mm)²/4 (parameters.md: d_n = 4 mm).
pub const S_NOMINAL: f64 = std::f64::consts::PI * 4e-3 * 4e-3 / 4.0;
/// The DefaultExperiment tolerance.
pub const TOL: f64 = 1e-7;

/// A cylinder with the defaults changed by `f`, validated and initialized.
pub fn cylinder(f: impl FnOnce(&mut Cylinder)) -> Cylinder {
    let mut c = Cylinder::start();
    f(&mut c);
    c.validate().expect("parameters valid");
    let logger = Logger::silent();
    c.initialize(&StepContext::new(TOL, &logger), 0.0)
        .expect("initialize");
    c
}

/// A cylinder plus its clock.
pub struct Run {
    pub c: Cylinder,
    pub t: f64,
    logger: Logger,
}

impl Run {
    pub fn new(c: Cylinder) -> Self {
        Self {
            c,
            t: 0.0,
            logger: Logger::silent(),
        }
    }

    pub fn step(&mut self, h: f64) {
        let cx = StepContext::new(TOL, &self.logger);
        let out = self
            .c
            .do_step(&cx, self.t, h)
            .unwrap_or_else(|e| panic!("step at t = {}: {e}", self.t));
        assert_eq!(out, StepOutcome::Completed);
        self.t += h;
    }

    /// `n` steps of `h`.
    pub fn steps(&mut self, n: usize, h: f64) {
        for _ in 0..n {
            self.step(h);
        }
    }
}

/// The ideal-valve cycle of the paper: AR from rest (supply -> 1,
/// 2 -> exhaust, brake released) until y >= `y_al`, then AL (pressure
/// centre: supply to both), then at standstill the brake (S). The valve
/// switches at communication points; `t_al` forces the AL switch time
/// instead (to compare step sizes with the same switching).
pub struct Cycle {
    /// Largest speed during AR [m/s].
    pub plateau: f64,
    /// Time and position of the switch to AL.
    pub t_al: f64,
    pub y_al: f64,
    pub v_al: f64,
    /// Time of the standstill (brake command).
    pub t_stop: f64,
    /// Final position [m].
    pub y_end: f64,
}

pub fn ideal_cycle(
    c: Cylinder,
    h: f64,
    y_al: f64,
    t_al: Option<f64>,
    t_stop: Option<f64>,
) -> (Run, Cycle) {
    let mut r = Run::new(c);
    r.c.section_supply_1 = S_NOMINAL;
    r.c.section_2_exhaust = S_NOMINAL;
    r.c.brake_opening = 1.0;
    let mut plateau: f64 = 0.0;
    // AR
    loop {
        r.step(h);
        plateau = plateau.max(r.c.v);
        let switch = match t_al {
            Some(t) => r.t >= t - 1e-9,
            None => r.c.y >= y_al,
        };
        if switch {
            break;
        }
        assert!(r.t < 2.0, "AR never reached {y_al} m (y = {})", r.c.y);
    }
    let (t_switch, y_switch, v_switch) = (r.t, r.c.y, r.c.v);
    // AL: pressure centre
    r.c.section_2_exhaust = 0.0;
    r.c.section_supply_2 = S_NOMINAL;
    loop {
        r.step(h);
        let stop = match t_stop {
            Some(t) => r.t >= t - 1e-9,
            // standstill as a controller sees it: below 1 mm/s
            None => r.c.v < 1e-3,
        };
        if stop {
            break;
        }
        assert!(r.t < t_switch + 2.0, "no standstill after AL");
    }
    let t_standstill = r.t;
    // S: brake (the pressure centre stays: Table 1 has all coils off)
    r.c.brake_opening = 0.0;
    let n = (0.3 / h).round() as usize;
    r.steps(n, h);
    let y_end = r.c.y;
    (
        r,
        Cycle {
            plateau,
            t_al: t_switch,
            y_al: y_switch,
            v_al: v_switch,
            t_stop: t_standstill,
            y_end,
        },
    )
}
