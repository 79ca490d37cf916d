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
//! learned from each retract, the eq. 32 form on the error of the
//! predicted stopping distance:
//!
//! ```text
//!     d_r,k+1 = d_r,k + μ_k·((y_b,k - y_s,k) - D_k(v_b,k))
//! ```
//!
//! (braking exactly at y_b,k = y_r + D_k the error is y_r - y_s,k; measured
//! from y_b,k, the braking sample's rounding is not learned as an error).
//! With μ = 1 that is the stop of the last retract taken as the next one's
//! (exact if D does not depend on where the retract brakes). A heavy slide
//! is still accelerating at y_r: braking earlier it is slower and stops
//! shorter, |dD/dy_b| approaches or passes 1 and μ = 1 overshoots from
//! retract to retract (measured at 8-10 kg: misses of -4, +8, -9 mm).
//! So μ adapts like eq. 32's λ: halved when the sign of the miss
//! alternates, × 1.5 while it stays, within [1/8, 1].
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
    /// The gain μ of the next update, and the sign of the last miss.
    mu: f64,
    last_miss_positive: Option<bool>,
}

/// The range of μ (A): at most the plain stop-to-stop update, at least an
/// eighth of it (three alternations).
const MU_RANGE: (f64, f64) = (0.125, 1.0);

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
            mu: MU_RANGE.1,
            last_miss_positive: None,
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

    /// With a timer: how long after this sample [s] the predicted stop
    /// reaches `y_r`, if before the next sample; `step` is the travel over
    /// the last sample period [m] (> 0 backward). The speed, and so D, is
    /// taken as it is now: over one period it changes D by under 0.1 mm.
    pub fn crossing_in(&self, y: f64, v: f64, step: f64, y_r: f64, ts: f64) -> Option<f64> {
        if step <= 0.0 {
            return None;
        }
        let after = ts * (y - self.distance(v.max(0.0)) - y_r) / step;
        (after < ts).then_some(after.max(0.0))
    }

    /// The retract braked (by the timer) at `y_b` [m] with speed `v_b`.
    pub fn brake_at(&mut self, y_b: f64, v_b: f64) {
        self.braked = Some((y_b, v_b));
    }

    /// The retract came to rest at `y_s` [m]: learn d_r from it. Returns
    /// the new d_r, None when this retract teaches nothing (too slow).
    pub fn stopped_at(&mut self, y_s: f64) -> Option<f64> {
        let (y_b, v_b) = self.braked.take()?;
        if v_b < MIN_LEARNING_SPEED {
            return None;
        }
        // The stopping distance's error, measured from where it braked (so
        // that the braking sample's rounding is not learned as an error).
        let miss = (y_b - y_s) - self.distance(v_b);
        let positive = miss > 0.0;
        if let Some(last) = self.last_miss_positive {
            let factor = if last == positive { 1.5 } else { 0.5 };
            self.mu = (self.mu * factor).clamp(MU_RANGE.0, MU_RANGE.1);
        }
        self.last_miss_positive = Some(positive);
        self.d = (self.d + self.mu * miss).clamp(-D_MAX, D_MAX);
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
        // D(0.5 m/s) = 31 mm, predicted 10 mm: the miss (21 mm, to within
        // half a sample of travel) goes to d_r whole (μ = 1).
        let d = r.distance(0.5);
        assert!((d - 0.031).abs() <= 0.5 * 0.5 * 1e-4 + 1e-12, "{d}");
        r.begin();
        assert!(r.brake_now(0.1999, 0.05, 0.2, 1e-3));
        assert_eq!(r.stopped_at(0.1998), None);
        assert_eq!(r.distance(0.5), d);
    }

    #[test]
    fn a_stop_that_shortens_as_the_braking_point_moves_back_is_learned_without_ringing() {
        // D(y_b) = 25 mm - 1.6·(y_b - 225 mm): braking 1 mm earlier, the
        // slide (still accelerating) stops 1.6 mm shorter. With μ = 1 the
        // miss is multiplied by -1.6 each retract (it rings and grows);
        // the adaptation damps it.
        let mut r = Retract::new(0.020, 0.0);
        let mut misses = Vec::new();
        for _ in 0..12 {
            r.begin();
            let y_b = 0.2 + r.distance(0.5);
            let y_s = y_b - (0.025 - 1.6 * (y_b - 0.225));
            r.braked = Some((y_b, 0.5));
            r.stopped_at(y_s);
            misses.push(y_s - 0.2);
        }
        let last = misses[misses.len() - 3..]
            .iter()
            .fold(0.0f64, |a, m| a.max(m.abs()));
        assert!(last < 0.5e-3, "{misses:?}");
        let first = misses[0].abs();
        assert!(first > 1e-3, "{misses:?}");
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
