//! The sample clock: which sample instants t_k = t0 + k·T_s fall in a
//! communication step [t, t + h).
//!
//! Times are computed by multiplication from the sample index, never by
//! accumulating T_s, so the 10^6-th sample is as exact as the first. A
//! step [t, t + h) takes every sample instant inside it, with the inputs
//! set before the step (zero-order hold); a sample exactly at t + h belongs
//! to the next step. Steps need not be multiples of T_s: with h = T_s/2
//! every other step takes one sample, with h = 10·T_s a step takes ten.

use std::ops::Range;

use serde::{Deserialize, Serialize};

/// Tolerance on "t_k < t + h", in samples: the host's communication points
/// are sums of floating-point steps and carry rounding errors of a few ulps;
/// a sample within 1e-6·T_s (1 ns at 1 ms) of the step end is taken as
/// lying on it (hence in the next step).
const EDGE_TOLERANCE: f64 = 1e-6;

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleClock {
    t0: f64,
    ts: f64,
    /// Index of the next sample not yet taken.
    next: u64,
}

impl SampleClock {
    pub fn new(t0: f64, ts: f64) -> Self {
        Self { t0, ts, next: 0 }
    }

    /// The time of sample `k`.
    pub fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.ts
    }

    /// The time of the next sample not yet taken: a model-exchange host's
    /// next time event, `t0 + k·T_s` by the same multiplication.
    pub fn next_time(&self) -> f64 {
        self.time(self.next)
    }

    /// The time of the last sample taken (t0 before the first).
    pub fn last_time(&self) -> f64 {
        self.time(self.next.saturating_sub(1))
    }

    /// How close [s] two instants may be and still count as the same: the
    /// edge tolerance of the sample grid.
    pub fn tolerance(&self) -> f64 {
        EDGE_TOLERANCE * self.ts
    }

    /// The next sample not yet taken, if it lies before `t_end` (within
    /// the edge tolerance); it counts as taken afterwards.
    pub fn take_one_until(&mut self, t_end: f64) -> Option<u64> {
        let r = self.take_until(t_end);
        let k = (!r.is_empty()).then_some(r.start)?;
        self.next = k + 1;
        Some(k)
    }

    /// The indices of the samples not yet taken that lie at or before `t`
    /// (within the edge tolerance): those due at a time event at `t`.
    pub fn take_at(&mut self, t: f64) -> Range<u64> {
        self.take_until(t + 2.0 * EDGE_TOLERANCE * self.ts)
    }

    /// The indices of the samples not yet taken that lie before `t_end`
    /// (the end of the current step); they count as taken afterwards.
    pub fn take_until(&mut self, t_end: f64) -> Range<u64> {
        let x = (t_end - self.t0) / self.ts - EDGE_TOLERANCE;
        // First index at or after t_end: ceil(x) (saturating cast, never negative).
        let end = if x <= 0.0 { 0 } else { x.ceil() as u64 };
        let range = self.next..end.max(self.next);
        self.next = range.end;
        range
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_per_step_of_t_s_even_with_accumulated_time() {
        let mut c = SampleClock::new(0.0, 1e-3);
        let mut t = 0.0;
        for k in 0..100_000u64 {
            let h = 1e-3;
            let r = c.take_until(t + h);
            assert_eq!(r, k..k + 1, "step {k} at t = {t}");
            t += h; // the host accumulates, drifting by ulps
        }
    }

    #[test]
    fn half_steps_sample_every_other_step_and_long_steps_many() {
        let mut c = SampleClock::new(0.5, 1e-3);
        let mut taken = Vec::new();
        let mut t: f64 = 0.5;
        for _ in 0..10 {
            taken.push(c.take_until(t + 0.5e-3).count());
            t += 0.5e-3;
        }
        assert_eq!(taken, [1, 0, 1, 0, 1, 0, 1, 0, 1, 0]);
        assert_eq!(c.take_until(t + 10e-3), 5..15);
    }

    #[test]
    fn irregular_steps_take_each_sample_once_at_its_place() {
        let mut c = SampleClock::new(0.0, 1e-3);
        let mut t = 0.0;
        let mut all = Vec::new();
        for i in 0..1000 {
            let h = 0.37e-3 * (1 + i % 5) as f64;
            for k in c.take_until(t + h) {
                let tk = c.time(k);
                assert!(
                    tk >= t - 1e-12 && tk < t + h,
                    "sample {k} at {tk} outside [{t}, {})",
                    t + h
                );
                all.push(k);
            }
            t += h;
        }
        assert_eq!(all, (0..all.len() as u64).collect::<Vec<_>>());
        assert!(all.len() as f64 >= t / 1e-3 - 1.0);
    }

    #[test]
    fn samples_one_at_a_time_are_those_of_the_whole_step() {
        let (mut a, mut b) = (SampleClock::new(0.1, 1e-3), SampleClock::new(0.1, 1e-3));
        let whole: Vec<u64> = a.take_until(0.1 + 3.5e-3).collect();
        let mut one = Vec::new();
        while let Some(k) = b.take_one_until(0.1 + 3.5e-3) {
            one.push(k);
        }
        assert_eq!(whole, one);
        assert_eq!(whole, [0, 1, 2, 3]);
        assert_eq!(b.last_time(), 0.1 + 3e-3);
        assert_eq!(b.take_one_until(0.1 + 3.5e-3), None);
    }

    #[test]
    fn sample_instants_are_multiplied_not_accumulated() {
        let c = SampleClock::new(0.0, 1e-3);
        assert_eq!(c.time(1_000_000), 1000.0);
    }
}
