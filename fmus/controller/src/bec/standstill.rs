//! Standstill detection from the quantised position alone (the BEC has no
//! velocity sensor), and the progress monitor that detects a stall.

use serde::{Deserialize, Serialize};

/// "At rest" = the last `window` counts all lie within a band of
/// `band` counts (max - min <= band).
///
/// Why a band and not "unchanged": a position resting close to a count edge
/// makes the count flicker by one with sub-count noise, and a strict
/// "unchanged for N samples" would then never see the slide stop. A band of
/// one count accepts that flicker; a moving slide leaves it within a window
/// as soon as it travels more than ~2 counts per window (2 × 0.025 mm in
/// 30 ms: 1.7 mm/s), slower than any motion the pneumatic phases produce
/// before they stop.
///
/// The window restarts at the sample that left the band, so the detector
/// needs no ring buffer (and its state is a few integers to snapshot).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Standstill {
    min: i64,
    max: i64,
    /// Samples in the current window (0: empty).
    samples: u64,
}

impl Standstill {
    /// Forget the history (at a phase change).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Feed one count; true once the last `window` counts stayed within
    /// `band` counts.
    pub fn push(&mut self, count: i64, window: u64, band: i64) -> bool {
        if self.samples == 0 {
            (self.min, self.max) = (count, count);
        } else {
            let (lo, hi) = (self.min.min(count), self.max.max(count));
            if hi - lo > band {
                (self.min, self.max, self.samples) = (count, count, 0);
            } else {
                (self.min, self.max) = (lo, hi);
            }
        }
        self.samples += 1;
        self.samples >= window
    }
}

/// Direction in which a phase must make progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    Forward,
    Backward,
}

/// Stall monitor: counts samples since the position last reached a new
/// extreme in the commanded direction.
///
/// Why a new extreme and not "any change": sub-count noise changes the count
/// back and forth, which is no progress; only a new maximum (AR) or minimum
/// (RR) is.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    best: Option<i64>,
    since: u64,
}

impl Progress {
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Feed one count; returns the number of samples without progress.
    pub fn push(&mut self, count: i64, direction: Direction) -> u64 {
        let better = match (self.best, direction) {
            (None, _) => true,
            (Some(b), Direction::Forward) => count > b,
            (Some(b), Direction::Backward) => count < b,
        };
        if better {
            self.best = Some(count);
            self.since = 0;
        } else {
            self.since += 1;
        }
        self.since
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_is_seen_after_exactly_window_samples() {
        let mut s = Standstill::default();
        for i in 1..30 {
            assert!(!s.push(100, 30, 1), "sample {i}");
        }
        assert!(s.push(100, 30, 1));
    }

    #[test]
    fn one_count_flicker_is_rest_but_motion_is_not() {
        let mut s = Standstill::default();
        let mut rest = false;
        for i in 0..30 {
            rest = s.push(100 + (i % 2), 30, 1);
        }
        assert!(rest, "flicker of one count must count as rest");

        // 1 count every 5 samples (5 mm/s at 1 ms, 0.025 mm): 6 counts per window.
        s.reset();
        for i in 0..300 {
            assert!(
                !s.push(i / 5, 30, 1),
                "slow motion taken for rest at sample {i}"
            );
        }
    }

    #[test]
    fn a_jump_restarts_the_window() {
        let mut s = Standstill::default();
        for _ in 0..29 {
            s.push(0, 30, 1);
        }
        assert!(!s.push(5, 30, 1));
        for _ in 0..28 {
            assert!(!s.push(5, 30, 1));
        }
        assert!(s.push(5, 30, 1));
    }

    #[test]
    fn progress_counts_only_new_extremes() {
        let mut p = Progress::default();
        assert_eq!(p.push(10, Direction::Forward), 0);
        assert_eq!(p.push(11, Direction::Forward), 0);
        assert_eq!(p.push(10, Direction::Forward), 1);
        assert_eq!(
            p.push(11, Direction::Forward),
            2,
            "noise back to the old maximum is no progress"
        );
        assert_eq!(p.push(12, Direction::Forward), 0);
        p.reset();
        assert_eq!(p.push(10, Direction::Backward), 0);
        assert_eq!(p.push(11, Direction::Backward), 1);
        assert_eq!(p.push(9, Direction::Backward), 0);
    }
}
