//! A cheap clock for what the master times at every step: the wall time
//! inside each fmi2DoStep (summary.json's `do_step_time_s`) and when
//! results.csv is next flushed.
//!
//! `Instant::now()` costs 60-70 ns on the virtual machines this runs on
//! (the paravirtual clock read through the vDSO): the two around every
//! doStep were a large share of the master's own cost per communication
//! step. On x86_64 with an invariant time-stamp counter (constant rate,
//! running in every power state: what Linux calls `constant_tsc` and
//! `nonstop_tsc`) the counter is read instead, and turned into time with
//! its rate measured against `Instant` over the interval a [`Calibration`]
//! spans. Elsewhere a tick is a nanosecond of `Instant`.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A reading of the clock, in ticks of unknown rate: only differences
/// mean anything, turned into time by a [`Calibration`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Tick(u64);

impl Tick {
    #[inline]
    pub fn now() -> Self {
        #[cfg(target_arch = "x86_64")]
        if source().tsc {
            // SAFETY: RDTSC exists on every x86_64 processor and reads a
            // register; it has no memory effects.
            return Tick(unsafe { core::arch::x86_64::_rdtsc() });
        }
        Tick(source().epoch.elapsed().as_nanos() as u64)
    }

    /// `ticks` later.
    #[inline]
    pub fn after(self, ticks: u64) -> Self {
        Tick(self.0.saturating_add(ticks))
    }

    /// Ticks from `earlier` to `self`; 0 if the counter went back (a
    /// thread moved to a core whose counter lags slightly).
    #[inline]
    pub fn since(self, earlier: Tick) -> u64 {
        self.0.saturating_sub(earlier.0)
    }
}

struct Source {
    tsc: bool,
    epoch: Instant,
}

fn source() -> &'static Source {
    static SOURCE: OnceLock<Source> = OnceLock::new();
    SOURCE.get_or_init(|| Source {
        tsc: invariant_tsc(),
        epoch: Instant::now(),
    })
}

/// CPUID leaf 0x8000_0007, EDX bit 8: the time-stamp counter runs at a
/// constant rate in every state, so its ticks measure time.
#[cfg(target_arch = "x86_64")]
fn invariant_tsc() -> bool {
    use core::arch::x86_64::__cpuid;
    // Leaf 0x8000_0000 says which extended leaves exist, so 0x8000_0007
    // is only asked for when it does.
    __cpuid(0x8000_0000).eax >= 0x8000_0007 && __cpuid(0x8000_0007).edx & (1 << 8) != 0
}

#[cfg(not(target_arch = "x86_64"))]
fn invariant_tsc() -> bool {
    false
}

/// The rate of the ticks, measured against `Instant` from when it was
/// started to when it is asked: the longer that interval, the more exact
/// (over a run of milliseconds the readings' jitter is below 1e-4).
#[derive(Debug, Clone, Copy)]
pub struct Calibration {
    instant: Instant,
    tick: Tick,
}

impl Calibration {
    pub fn start() -> Self {
        Self {
            instant: Instant::now(),
            tick: Tick::now(),
        }
    }

    /// Seconds per tick, as measured since [`Self::start`] (0 before
    /// the counter has moved).
    fn seconds_per_tick(&self) -> f64 {
        if !source().tsc {
            return 1e-9;
        }
        let ticks = Tick::now().since(self.tick);
        let wall = self.instant.elapsed();
        if ticks == 0 {
            return 0.0;
        }
        wall.as_secs_f64() / ticks as f64
    }

    /// `ticks` as time.
    pub fn duration(&self, ticks: u64) -> Duration {
        Duration::from_secs_f64(ticks as f64 * self.seconds_per_tick())
    }

    /// How many ticks `time` takes (0 while the rate is unknown).
    pub fn ticks_in(&self, time: Duration) -> u64 {
        match self.seconds_per_tick() {
            0.0 => 0,
            s => (time.as_secs_f64() / s) as u64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sleep_measures_as_long_as_instant_says() {
        let calibration = Calibration::start();
        let (from, instant) = (Tick::now(), Instant::now());
        std::thread::sleep(Duration::from_millis(30));
        let (ticks, wall) = (Tick::now().since(from), instant.elapsed());
        let measured = calibration.duration(ticks).as_secs_f64();
        // The sleep is the whole calibration interval but for a few
        // microseconds (more if the test is preempted on a loaded
        // machine): a rate off by a factor (ticks taken for nanoseconds)
        // is far outside 10 %.
        assert!(
            (measured / wall.as_secs_f64() - 1.0).abs() < 0.1,
            "{measured} s by ticks, {} s by Instant",
            wall.as_secs_f64()
        );
        assert!(measured >= 0.03, "{measured} s for a sleep of 30 ms");
    }

    #[test]
    fn a_counter_that_went_back_counts_nothing() {
        assert_eq!(Tick(9).since(Tick(5)), 4);
        assert_eq!(Tick(5).since(Tick(9)), 0);
    }
}
