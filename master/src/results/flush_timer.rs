//! When results.csv is next flushed: at least every [`FLUSH_EVERY`], so
//! that a run that dies (a crashing FMU, Ctrl-C) keeps almost every row.
//! Asking `Instant` at every row cost as much as formatting a few reals;
//! the cheap counter of [`crate::clock`] says when to ask it: after half
//! the time still to go, by the counter's rate measured so far, so that an
//! error in that rate delays no flush.

use std::time::{Duration, Instant};

use crate::clock::{Calibration, Tick};

pub const FLUSH_EVERY: Duration = Duration::from_millis(250);

#[derive(Debug)]
pub struct FlushTimer {
    last: Instant,
    calibration: Calibration,
    /// No flush is due before the counter passes this.
    ask_at: Tick,
}

impl FlushTimer {
    pub fn start() -> Self {
        Self {
            last: Instant::now(),
            calibration: Calibration::start(),
            ask_at: Tick::now(),
        }
    }

    /// Whether [`FLUSH_EVERY`] has passed since the last flush.
    #[inline]
    pub fn due(&mut self) -> bool {
        let now = Tick::now();
        if now < self.ask_at {
            return false;
        }
        let elapsed = self.last.elapsed();
        if elapsed >= FLUSH_EVERY {
            return true;
        }
        self.ask_at = now.after(self.calibration.ticks_in((FLUSH_EVERY - elapsed) / 2));
        false
    }

    pub fn flushed(&mut self) {
        self.last = Instant::now();
        self.ask_at = Tick::now().after(self.calibration.ticks_in(FLUSH_EVERY / 2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_is_due_before_the_interval_and_something_is_after_it() {
        let mut timer = FlushTimer::start();
        std::thread::sleep(Duration::from_millis(5));
        let from = Instant::now();
        timer.flushed();
        assert!(!timer.due(), "due at once after a flush");
        let mut polls = 0u64;
        while !timer.due() {
            polls += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        let waited = from.elapsed();
        assert!(waited >= FLUSH_EVERY, "due after {waited:?}");
        // Due within a few polls of the interval (a loaded machine may
        // sleep longer than asked, never shorter).
        assert!(
            waited < FLUSH_EVERY * 3,
            "due only after {waited:?} ({polls} polls)"
        );
    }
}
