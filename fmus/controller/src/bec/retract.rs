//! Learning the retract's braking point, so that every trial starts at y_r.
//!
//! RR drives the slide back at full speed; Fig. 4 brakes (S: valve centred,
//! brake clamped) when y <= y_r. The brake does not hold at once: the brake
//! valve's release, the brake's own response and the deceleration leave a
//! stopping distance past the braking point, about 25 mm in the paper's
//! system. Braking at y_r, every trial after the first then starts ~25 mm
//! before y_r, farther than the first, and eq. 32 spends its trials on
//! that moved start instead of on the plant.
//!
//! The stop. From the brake command until the brake holds, the valve and
//! the brake take a dead time t_d, through which the drive is still on:
//! the slide goes on with the speed v_b and the acceleration a_b it had
//! at the command, then the brake takes what is left (its deceleration
//! part, m v²/(2 F_brake), is 0.5 mm of the 25 mm at 3 kg). So
//!
//! ```text
//!     D(v_b, a_b) = d_r + v_b·t_d + a_b·t_d²/2        (a_b > 0 speeding up)
//! ```
//!
//! with d_r a fixed offset (`d_rr_coast0`, 0 by default: a slide braked
//! at rest does not move). Measured in the paper's system over the
//! operating range (the first retracts of the 1-10 kg x 5-8 bar grid, and
//! the slower ones of trials that began short of y_r), this fits each load
//! with one t_d: at 8 kg, 7-8 bar t_d = 45.9 ms gives 5.5 / 19.0 / 28.8 mm
//! at 0.043 / 0.32 / 0.56 m/s (3.6 / 4.4 / 3.1 m/s²) against the measured
//! 5.7 / 19.0 / 28.8 mm; t_d grows with the load, 38 ms at 1 kg, 41 ms at
//! 3 kg, 46 ms at 8-10 kg (a light slide is slowed by its back pressure
//! during the dead time too). The earlier form d_r + τ·v, fitted at full
//! speed, keeps ~16 mm at v = 0: a retract that began within it of y_r
//! braked at once and stopped 14 mm short, and at 8-10 kg, where the slide
//! still accelerates at y_r, braking earlier (slower, and with more of the
//! acceleration ahead) changed the stop by 2-4 times the change of the
//! braking point, so the learning rang from retract to retract.
//!
//! The law. t_d is learned, the model itself follows where and how fast
//! the retract brakes. From each retract's measured stop D_k = y_b - y_s,
//! the dead time that explains it is the root of the quadratic,
//!
//! ```text
//!     t_k = 2·(D_k - d_r) / (v_b + √(v_b² + 2·a_b·(D_k - d_r)))
//! ```
//!
//! and t_d,k+1 = t_d,k + μ_k·(t_k - t_d,k), the eq. 32 form on the dead
//! time, with μ adapting like eq. 32's λ: halved when the sign of the
//! miss alternates, × 1.5 while it stays, within [1/8, 1]. (t_k is a
//! property of valve, brake and load, not of where the retract braked, so
//! μ = 1 takes it whole; the adaptation only damps what the counts'
//! estimates of v_b and a_b scatter.)
//!
//! Sampled, the braking comes at the sample nearest the instant where
//! y = y_r + D (half a sample of travel ahead, as the AR -> AL switch), or
//! by the timer at the predicted instant; v_b over [`SPEED_SPAN`] periods,
//! a_b over [`ACCEL_SPAN`]. The first retract uses t_d,0 (`t_rr_speed`,
//! [`Retract::T0`], 3 kg's).

use serde::{Deserialize, Serialize};

/// Sample periods the speed estimate spans: 4 ms at 1 ms, where a count of
/// 0.025 mm is 1 % of the travel at 0.6 m/s.
pub const SPEED_SPAN: usize = 4;

/// Sample periods the acceleration estimate spans (24 ms at 1 ms): the
/// second difference of counts 12 ms apart, whose quantisation (±2 counts
/// at most) is ±0.35 m/s², ±0.35 mm of D at t_d = 45 ms.
pub const ACCEL_SPAN: usize = 24;

/// Slowest braking speed from which t_d is learned [m/s]: below, the
/// retract never got going (it began next to y_r) and the quantised
/// distance says little of the dead time.
const MIN_LEARNING_SPEED: f64 = 0.1;

/// The range of t_d believed [s]: a brake that takes longer than 0.5 s
/// to hold is no brake worth the name (or the slide stalled).
const T_RANGE: (f64, f64) = (0.0, 0.5);

/// The range of μ (A): at most the plain stop-to-stop update, at least an
/// eighth of it (three alternations).
const MU_RANGE: (f64, f64) = (0.125, 1.0);

