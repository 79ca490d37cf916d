//! The sample instants of the instances that declare a sample period
//! (`samplePeriod` in the system's annotation): t0 + k·period, by
//! multiplication from the start time as a sampled FMU computes them.
//! An algorithm that chooses its own steps ends a step at each one, so a
//! sampled instance sees its inputs as they are at its sample instant and
//! not as they were at some earlier communication point.

use super::Coupling;
use crate::graph::SamplePeriod;
use crate::simulator::Simulator;
use crate::Error;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleGrid {
    /// Every declared period [s] (each once).
    periods: Vec<f64>,
}

impl SampleGrid {
    /// A grid of the given periods \[s\], each finite and > 0.
    pub fn new(periods: impl IntoIterator<Item = f64>) -> Self {
        let mut grid = Self::default();
        for p in periods {
            if !grid.periods.contains(&p) {
                grid.periods.push(p);
            }
        }
        grid
    }

    /// The periods the instances declare, those held by a parameter read
    /// from the instance now (after initialization); an error names an
    /// instance whose period is not a finite number > 0.
    pub fn of<S: Simulator>(c: &mut Coupling<'_, S>) -> Result<Self, Error> {
        let mut periods = Vec::new();
        for (i, node) in c.graph().nodes.iter().enumerate() {
            let (period, what) = match &node.sample_period {
                None => continue,
                Some(SamplePeriod::Seconds(p)) => (*p, format!("{p} s")),
                Some(SamplePeriod::Parameter { vr, label }) => {
                    let mut v = [0.0];
                    c.simulator(i).get_real(&[*vr], &mut v).map_err(|e| {
                        e.with_detail(format!(
                            "reading the sample period {label} of instance {}",
                            node.name
                        ))
                    })?;
                    (v[0], format!("{label} = {}", v[0]))
                }
            };
            if !(period.is_finite() && period > 0.0) {
                return Err(Error::system(format!(
                    "instance {}: sample period {what}: must be a finite number of seconds > 0",
                    node.name
                )));
            }
            periods.push(period);
        }
        Ok(Self::new(periods))
    }

    pub fn is_empty(&self) -> bool {
        self.periods.is_empty()
    }

    /// The first sample instant of any period more than `tiny` after `s`,
    /// on grids that start at `t0`.
    pub fn next_after(&self, t0: f64, s: f64, tiny: f64) -> Option<f64> {
        self.periods
            .iter()
            .map(|&p| {
                let k = ((s - t0 + tiny) / p).floor() + 1.0;
                let at = t0 + k * p;
                // (s - t0 + tiny) / p may round up past a whole number.
                if at <= s + tiny {
                    t0 + (k + 1.0) * p
                } else {
                    at
                }
            })
            .reduce(f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_next_instant_is_strictly_after_s_and_on_the_grid() {
        let grid = SampleGrid::new([1e-3]);
        let tiny = 1e-12;
        assert_eq!(grid.next_after(0.0, 0.0, tiny), Some(1e-3));
        // On an instant: the one after it.
        assert_eq!(grid.next_after(0.0, 1e-3, tiny), Some(2e-3));
        // A rounding error below an instant is still on it.
        assert_eq!(grid.next_after(0.0, 3e-3 - 1e-15, tiny), Some(4e-3));
        assert_eq!(grid.next_after(0.0, 2.5e-3, tiny), Some(3e-3));
        // By multiplication from t0, as a sampled FMU counts.
        assert_eq!(grid.next_after(0.5, 0.5 + 0.7e-3, tiny), Some(0.5 + 1e-3));
        for k in 0..5000u32 {
            let s = f64::from(k) * 1e-3;
            let next = grid.next_after(0.0, s, tiny).unwrap();
            assert_eq!(next, f64::from(k + 1) * 1e-3, "after {s}");
        }
    }

    #[test]
    fn the_nearest_of_several_periods() {
        let grid = SampleGrid::new([1e-3, 0.4e-3, 1e-3]);
        assert_eq!(grid.periods.len(), 2);
        assert_eq!(grid.next_after(0.0, 0.0, 1e-12), Some(0.4e-3));
        assert_eq!(grid.next_after(0.0, 0.85e-3, 1e-12), Some(1e-3));
        assert_eq!(SampleGrid::default().next_after(0.0, 1.0, 1e-12), None);
    }
}
