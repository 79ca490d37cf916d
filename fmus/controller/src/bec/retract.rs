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
//! The law. Braking at y_b with backward speed v_b, the slide stops
//! D(v_b) = v_b·t_d + v_b²/(2·a) + (what the drive adds during t_d) past
//! it (t_d the dead time of valve and brake, a the brake's deceleration).
//! Measured in the paper system (friction off, five retracts from 238 to
//! 264 mm) D grows about linearly with the speed: 23.2 mm at 0.45 m/s to
//! 25.6 mm at 0.58 m/s, slope 17.7 mm per m/s (the slide still accelerates
//! through the dead time, so D grows much slower than v_b·t_d); a constant
//! distance leaves ±1.2 mm, a constant stop time D/v_b ±2 mm. So
//!
//! ```text
//!     D(v) = d_r + τ_v·v
//! ```
//!
//! with τ_v fixed (`t_rr_speed`, [`Retract::TAU_V`]) and the offset d_r
//! learned from each retract, the eq. 32 form with λ = 1:
//!
//! ```text
//!     d_r,k+1 = (y_b,k - y_s,k) - τ_v·v_b,k     (braking at y_b,k = y_r + D_k(v_b,k):
//!                                               d_r,k+1 = d_r,k + (y_r - y_s,k))
//! ```
//!
//! Sampled, the braking comes at the sample nearest the instant where
//! y = y_r + D(v) (half a sample of travel ahead, as the AR -> AL switch),
//! so a stop lands within ±v_b·T_s/2 (±0.3 mm at 0.59 m/s and 1 ms) plus what
//! the linear D(v) misses (±0.4 mm over the retracts above). The first
//! retract uses d_r,0 (`d_rr_coast0`, [`Retract::D0`]).

use serde::{Deserialize, Serialize};

/// Sample periods the speed estimate spans: 4 ms at 1 ms, where a count of
/// 0.025 mm is 1 % of the travel at 0.6 m/s.
pub const SPEED_SPAN: usize = 4;

/// Slowest braking speed from which d_r is learned [m/s]: below, the
/// retract never got going (it began next to y_r) and its stop says
/// nothing of a full-speed one.
const MIN_LEARNING_SPEED: f64 = 0.1;

/// Longest d_r believed [m]: a slide that stops 0.2 m past its braking
/// point has no brake worth the name (or stalled against something).
const D_MAX: f64 = 0.2;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Retract {
    /// The offset d_r of the stopping distance [m].
    d: f64,
    /// The stopping distance's growth with the braking speed τ_v [s].
    tau_v: f64,
    /// Where and how fast the current retract braked: (y_b [m], v_b [m/s]).
    braked: Option<(f64, f64)>,
}

impl Retract {
    /// τ_v (A): measured in the paper's system, see the module text.
    pub const TAU_V: f64 = 0.0177;

    /// d_r,0 (A): measured in the paper's system (3 kg, 7 bar, friction
    /// on): braked at 221.4 mm at 0.535 m/s, it stopped at 196.2 mm,
    /// 25.2 mm = d_r,0 + τ_v·0.535 m/s.
    pub const D0: f64 = 0.0252 - Self::TAU_V * 0.535;

    pub fn new(d0: f64, tau_v: f64) -> Self {
        Self {
            d: d0,
            tau_v,
            braked: None,
        }
    }

    /// The stopping distance [m] from the braking speed `v` [m/s].
    pub fn distance(&self, v: f64) -> f64 {
        self.d + self.tau_v * v
    }

    /// A retract begins.
    pub fn begin(&mut self) {
        self.braked = None;
    }

    /// Brake now? At position `y` [m], backward speed `v` [m/s], sample
    /// period `ts` [s]: yes when the stop, braking half a sample from now,
    /// is at or before `y_r`, or the slide is past y_r already.
    pub fn brake_now(&mut self, y: f64, v: f64, y_r: f64, ts: f64) -> bool {
        let v = v.max(0.0);
        let predicted_stop = y - 0.5 * v * ts - self.distance(v);
        let now = predicted_stop <= y_r || y <= y_r;
        if now {
            self.braked = Some((y, v));
        }
        now
    }

    /// The retract came to rest at `y_s` [m]: learn d_r from it. Returns
    /// the new d_r, None when this retract teaches nothing (too slow).
    pub fn stopped_at(&mut self, y_s: f64) -> Option<f64> {
        let (y_b, v_b) = self.braked.take()?;
        if v_b < MIN_LEARNING_SPEED {
            return None;
        }
        self.d = (y_b - y_s - self.tau_v * v_b).clamp(-D_MAX, D_MAX);
        Some(self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A retract at constant speed `v` from 0.25 m, sampled every `ts`
    /// (the first sample `phase` of a sample's travel in), stopping `d`
    /// past the braking point; the stop.
    fn retract(r: &mut Retract, v: f64, d: f64, y_r: f64, ts: f64, phase: f64) -> f64 {
        r.begin();
        let mut y = 0.25 - phase * v * ts;
        while !r.brake_now(y, v, y_r, ts) {
            y -= v * ts;
        }
        let y_s = y - d;
        r.stopped_at(y_s);
        y_s
    }

    #[test]
    fn the_second_retract_stops_at_y_r_within_half_a_sample_of_travel() {
        let (y_r, ts) = (0.2, 1e-3);
        for (v, d) in [(0.59, 0.025), (0.3, 0.012), (0.9, 0.04)] {
            let mut r = Retract::new(Retract::D0, Retract::TAU_V);
            let first = retract(&mut r, v, d, y_r, ts, 0.0);
            // The sampling phase changes from retract to retract.
            for phase in [0.13, 0.5, 0.77, 0.99] {
                let y_s = retract(&mut r, v, d, y_r, ts, phase);
                assert!(
                    (y_s - y_r).abs() <= 0.5 * v * ts + 1e-12,
                    "v = {v}: stop {y_s} (first {first}), D {} vs {d}",
                    r.distance(v)
                );
            }
        }
    }

    #[test]
    fn the_learned_distance_is_the_stops_and_slow_retracts_teach_nothing() {
        let mut r = Retract::new(0.0, 0.02);
        retract(&mut r, 0.5, 0.031, 0.2, 1e-4, 0.0);
        // D(0.5 m/s) = 31 mm: d_r = 31 mm - 0.02 s · 0.5 m/s
        assert!(
            (r.distance(0.5) - 0.031).abs() < 1e-12,
            "{}",
            r.distance(0.5)
        );
        assert!((r.distance(0.0) - 0.021).abs() < 1e-12);
        r.begin();
        assert!(r.brake_now(0.1999, 0.05, 0.2, 1e-3));
        assert_eq!(r.stopped_at(0.1998), None);
        assert!((r.distance(0.5) - 0.031).abs() < 1e-12);
    }

    #[test]
    fn a_stop_that_grows_with_the_speed_as_measured_is_met_at_every_speed() {
        // D(v) = 15.7 mm + 17.7 ms·v, retracts at 0.45-0.58 m/s in turn:
        // after the first, every stop within half a sample of travel.
        let mut r = Retract::new(0.0, Retract::TAU_V);
        for (i, v) in [0.58, 0.45, 0.52, 0.55, 0.54].into_iter().enumerate() {
            let d = Retract::D0 + Retract::TAU_V * v;
            let y_s = retract(&mut r, v, d, 0.2, 1e-3, 0.3 * i as f64 % 1.0);
            if i > 0 {
                assert!(
                    (y_s - 0.2).abs() <= 0.5 * v * 1e-3 + 1e-12,
                    "v = {v}: {y_s}"
                );
            }
        }
    }
}