/// A retract's braking: where and with what speed and acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Braking {
    /// Position y_b [m].
    pub y: f64,
    /// Backward speed v_b [m/s] (> 0 retracting).
    pub v: f64,
    /// Backward acceleration a_b [m/s²] (> 0 speeding up).
    pub a: f64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Retract {
    /// The fixed offset d_r of the stopping distance [m].
    d: f64,
    /// The dead time t_d, learned [s].
    t: f64,
    /// How the current retract braked.
    braked: Option<Braking>,
    /// The gain μ of the next update, and the sign of the last miss.
    mu: f64,
    last_miss_positive: Option<bool>,
}

impl Retract {
    /// t_d,0 (A): measured in the paper's system (3 kg, 7 bar, friction
    /// on): braked at 224.08 mm at 0.522 m/s and 3.49 m/s², it stopped
    /// 24.44 mm past (the root of the quadratic: 41.1 ms).
    pub const T0: f64 = 0.0411;

    /// d_r (A): none, the dead time explains the stops.
    pub const D0: f64 = 0.0;

    pub fn new(d0: f64, t0: f64) -> Self {
        Self {
            d: d0,
            t: t0,
            braked: None,
            mu: MU_RANGE.1,
            last_miss_positive: None,
        }
    }

    /// The dead time t_d [s] learned so far.
    pub fn dead_time(&self) -> f64 {
        self.t
    }

    /// The stopping distance [m] braking at backward speed `v` [m/s] and
    /// acceleration `a` [m/s²] (a deceleration counts as none: the brake
    /// holds what the drive no longer pushes).
    pub fn distance(&self, v: f64, a: f64) -> f64 {
        self.d + v.max(0.0) * self.t + 0.5 * a.max(0.0) * self.t * self.t
    }

    /// The dead time [s] that explains a stop `d` [m] past a braking `b`.
    pub fn dead_time_of(&self, b: &Braking, d: f64) -> f64 {
        let (v, a, s) = (b.v.max(0.0), b.a.max(0.0), (d - self.d).max(0.0));
        let root = v + (v * v + 2.0 * a * s).sqrt();
        if root > 0.0 {
            2.0 * s / root
        } else {
            self.t
        }
    }

    /// A retract begins.
    pub fn begin(&mut self) {
        self.braked = None;
    }

    /// Brake now? At `b` (position, backward speed and acceleration),
    /// sample period `ts` [s]: yes when the stop, braking half a sample
    /// from now, is at or before `y_r`, or the slide is past y_r already.
    pub fn brake_now(&mut self, b: Braking, y_r: f64, ts: f64) -> bool {
        let predicted_stop = b.y - 0.5 * b.v.max(0.0) * ts - self.distance(b.v, b.a);
        let now = predicted_stop <= y_r || b.y <= y_r;
        if now {
            self.braked = Some(b);
        }
        now
    }

    /// With a timer: how long after this sample [s] the predicted stop
    /// reaches `y_r`, if before the next sample; `step` is the travel over
    /// the last sample period [m] (> 0 backward). Speed and acceleration,
    /// and so D, are taken as they are now: over one period they change D
    /// by under 0.1 mm.
    pub fn crossing_in(&self, b: &Braking, step: f64, y_r: f64, ts: f64) -> Option<f64> {
        if step <= 0.0 {
            return None;
        }
        let after = ts * (b.y - self.distance(b.v, b.a) - y_r) / step;
        (after < ts).then_some(after.max(0.0))
    }

    /// The retract braked (by the timer).
    pub fn brake_at(&mut self, braking: Braking) {
        self.braked = Some(braking);
    }

