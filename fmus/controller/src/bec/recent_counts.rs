//! The transducer counts of the last samples, newest last, in a fixed
//! buffer. The program's state is copied for the provisional sample at
//! every communication point that is a sample instant (see the crate
//! documentation), and a growing `Vec` there would allocate each time.

use std::ops::Deref;

use serde::{Deserialize, Serialize};

use super::retract::ACCEL_SPAN;

/// As many counts as the acceleration estimate spans, plus the newest.
pub const CAPACITY: usize = ACCEL_SPAN + 1;

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RecentCounts {
    counts: [i64; CAPACITY],
    len: usize,
}

impl RecentCounts {
    /// Add the newest count; the oldest goes once [`CAPACITY`] are held.
    pub fn push(&mut self, count: i64) {
        if self.len < CAPACITY {
            self.counts[self.len] = count;
            self.len += 1;
        } else {
            self.counts.rotate_left(1);
            self.counts[CAPACITY - 1] = count;
        }
    }
}

impl Deref for RecentCounts {
    type Target = [i64];

    /// Oldest first. A length past the buffer (only a hand-made
    /// serialized state could hold one) reads as a full buffer.
    fn deref(&self) -> &[i64] {
        &self.counts[..self.len.min(CAPACITY)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_counts_oldest_first() {
        let mut r = RecentCounts::default();
        assert!(r.is_empty());
        for c in 0..3 {
            r.push(c);
        }
        assert_eq!(&r[..], &[0, 1, 2]);
        for c in 3..(CAPACITY as i64 + 5) {
            r.push(c);
        }
        assert_eq!(r.len(), CAPACITY);
        assert_eq!(r[0], 5);
        assert_eq!(r[CAPACITY - 1], CAPACITY as i64 + 4);
    }
}