    /// The retract came to rest at `y_s` [m]: learn t_d from it. Returns
    /// the new t_d, None when this retract teaches nothing (too slow).
    pub fn stopped_at(&mut self, y_s: f64) -> Option<f64> {
        let b = self.braked.take()?;
        if b.v < MIN_LEARNING_SPEED {
            return None;
        }
        // Measured from where it braked, so that the braking sample's
        // rounding is not learned as an error.
        let miss = self.dead_time_of(&b, b.y - y_s) - self.t;
        let positive = miss > 0.0;
        if let Some(last) = self.last_miss_positive {
            let factor = if last == positive { 1.5 } else { 0.5 };
            self.mu = (self.mu * factor).clamp(MU_RANGE.0, MU_RANGE.1);
        }
        self.last_miss_positive = Some(positive);
        self.t = (self.t + self.mu * miss).clamp(T_RANGE.0, T_RANGE.1);
        Some(self.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The test's slide: from rest at `y0`, backward with acceleration
    /// `accel(s)` after s of travel (no speed limit but the one `accel`
    /// sets), read every `ts` exactly; braked, it goes on with the speed
    /// and acceleration of the command for `t_d`, then holds. The stop,
    /// relative to y_r, and the braking.
    fn retract(
        r: &mut Retract,
        y0: f64,
        accel: &dyn Fn(f64) -> f64,
        t_d: f64,
        y_r: f64,
        ts: f64,
    ) -> (f64, Braking) {
        // Fine integration between the samples (explicit midpoint).
        let n = 100;
        let dt = ts / n as f64;
        let (mut s, mut v) = (0.0f64, 0.0f64);
        r.begin();
        loop {
            let b = Braking {
                y: y0 - s,
                v,
                a: accel(s),
            };
            if r.brake_now(b, y_r, ts) {
                let y_s = b.y - (b.v * t_d + 0.5 * b.a.max(0.0) * t_d * t_d);
                r.stopped_at(y_s);
                return (y_s - y_r, b);
            }
            for _ in 0..n {
                let v_mid = v + 0.5 * dt * accel(s);
                let s_mid = s + 0.5 * dt * v;
                s += dt * v_mid;
                v += dt * accel(s_mid);
            }
        }
    }

    /// An acceleration that fades with the travel [m/s² from m]: 15 m/s²
    /// at rest, e-fold every 20 mm (the meter-out throttle limits the
    /// speed), 0.77 m/s at most.
    fn drive(s: f64) -> f64 {
        15.0 * (-s / 0.02).exp()
    }

    #[test]
    fn after_one_retract_every_stop_is_at_y_r_wherever_the_retract_begins() {
        // The slide's dead time is 47 ms, the first guess 41 ms: the first
        // retract stops short or long, the next ones (begun 50, 30 and 24
        // mm before y_r) on it, also the one that begins
        // within one full-speed stopping distance of y_r. Sampled at 0.1
        // ms (as a timer would brake): the predicted stop moves by about
        // (v + a·t_d)·T_s per sample (~0.1 mm), the most that is left.
        let (y_r, ts, t_d) = (0.2, 1e-4, 0.047);
        let mut r = Retract::new(Retract::D0, Retract::T0);
        let (first, _) = retract(&mut r, 0.25, &drive, t_d, y_r, ts);
        assert!(first.abs() > 0.5e-3, "first miss {first}");
        for start in [0.25, 0.23, 0.224, 0.25] {
            let (miss, b) = retract(&mut r, start, &drive, t_d, y_r, ts);
            assert!(
                miss.abs() <= (b.v + b.a * t_d) * ts,
                "from {start}: stop {miss} off y_r (braked {b:?}), t_d {}",
                r.dead_time()
            );
        }
        assert!((r.dead_time() - t_d).abs() < 1e-4, "{}", r.dead_time());
    }

    #[test]
    fn an_accelerating_slide_stops_where_the_quadratic_says() {
        // Constant 15 m/s² (a heavy slide far from its terminal speed):
        // the dead time explains the stop whatever the speed at the brake.
        let r = Retract::new(0.0, 0.045);
        for v in [0.05, 0.3, 0.6] {
            let b = Braking {
                y: 0.23,
                v,
                a: 15.0,
            };
            let d = r.distance(v, 15.0);
            assert!((d - (v * 0.045 + 7.5 * 0.045 * 0.045)).abs() < 1e-15);
            assert!((r.dead_time_of(&b, d) - 0.045).abs() < 1e-12);
        }
        // Braked at rest: the dead time says nothing, the guess stays.
        let rest = Braking::default();
        assert_eq!(r.dead_time_of(&rest, 0.0), 0.045);
    }

    #[test]
    fn the_first_guess_explains_the_measured_3_kg_stop() {
        let r = Retract::new(Retract::D0, Retract::T0);
        let b = Braking {
            y: 0.22408,
            v: 0.522,
            a: 3.49,
        };
        let t = r.dead_time_of(&b, 0.02444);
        assert!((t - Retract::T0).abs() < 0.1e-3, "{t}");
    }

    #[test]
    fn slow_retracts_teach_nothing() {
        let mut r = Retract::new(0.0, 0.04);
        r.begin();
        let b = Braking {
            y: 0.1999,
            v: 0.05,
            a: 0.0,
        };
        assert!(r.brake_now(b, 0.2, 1e-3));
        assert_eq!(r.stopped_at(0.1998), None);
        assert_eq!(r.dead_time(), 0.04);
    }

    #[test]
    fn a_scattered_dead_time_is_damped_not_followed() {
        // Stops whose dead time alternates 40 / 44 ms about 42: after the
        // alternations μ is down to an eighth and t_d stays within 1 ms of
        // the mean, where μ = 1 would follow every swing of 4 ms.
        let mut r = Retract::new(0.0, 0.042);
        let mut last = Vec::new();
        for k in 0..12 {
            let t_true = if k % 2 == 0 { 0.040 } else { 0.044 };
            let b = Braking {
                y: 0.225,
                v: 0.5,
                a: 3.0,
            };
            r.brake_at(b);
            r.stopped_at(b.y - (0.5 * t_true + 1.5 * t_true * t_true));
            last.push(r.dead_time());
        }
        for t in &last[6..] {
            assert!((t - 0.042).abs() < 1e-3, "{last:?}");
        }
    }
}
